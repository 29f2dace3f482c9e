//! MCAP times are wall-clock nanoseconds (so viewers show the date of the
//! session); header stamps are `CLOCK_MONOTONIC`. One offset, measured once
//! per recording, maps the second onto the first, so a latency read off the
//! file (log time − publish time) is the one the lab had.

use hint_msgs::monotonic_ns;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WallClock {
    /// realtime − monotonic at the start, in ns.
    pub offset_ns: i128,
}

impl WallClock {
    pub fn measure() -> Self {
        let mono = monotonic_ns() as i128;
        let real = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as i128)
            .unwrap_or(0);
        Self {
            offset_ns: real - mono,
        }
    }

    /// A monotonic stamp on the wall clock (0 stays 0: "no stamp").
    pub fn wall(&self, monotonic: u64) -> u64 {
        if monotonic == 0 {
            return 0;
        }
        (monotonic as i128 + self.offset_ns).clamp(0, u64::MAX as i128) as u64
    }

    pub fn now(&self) -> u64 {
        self.wall(monotonic_ns())
    }
}
