//! Counting events that may come at the frame rate (refused poses, refused
//! publishes) while logging at most one line per period: a stream of bad
//! frames at 120 Hz is one warning a second with how many there were.

use std::time::Duration;

#[derive(Debug, Clone)]
pub struct LogThrottle {
    period_ns: u64,
    last_logged_ns: Option<u64>,
    since_logged: u64,
    /// Every event counted, logged or not.
    pub total: u64,
}

impl LogThrottle {
    pub fn new(period: Duration) -> Self {
        Self {
            period_ns: period.as_nanos() as u64,
            last_logged_ns: None,
            since_logged: 0,
            total: 0,
        }
    }

    /// Counts one event at `now_ns` (a monotonic clock). `Some(n)` when this
    /// one is to be logged: the first ever, then the first a period after the
    /// last logged one; `n` events happened since that one, this one included.
    pub fn note(&mut self, now_ns: u64) -> Option<u64> {
        self.total += 1;
        self.since_logged += 1;
        let due = self
            .last_logged_ns
            .is_none_or(|t| now_ns.saturating_sub(t) >= self.period_ns);
        if !due {
            return None;
        }
        self.last_logged_ns = Some(now_ns);
        Some(std::mem::take(&mut self.since_logged))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    #[test]
    fn events_at_the_frame_rate_are_logged_once_a_second_with_their_count() {
        let mut t = LogThrottle::new(Duration::from_secs(1));
        let logged: Vec<(u64, u64)> = (0..360u64)
            .filter_map(|k| {
                let at = 5_000 * MS + k * 8_333_333;
                t.note(at).map(|n| (k, n))
            })
            .collect();
        // Frames 0, 120 and 240 (each 1.000 s after the last logged), each
        // with the events since the one before.
        assert_eq!(logged, [(0, 1), (121, 121), (242, 121)]);
        assert_eq!(t.total, 360);
    }

    #[test]
    fn a_clock_that_seems_to_run_back_logs_nothing_until_a_period_has_passed() {
        let mut t = LogThrottle::new(Duration::from_secs(1));
        assert_eq!(t.note(10 * 1000 * MS), Some(1));
        assert_eq!(t.note(MS), None);
        assert_eq!(t.note(11 * 1000 * MS), Some(2));
    }
}
