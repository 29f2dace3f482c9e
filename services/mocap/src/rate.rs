//! The mocap rate, measured over fixed windows and checked against a band
//! (Crazyswarm's "warn if mocap rate outside 80–120 Hz").

use std::time::{Duration, Instant};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateReport {
    pub hz: f64,
    pub in_band: bool,
}

#[derive(Debug, Clone)]
pub struct RateMonitor {
    band: [f64; 2],
    window: Duration,
    start: Option<Instant>,
    count: u64,
}

impl RateMonitor {
    pub fn new(band: [f64; 2], window: Duration) -> Self {
        Self {
            band,
            window,
            start: None,
            count: 0,
        }
    }

    /// Counts a frame; at the end of each window, its rate.
    pub fn on_frame(&mut self, now: Instant) -> Option<RateReport> {
        let start = *self.start.get_or_insert(now);
        self.count += 1;
        let elapsed = now.duration_since(start);
        if elapsed < self.window {
            return None;
        }
        // Frames after the first, over the time they took.
        let hz = (self.count - 1) as f64 / elapsed.as_secs_f64();
        self.start = Some(now);
        self.count = 1;
        Some(RateReport {
            hz,
            in_band: hz >= self.band[0] && hz <= self.band[1],
        })
    }

    /// Forget the current window (after a silence, which is reported apart).
    pub fn restart(&mut self) {
        self.start = None;
        self.count = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_120_hz_stream_is_in_a_100_to_140_band_and_60_hz_is_not() {
        let t0 = Instant::now();
        for (hz, expect) in [(120.0, true), (60.0, false)] {
            let mut m = RateMonitor::new([100.0, 140.0], Duration::from_secs(1));
            let mut last = None;
            for k in 0..=(hz as u64) {
                if let Some(r) = m.on_frame(t0 + Duration::from_secs_f64(k as f64 / hz)) {
                    last = Some(r);
                }
            }
            let r = last.expect("a full window");
            assert!((r.hz - hz).abs() < 0.5 && r.in_band == expect, "{r:?}");
        }
    }
}
