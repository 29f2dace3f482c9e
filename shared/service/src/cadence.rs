//! When a periodic input comes next, learnt from when it came: the window in
//! which a service polls for it ([`crate::Service::poll_window_ns`]) instead
//! of sleeping until it wakes the loop.

/// An input's arrivals: their period (a running mean of the gaps near it,
/// so one late or missing sample does not move it) and the last one.
#[derive(Debug, Clone)]
pub struct Cadence {
    /// Poll from this long before the arrival is due until as long after (ns).
    margin_ns: u64,
    last_ns: Option<u64>,
    period_ns: Option<f64>,
    /// Gaps in a row far from the period: after a few, the input has a new
    /// period (a mocap system set to another rate), which the next gap seeds.
    off_beat: u32,
}

/// The weight of each new gap in the period's running mean.
const GAIN: f64 = 1.0 / 16.0;
/// A gap outside this share of the period is a late, missed or early sample.
const NEAR: (f64, f64) = (0.5, 1.5);
/// This many such gaps in a row: the period has changed.
const OFF_BEAT_LIMIT: u32 = 4;

impl Cadence {
    /// `margin_ns` 0: no window (the loop only sleeps).
    pub fn new(margin_ns: u64) -> Self {
        Self {
            margin_ns,
            last_ns: None,
            period_ns: None,
            off_beat: 0,
        }
    }

    /// The input came at `now_ns`.
    pub fn arrived(&mut self, now_ns: u64) {
        if let Some(last) = self.last_ns {
            let gap = now_ns.saturating_sub(last) as f64;
            match self.period_ns {
                _ if gap <= 0.0 => {}
                Some(p) if gap >= NEAR.0 * p && gap <= NEAR.1 * p => {
                    self.period_ns = Some(p + GAIN * (gap - p));
                    self.off_beat = 0;
                }
                Some(_) if self.off_beat + 1 < OFF_BEAT_LIMIT => self.off_beat += 1,
                _ => {
                    self.period_ns = Some(gap);
                    self.off_beat = 0;
                }
            }
        }
        self.last_ns = Some(now_ns);
    }

    /// The expected period (ns), once two arrivals were seen.
    pub fn period_ns(&self) -> Option<f64> {
        self.period_ns
    }

    /// From when until when to poll for the next arrival (ns), None before
    /// the period is known or with no margin.
    pub fn window_ns(&self) -> Option<(u64, u64)> {
        if self.margin_ns == 0 {
            return None;
        }
        let due = self.last_ns? + self.period_ns?.round() as u64;
        Some((due.saturating_sub(self.margin_ns), due + self.margin_ns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn fed(margin_ns: u64, arrivals: &[u64]) -> Cadence {
        let mut c = Cadence::new(margin_ns);
        arrivals.iter().for_each(|&t| c.arrived(t));
        c
    }

    #[test]
    fn the_window_is_around_the_next_arrival_once_the_period_is_known() {
        assert_eq!(fed(MS / 2, &[]).window_ns(), None);
        assert_eq!(fed(MS / 2, &[10 * MS]).window_ns(), None);
        let c = fed(MS / 2, &[10 * MS, 18 * MS]);
        assert_eq!(c.window_ns(), Some((25 * MS + MS / 2, 26 * MS + MS / 2)));
    }

    #[test]
    fn no_margin_no_window() {
        assert_eq!(fed(0, &[0, 8 * MS, 16 * MS]).window_ns(), None);
    }

    #[test]
    fn one_late_or_missing_sample_does_not_move_the_period() {
        let mut t = 0;
        let mut arrivals = vec![];
        for _ in 0..20 {
            arrivals.push(t);
            t += 8 * MS;
        }
        t += 8 * MS; // a sample missing
        arrivals.push(t);
        let c = fed(MS, &arrivals);
        assert!(
            (c.period_ns().unwrap() - 8e6).abs() < 1.0,
            "{:?}",
            c.period_ns()
        );
        assert_eq!(c.window_ns(), Some((t + 7 * MS, t + 9 * MS)));
    }

    #[test]
    fn jitter_averages_out() {
        let mut c = Cadence::new(MS);
        let mut t = 0u64;
        for i in 0..400u64 {
            // ±0.3 ms around 8 ms, in a pattern that sums to zero.
            t += 8 * MS + [300_000, 0, 0, 0][i as usize % 4] - [0, 0, 300_000, 0][i as usize % 4];
            c.arrived(t);
        }
        assert!(
            (c.period_ns().unwrap() - 8e6).abs() < 0.1e6,
            "{:?}",
            c.period_ns()
        );
    }

    #[test]
    fn a_new_rate_is_learnt_after_a_few_gaps() {
        let mut c = fed(MS, &[0, 8 * MS, 16 * MS]);
        let mut t = 16 * MS;
        for _ in 0..OFF_BEAT_LIMIT + 1 {
            t += 3 * MS;
            c.arrived(t);
        }
        assert!(
            (c.period_ns().unwrap() - 3e6).abs() < 1e5,
            "{:?}",
            c.period_ns()
        );
    }
}
