//! A gesture becomes a hint only when held: the same gesture, frame after
//! frame, for `hold_s`, its directions within `spread_deg` of their mean;
//! then nothing for `refractory_s`, so one gesture gives one hint.

use crate::classify::Gesture;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldConfig {
    /// How long the gesture must be held (seconds).
    pub hold_s: f64,
    /// Largest angle (degrees) between any direction in the hold and their mean.
    pub spread_deg: f64,
    /// After a hint, gestures are ignored this long (seconds).
    pub refractory_s: f64,
    /// Frames without the gesture (missed detections) up to this long do
    /// not break a hold (seconds).
    pub max_gap_s: f64,
}

impl Default for HoldConfig {
    fn default() -> Self {
        Self {
            hold_s: 0.5,
            spread_deg: 15.0,
            refractory_s: 2.0,
            max_gap_s: 0.2,
        }
    }
}

impl HoldConfig {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        hint_runtime::check_ranges(&[
            (
                "hold.hold_s",
                self.hold_s,
                (0.0..=10.0).contains(&self.hold_s),
                "in [0, 10] s",
            ),
            (
                "hold.spread_deg",
                self.spread_deg,
                (0.0..=90.0).contains(&self.spread_deg),
                "in [0, 90] degrees",
            ),
            (
                "hold.refractory_s",
                self.refractory_s,
                (0.0..=60.0).contains(&self.refractory_s),
                "in [0, 60] s",
            ),
            (
                "hold.max_gap_s",
                self.max_gap_s,
                (0.0..=5.0).contains(&self.max_gap_s),
                "in [0, 5] s",
            ),
        ])
    }
}

/// A gesture held long and steadily enough: its mean world direction (unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Held {
    pub gesture: Gesture,
    pub direction: [f64; 2],
    pub held_s: f64,
    pub spread_deg: f64,
}

#[derive(Debug, Default)]
pub struct HoldTracker {
    cfg: HoldConfig,
    gesture: Option<Gesture>,
    /// (time s, unit world direction) since the hold began.
    window: Vec<(f64, [f64; 2])>,
    last_seen_s: f64,
    quiet_until_s: f64,
}

fn mean_direction(w: &[(f64, [f64; 2])]) -> [f64; 2] {
    let s = w
        .iter()
        .fold([0.0, 0.0], |s, (_, d)| [s[0] + d[0], s[1] + d[1]]);
    let n = s[0].hypot(s[1]);
    if n == 0.0 {
        [0.0, 0.0]
    } else {
        [s[0] / n, s[1] / n]
    }
}

fn spread_deg(w: &[(f64, [f64; 2])], mean: [f64; 2]) -> f64 {
    w.iter()
        .map(|(_, d)| (d[0] * mean[0] + d[1] * mean[1]).clamp(-1.0, 1.0).acos())
        .fold(0.0, f64::max)
        .to_degrees()
}

impl HoldTracker {
    pub fn new(cfg: HoldConfig) -> Self {
        Self {
            cfg,
            ..Self::default()
        }
    }

