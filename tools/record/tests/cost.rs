//! The recorder's and the live server's cost on the simulated lab: CPU
//! (utime + stime from /proc) and bytes per second. A benchmark, not a test:
//! `cargo nextest run -p hint-record --run-ignored only --no-capture cost`
//! (BENCHMARKS.md has the figures).

use hint_system_tests::lab::{Lab, LabOptions};
use hint_system_tests::{bin, repo_root};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|u| u.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // SAFETY: sysconf has no preconditions.
    ticks / unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64
}

#[test]
#[ignore = "a benchmark: run it by name"]
fn cost_of_recording_and_serving_live() {
    const SECONDS: u64 = 30;
    let lab = Lab::start(
        "reccost",
        LabOptions {
            targets: Some(vec!["window", "shelf", "door", "desk"]),
            seed: 1,
            ..Default::default()
        },
    );
    let d = lab.domain.name().to_string();
    let scene = repo_root().join("deploy/scenes/sim_lab.toml");
    let out = std::env::temp_dir().join(format!("hint-record-cost-{}.mcap", std::process::id()));
    let spawn = |name: &str, args: &[&str]| {
        Command::new(bin(name))
            .args(args)
            .env("HINT_DOMAIN", &d)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut rec = spawn(
        "hint-record",
        &[
            "record",
            "--out",
            out.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
        ],
    );
    let mut live = spawn(
        "hint-foxglove",
        &["--port", "0", "--scene", scene.to_str().unwrap()],
    );
    let mut line = String::new();
    BufReader::new(live.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line.trim().trim_start_matches("listening on ").to_string();
    let cache =
        PathBuf::from(std::env::var("HOME").unwrap_or("/root".into())).join(".cache/hint-record");
    let client = Command::new("node")
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/clients/ws_client.js"))
        .args([url.as_str(), &SECONDS.to_string()])
        .env("NODE_PATH", cache.join("npm/node_modules"))
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let (rec0, live0, t0) = (
        cpu_seconds(rec.id()),
        cpu_seconds(live.id()),
        Instant::now(),
    );
    let size0 = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let client_out = client.wait_with_output().unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rec1, live1) = (cpu_seconds(rec.id()), cpu_seconds(live.id()));
    // SAFETY: kill(2) on our own children.
    unsafe {
        libc::kill(rec.id() as i32, libc::SIGINT);
        libc::kill(live.id() as i32, libc::SIGINT);
    }
    let _ = rec.wait();
    let _ = live.wait();
    let size1 = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let summary: serde_json::Value = serde_json::from_slice(&client_out.stdout).unwrap_or_default();
    lab.finish();
    println!("| tool | CPU (% of one core) | bytes/s |");
    println!("|---|---|---|");
    println!(
        "| hint-record | {:.1} % | {:.0} (file) |",
        100.0 * (rec1 - rec0) / wall,
        (size1 - size0) as f64 / wall
    );
    println!(
        "| hint-foxglove, one client on every channel | {:.1} % | {:.0} (payload to the client) |",
        100.0 * (live1 - live0) / wall,
        summary["bytes"].as_f64().unwrap_or(0.0) / wall
    );
    println!(
        "messages to the client per channel over {wall:.0} s: {}",
        summary["got"]
    );
    let _ = std::fs::remove_file(&out);
}
