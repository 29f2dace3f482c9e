//! An idle service's CPU: a child subscribed to every topic, waiting on a
//! WaitSet with a periodic tick (where a service would run its maintenance),
//! measured from /proc/<pid>/stat.

use anyhow::{bail, Context, Result};
use hint_bus::{Bus, BusConfig, Wakes};
use hint_msgs::topics;
use iceoryx2::prelude::CallbackProgression;
use std::time::{Duration, Instant};

pub fn measure(seconds: f64, tick_ms: u64) -> Result<()> {
    let domain = crate::bench_domain()?;
    let tick = tick_ms.to_string();
    let mut child = crate::spawn_self(&domain, &["idle-child", "--tick-ms", &tick])?;
    let pid = child.id();
    // Let it open its services first: start-up is not idle.
    std::thread::sleep(Duration::from_secs(1));
    let before = sched_stat(pid)?;
    let start = Instant::now();
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let after = sched_stat(pid)?;
    let wall = start.elapsed().as_secs_f64();
    let cpu_s = (after.cpu_ns - before.cpu_ns) as f64 / 1e9;
    let runs = after.timeslices - before.timeslices;
    println!(
        "idle subscriber (8 topics, {tick_ms} ms tick): {:.2} ms CPU in {wall:.1} s = {:.4} % of one core, {:.1} wake-ups/s",
        cpu_s * 1e3,
        100.0 * cpu_s / wall,
        runs as f64 / wall
    );
    // SAFETY: plain kill(2) on our own child; SIGTERM lets it drop its ports.
    unsafe { libc::kill(pid as i32, libc::SIGTERM) };
    child.wait().context("waiting for the idle child")?;
    let left = Bus::sweep(&domain)?;
    if !left.is_empty() {
        bail!("stale files left: {left:?}");
    }
    Ok(())
}

struct SchedStat {
    cpu_ns: u64,
    timeslices: u64,
}

/// CPU time (ns) and times scheduled of `pid`'s main thread, from
/// /proc/<pid>/schedstat: nanosecond resolution, where /proc/<pid>/stat
/// counts 10 ms ticks and shows an idle process as 0 or 1 tick.
fn sched_stat(pid: u32) -> Result<SchedStat> {
    let mut total = SchedStat {
        cpu_ns: 0,
        timeslices: 0,
    };
    // Every thread of the process (iceoryx2 may start none, but be sure).
    for task in std::fs::read_dir(format!("/proc/{pid}/task"))? {
        let path = task?.path().join("schedstat");
        let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
        let f: Vec<u64> = text
            .split_whitespace()
            .map(|v| v.parse().unwrap_or(0))
            .collect();
        total.cpu_ns += f.first().copied().unwrap_or(0);
        total.timeslices += f.get(2).copied().unwrap_or(0);
    }
    Ok(total)
}

pub fn child(tick_ms: u64) -> Result<()> {
    let bus = Bus::open(&BusConfig::new("bench-idle", None))?;
    let subscribers: [Box<dyn Wakes>; 8] = [
        Box::new(bus.subscriber(&topics::POSE)?),
        Box::new(bus.subscriber(&topics::PUSH_INCREMENT)?),
        Box::new(bus.subscriber(&topics::PUSH_STATE)?),
        Box::new(bus.subscriber(&topics::DIRECTIONAL_HINT)?),
        Box::new(bus.subscriber(&topics::TRANSCRIPT)?),
        Box::new(bus.subscriber(&topics::ESTIMATE)?),
        Box::new(bus.subscriber(&topics::SETPOINT)?),
        Box::new(bus.subscriber(&topics::ESTOP)?),
    ];
    let waitset = bus.waitset()?;
    let _guards = subscribers
        .iter()
        .map(|s| s.attach_to(&waitset))
        .collect::<Result<Vec<_>, _>>()?;
    // tick 0: no tick, the WaitSet wakes only on events (or a signal).
    let _tick = if tick_ms > 0 {
        Some(
            waitset
                .attach_interval(Duration::from_millis(tick_ms))
                .map_err(|e| anyhow::anyhow!("attaching the tick: {e:?}"))?,
        )
    } else {
        None
    };
    waitset
        .wait_and_process(|_| {
            bus.maintain();
            CallbackProgression::Continue
        })
        .map_err(|e| anyhow::anyhow!("waiting: {e:?}"))?;
    Ok(())
}