    /// One frame at `t_s`: the gesture seen with its world direction, or none.
    pub fn observe(&mut self, t_s: f64, seen: Option<(Gesture, [f64; 2])>) -> Option<Held> {
        if t_s < self.quiet_until_s {
            self.window.clear();
            return None;
        }
        let Some((gesture, d)) = seen else {
            if t_s - self.last_seen_s > self.cfg.max_gap_s {
                self.window.clear();
            }
            return None;
        };
        let n = d[0].hypot(d[1]);
        if !(n.is_finite() && n > 0.0) {
            return None;
        }
        if self.gesture != Some(gesture) || t_s - self.last_seen_s > self.cfg.max_gap_s {
            self.window.clear();
            self.gesture = Some(gesture);
        }
        self.last_seen_s = t_s;
        self.window.push((t_s, [d[0] / n, d[1] / n]));
        // The hold starts once the direction has settled: drop the oldest
        // directions until the rest are within the spread.
        let mut mean = mean_direction(&self.window);
        while self.window.len() > 1 && spread_deg(&self.window, mean) > self.cfg.spread_deg {
            self.window.remove(0);
            mean = mean_direction(&self.window);
        }
        let held_s = t_s - self.window[0].0;
        if held_s + 1e-9 < self.cfg.hold_s {
            return None;
        }
        let held = Held {
            gesture,
            direction: mean,
            held_s,
            spread_deg: spread_deg(&self.window, mean),
        };
        self.window.clear();
        self.quiet_until_s = t_s + self.cfg.refractory_s;
        Some(held)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RIGHT: [f64; 2] = [0.0, -1.0];

    fn unit(deg: f64) -> [f64; 2] {
        let (s, c) = deg.to_radians().sin_cos();
        [c, s]
    }

    /// Frames at 15 fps from `t0` for `secs`, each seeing `seen(t)`; the hints given.
    fn run(
        tr: &mut HoldTracker,
        t0: f64,
        secs: f64,
        seen: impl Fn(f64) -> Option<(Gesture, [f64; 2])>,
    ) -> Vec<(f64, Held)> {
        let mut out = Vec::new();
        let n = (secs * 15.0).round() as usize;
        for i in 0..n {
            let t = t0 + i as f64 / 15.0;
            if let Some(h) = tr.observe(t, seen(t)) {
                out.push((t, h));
            }
        }
        out
    }

    #[test]
    fn a_steady_gesture_gives_one_hint_after_the_hold_time() {
        let mut tr = HoldTracker::new(HoldConfig::default());
        let hints = run(&mut tr, 0.0, 2.0, |_| Some((Gesture::OpenHand, RIGHT)));
        assert_eq!(hints.len(), 1, "{hints:?}");
        let (t, h) = hints[0];
        assert!((t - 0.5).abs() < 0.07, "{t}");
        assert!((h.direction[1] + 1.0).abs() < 1e-12);
        assert_eq!(h.gesture, Gesture::OpenHand);
    }

    #[test]
    fn a_gesture_held_past_the_refractory_period_gives_another() {
        let mut tr = HoldTracker::new(HoldConfig::default());
        let hints = run(&mut tr, 0.0, 3.5, |_| Some((Gesture::OpenHand, RIGHT)));
        assert_eq!(hints.len(), 2, "{hints:?}");
        assert!(hints[1].0 >= 2.5 + 0.5 - 1e-9);
    }

    #[test]
    fn a_wavering_direction_gives_no_hint() {
        let mut tr = HoldTracker::new(HoldConfig::default());
        // ±30° every other frame.
        let hints = run(&mut tr, 0.0, 2.0, |t| {
            Some((
                Gesture::IndexPointing,
                unit(if (t * 15.0).round() as i64 % 2 == 0 {
                    30.0
                } else {
                    -30.0
                }),
            ))
        });
        assert!(hints.is_empty(), "{hints:?}");
    }

    #[test]
    fn a_short_gesture_or_one_that_changes_gives_no_hint() {
        let mut tr = HoldTracker::new(HoldConfig::default());
        assert!(run(&mut tr, 0.0, 0.4, |_| Some((Gesture::OpenHand, RIGHT))).is_empty());
        assert!(run(&mut tr, 0.4, 0.5, |_| None).is_empty());
        // Alternating gestures every 0.3 s never hold.
        let alt = |t: f64| {
            Some((
                if ((t / 0.3) as i64) % 2 == 0 {
                    Gesture::OpenHand
                } else {
                    Gesture::IndexPointing
                },
                RIGHT,
            ))
        };
        assert!(run(&mut tr, 1.0, 2.0, alt).is_empty());
    }

    #[test]
    fn a_missed_frame_does_not_break_the_hold_but_a_long_gap_does() {
        let mut tr = HoldTracker::new(HoldConfig::default());
        // Every third frame missed: still held.
        let hints = run(&mut tr, 0.0, 1.0, |t| {
            ((t * 15.0).round() as i64 % 3 != 0).then_some((Gesture::OpenHand, RIGHT))
        });
        assert_eq!(hints.len(), 1);
        let mut tr = HoldTracker::new(HoldConfig::default());
        // 0.3 s on, 0.3 s off: never 0.5 s.
        let hints = run(&mut tr, 0.0, 3.0, |t| {
            (((t / 0.3) as i64) % 2 == 0).then_some((Gesture::OpenHand, RIGHT))
        });
        assert!(hints.is_empty(), "{hints:?}");
    }
}
