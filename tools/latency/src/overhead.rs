//! What watching costs: this process's own CPU time (all threads, from
//! `/proc/self/task/*/schedstat`, in ns; `/proc/self/stat` counts 10 ms
//! ticks, too coarse for a process that mostly waits), wake-ups and messages.

use serde::Serialize;
use std::time::Instant;

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Overhead {
    pub wall_s: f64,
    pub cpu_ms: f64,
    /// CPU time over wall time, in % of one core.
    pub cpu_percent: f64,
    pub wakeups: u64,
    pub messages: u64,
}

/// CPU time of every thread of `pid` so far, ns; `None` where /proc cannot tell.
pub fn cpu_ns(pid: &str) -> Option<u64> {
    let mut total = 0;
    for task in std::fs::read_dir(format!("/proc/{pid}/task")).ok()? {
        let text = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total)
}

/// Started when watching starts; read at the end.
pub struct OverheadMeter {
    started: Instant,
    cpu_at_start: Option<u64>,
    pub wakeups: u64,
    pub messages: u64,
}

impl OverheadMeter {
    pub fn start() -> Self {
        Self {
            started: Instant::now(),
            cpu_at_start: cpu_ns("self"),
            wakeups: 0,
            messages: 0,
        }
    }

    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    pub fn read(&self) -> Overhead {
        let wall_s = self.elapsed_s();
        let cpu_ms = match (self.cpu_at_start, cpu_ns("self")) {
            (Some(a), Some(b)) => b.saturating_sub(a) as f64 / 1e6,
            _ => f64::NAN,
        };
        Overhead {
            wall_s,
            cpu_ms,
            cpu_percent: if wall_s > 0.0 {
                cpu_ms / 10.0 / wall_s
            } else {
                0.0
            },
            wakeups: self.wakeups,
            messages: self.messages,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn busy_work_shows_as_cpu_time() {
        let meter = OverheadMeter::start();
        let before = cpu_ns("self").unwrap();
        // Spin until the kernel says 20 ms of CPU were used (a loaded machine
        // may take much longer in wall time); the meter must see them.
        let mut x = 0u64;
        let t = Instant::now();
        while cpu_ns("self").unwrap() - before < 20_000_000 && t.elapsed().as_secs() < 20 {
            for _ in 0..10_000 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
        }
        std::hint::black_box(x);
        let o = meter.read();
        assert!(o.cpu_ms >= 20.0, "{o:?}");
        assert!(o.cpu_percent > 0.0, "{o:?}");
    }
}
