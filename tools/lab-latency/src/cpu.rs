//! CPU use of running processes from /proc/<pid>/task/*/schedstat
//! (nanoseconds; /proc/<pid>/stat counts 10 ms ticks, too coarse for an
//! idle service).

use anyhow::{Context, Result};
use std::time::{Duration, Instant};

fn cpu_ns(pid: u32) -> Result<u64> {
    let mut total = 0;
    for task in
        std::fs::read_dir(format!("/proc/{pid}/task")).with_context(|| format!("pid {pid}"))?
    {
        let path = task?.path().join("schedstat");
        let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
        total += text
            .split_whitespace()
            .next()
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
    }
    Ok(total)
}

/// Prints `| name | CPU ms | % of one core |` per process and the total.
pub fn measure(procs: &[(String, u32)], seconds: f64) -> Result<()> {
    let before: Vec<u64> = procs
        .iter()
        .map(|(_, p)| cpu_ns(*p))
        .collect::<Result<_>>()?;
    let start = Instant::now();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let after: Vec<u64> = procs
        .iter()
        .map(|(_, p)| cpu_ns(*p))
        .collect::<Result<_>>()?;
    let wall = start.elapsed().as_secs_f64();
    println!("| process | CPU in {wall:.1} s | % of one core |");
    println!("|---|---|---|");
    let mut total = 0.0;
    for ((name, _), (b, a)) in procs.iter().zip(before.iter().zip(after.iter())) {
        let s = (a - b) as f64 / 1e9;
        total += s;
        println!("| {name} | {:.1} ms | {:.2} % |", s * 1e3, 100.0 * s / wall);
    }
    println!(
        "| **all** | {:.1} ms | {:.2} % |",
        total * 1e3,
        100.0 * total / wall
    );
    Ok(())
}
