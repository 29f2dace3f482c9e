//! Push detection: when the measured velocity leaves the one the radio
//! commanded, a person is pushing. Pure: samples in, events out.
//!
//! The blimp does not follow a command at once (its onboard controller has a
//! time constant), so the measured velocity is compared with the *expected*
//! one, the commanded velocity passed through that first-order lag. Otherwise
//! every new commitment would look like a push while the blimp speeds up.

use hint_msgs::PushSample;
use serde::{Deserialize, Serialize};

/// Detection parameters (TOML `[detector]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// A push starts when |v_measured − v_expected| exceeds this (m/s) ...
    pub threshold_m_s: f64,
    /// ... for this many consecutive tracked samples (debounce).
    pub onset_samples: u32,
    /// Push window τ (s); with the mocap rate it gives N_τ = τ·f_m samples.
    pub window_s: f64,
    /// Mocap rate f_m (Hz).
    pub mocap_hz: f64,
    /// Filter step rate (Hz): an increment every f_m / step_hz samples.
    pub step_hz: f64,
    /// After a push, no new push is detected for this long (s): the blimp is
    /// still moving from the shove while the radio takes over again.
    pub cooldown_s: f64,
    /// Time constant of the blimp's velocity controller (s), for v_expected.
    pub controller_tau_s: f64,
    /// Tracking lost for this long (s) ends a push early; the blimp unseen
    /// this long (no pose, or untracked ones) re-anchors the expected
    /// velocity on the next tracked pose.
    pub lost_timeout_s: f64,
    /// A deviation above this (m/s, below `threshold_m_s`) for `onset_samples`
    /// that never became a push is reported as a weak shove when it ends,
    /// so a lab sees the shoves its threshold misses. Above the mocap's
    /// velocity noise (0.02 m/s per axis: three in a row past 0.06 are rarer
    /// than one an hour at 120 Hz).
    pub weak_shove_m_s: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            threshold_m_s: 0.12,
            onset_samples: 3,
            window_s: 5.0,
            mocap_hz: 120.0,
            step_hz: 10.0,
            cooldown_s: 1.5,
            controller_tau_s: 0.6,
            lost_timeout_s: 0.25,
            weak_shove_m_s: 0.06,
        }
    }
}

/// A detector parameter out of range (names the field).
pub type ConfigError = hint_runtime::OutOfRange;

impl DetectorConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        hint_runtime::check_ranges(&[
            (
                "threshold_m_s",
                self.threshold_m_s,
                self.threshold_m_s > 0.0,
                "> 0",
            ),
            (
                "onset_samples",
                self.onset_samples as f64,
                self.onset_samples >= 1,
                ">= 1",
            ),
            ("window_s", self.window_s, self.window_s > 0.0, "> 0"),
            ("mocap_hz", self.mocap_hz, self.mocap_hz > 0.0, "> 0"),
            (
                "step_hz",
                self.step_hz,
                self.step_hz > 0.0 && self.step_hz <= self.mocap_hz,
                "in (0, mocap_hz]",
            ),
            (
                "cooldown_s",
                self.cooldown_s,
                self.cooldown_s >= 0.0,
                ">= 0",
            ),
            (
                "controller_tau_s",
                self.controller_tau_s,
                self.controller_tau_s > 0.0,
                "> 0",
            ),
            (
                "lost_timeout_s",
                self.lost_timeout_s,
                self.lost_timeout_s > 0.0,
                "> 0",
            ),
            (
                "weak_shove_m_s",
                self.weak_shove_m_s,
                self.weak_shove_m_s > 0.0 && self.weak_shove_m_s < self.threshold_m_s,
                "in (0, threshold_m_s)",
            ),
        ])?;
        if self.window_len() < self.onset_samples {
            return Err(ConfigError {
                field: "window_s",
                value: self.window_s,
                expected: "a window of at least onset_samples samples",
            });
        }
        Ok(())
    }

    /// N_τ = τ·f_m.
    pub fn window_len(&self) -> u32 {
        (self.window_s * self.mocap_hz).round() as u32
    }

    pub fn samples_per_step(&self) -> usize {
        ((self.mocap_hz / self.step_hz).round() as usize).max(1)
    }
}

/// One mocap sample as the detector sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub stamp_ns: u64,
    pub position: [f64; 2],
    pub velocity: [f64; 2],
    pub tracked: bool,
}

/// Where the detector is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Idle,
    InPush,
    Cooldown,
}

/// What one observation produced.
#[derive(Debug, Clone, PartialEq)]
pub enum DetectorEvent {
    /// A push began (its id); the window has N_τ samples.
    Started { push_id: u64 },
    /// Samples of the current push, in order, starting at `first_index`.
    Increment {
        push_id: u64,
        first_index: u32,
        samples: Vec<PushSample>,
        last: bool,
    },
    /// The cooldown ended; detection is armed again.
    Armed,
    /// The velocity left the expected one by more than `weak_shove_m_s`
    /// for at least `onset_samples`, but never became a push.
    WeakShove { peak_m_s: f64, duration_s: f64 },
}

/// A weak shove is over once the deviation has stayed under the band this long.
const WEAK_SHOVE_QUIET_NS: u64 = 300_000_000;

/// A deviation above `weak_shove_m_s` while idle, not (yet) a push.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Deviation {
    first_ns: u64,
    last_ns: u64,
    peak: f64,
    samples: u32,
}

/// The detector's state machine.
#[derive(Debug, Clone)]
pub struct PushDetector {
    cfg: DetectorConfig,
    phase: Phase,
    push_id: u64,
    expected: [f64; 2],
    last_stamp_ns: Option<u64>,
    /// The newest tracked pose's stamp, in any phase.
    last_seen_ns: Option<u64>,
    /// Consecutive deviating samples while idle (they open the window).
    onset: Vec<PushSample>,
    /// Samples of the open window not yet sent. One is always held back so
    /// that a push cut short still has a sample to carry its `last` flag.
    pending: Vec<PushSample>,
    sent: u32,
    collected: u32,
    cooldown_until_ns: u64,
    deviation: Option<Deviation>,
    /// The largest |v − v_expected| of the current (or last) push.
    push_peak: f64,
    weak_shoves: u32,
    last_weak_peak: f64,
}

impl PushDetector {
    pub fn new(cfg: DetectorConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self {
            phase: Phase::Idle,
            push_id: 0,
            expected: [0.0; 2],
            last_stamp_ns: None,
            last_seen_ns: None,
            onset: Vec::new(),
            pending: Vec::new(),
            sent: 0,
            collected: 0,
            cooldown_until_ns: 0,
            deviation: None,
            push_peak: 0.0,
            weak_shoves: 0,
            last_weak_peak: 0.0,
            cfg,
        })
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    pub fn push_id(&self) -> u64 {
        self.push_id
    }

    /// Samples of the current push seen so far.
    pub fn collected(&self) -> u32 {
        self.collected
    }

    pub fn window_len(&self) -> u32 {
        self.cfg.window_len()
    }

    /// The largest |v − v_expected| of the current (or last) push (m/s).
    pub fn push_peak(&self) -> f64 {
        self.push_peak
    }

    /// Weak shoves seen so far, and the newest one's peak (m/s).
    pub fn weak_shoves(&self) -> (u32, f64) {
        (self.weak_shoves, self.last_weak_peak)
    }

    /// Feed one mocap sample with the velocity the radio currently commands
    /// (zero while it yields or stops). Events are appended to `out`.
    pub fn observe(&mut self, obs: Observation, commanded: [f64; 2], out: &mut Vec<DetectorEvent>) {
        let dt = match self.last_stamp_ns {
            Some(prev) if obs.stamp_ns > prev => (obs.stamp_ns - prev) as f64 * 1e-9,
            Some(_) => return, // out of order or repeated: ignore
            None => 0.0,
        };
        self.last_stamp_ns = Some(obs.stamp_ns);
        // The blimp unseen for lost_timeout_s (the pose stream stopped, or
        // tracking was lost): what it did meanwhile is unknown. The command
        // published here may never have reached it (a link down while this
        // radio held zero, and the blimp glided on), so the lag below would
        // call its glide a push. The expectation restarts from what it does
        // now, as after a cooldown; a push under way ends at the gap.
        // The first tracked pose too: a detector (re)started mid-flight has
        // no history of what the blimp was doing.
        let seen_before = self.last_seen_ns;
        if obs.tracked {
            self.last_seen_ns = Some(obs.stamp_ns);
        }
        let unseen = obs.tracked
            && seen_before.is_none_or(|t| {
                obs.stamp_ns.saturating_sub(t) as f64 * 1e-9 >= self.cfg.lost_timeout_s
            });
        if unseen {
            self.reanchor(obs, seen_before, out);
        } else {
            // First-order lag towards the command: what the blimp would do unpushed.
            let alpha = 1.0 - (-dt / self.cfg.controller_tau_s).exp();
            for i in 0..2 {
                self.expected[i] += alpha * (commanded[i] - self.expected[i]);
            }
        }
        match self.phase {
            Phase::Idle => self.watch(obs, out),
            Phase::InPush => self.collect(obs, out),
            Phase::Cooldown => {
                if obs.stamp_ns >= self.cooldown_until_ns {
                    self.phase = Phase::Idle;
                    // Re-anchor the expectation on what the blimp does now.
                    if obs.tracked {
                        self.expected = obs.velocity;
                    }
                    out.push(DetectorEvent::Armed);
                }
            }
        }
    }

    /// After the blimp was unseen since `seen_before`: the expectation is
    /// what it does now, and an onset, a deviation or a push from before the
    /// gap is over (the push at the gap's start).
    fn reanchor(
        &mut self,
        obs: Observation,
        seen_before: Option<u64>,
        out: &mut Vec<DetectorEvent>,
    ) {
        self.expected = obs.velocity;
        self.onset.clear();
        self.end_deviation(out);
        if self.phase == Phase::InPush {
            self.finish(seen_before.unwrap_or(obs.stamp_ns), out);
        }
    }

    fn sample(obs: &Observation) -> PushSample {
        PushSample {
            stamp_ns: obs.stamp_ns,
            position: obs.position,
            velocity: obs.velocity,
        }
    }

    fn watch(&mut self, obs: Observation, out: &mut Vec<DetectorEvent>) {
        if !obs.tracked {
            self.onset.clear();
            self.end_deviation(out);
            return;
        }
        let dv = [
            obs.velocity[0] - self.expected[0],
            obs.velocity[1] - self.expected[1],
        ];
        let dv = dv[0].hypot(dv[1]);
        self.follow_deviation(obs.stamp_ns, dv, out);
        if dv <= self.cfg.threshold_m_s {
            self.onset.clear();
            return;
        }
        self.onset.push(Self::sample(&obs));
        if self.onset.len() < self.cfg.onset_samples as usize {
            return;
        }
        // It is a push after all: not a weak shove.
        self.push_peak = self.deviation.take().map_or(dv, |d| d.peak.max(dv));
        self.push_id += 1;
        self.phase = Phase::InPush;
        self.sent = 0;
        self.collected = 0;
        self.pending.clear();
        out.push(DetectorEvent::Started {
            push_id: self.push_id,
        });
        // The onset samples are the push's first samples.
        let onset = std::mem::take(&mut self.onset);
        for s in onset {
            self.add(s, out);
        }
    }

    /// Track a deviation above `weak_shove_m_s`; report it when it ends
    /// (after [`WEAK_SHOVE_QUIET_NS`] back under the band, so one shove
    /// that wobbles across the band's edge is one report, not several).
    fn follow_deviation(&mut self, stamp_ns: u64, dv: f64, out: &mut Vec<DetectorEvent>) {
        if dv <= self.cfg.weak_shove_m_s {
            let quiet = self
                .deviation
                .is_some_and(|d| stamp_ns.saturating_sub(d.last_ns) >= WEAK_SHOVE_QUIET_NS);
            if quiet {
                self.end_deviation(out);
            }
            return;
        }
        let d = self.deviation.get_or_insert(Deviation {
            first_ns: stamp_ns,
            last_ns: stamp_ns,
            peak: 0.0,
            samples: 0,
        });
        d.last_ns = stamp_ns;
        d.peak = d.peak.max(dv);
        d.samples += 1;
    }

    fn end_deviation(&mut self, out: &mut Vec<DetectorEvent>) {
        let Some(d) = self.deviation.take() else {
            return;
        };
        if d.samples >= self.cfg.onset_samples {
            self.weak_shoves += 1;
            self.last_weak_peak = d.peak;
            out.push(DetectorEvent::WeakShove {
                peak_m_s: d.peak,
                duration_s: (d.last_ns - d.first_ns) as f64 * 1e-9,
            });
        }
    }

    fn collect(&mut self, obs: Observation, out: &mut Vec<DetectorEvent>) {
        if obs.tracked {
            let dv = (obs.velocity[0] - self.expected[0]).hypot(obs.velocity[1] - self.expected[1]);
            self.push_peak = self.push_peak.max(dv);
            self.add(Self::sample(&obs), out);
            return;
        }
        // A push starts on a tracked pose: it has a last one.
        let last = self.last_seen_ns.unwrap_or(obs.stamp_ns);
        let lost_for = obs.stamp_ns.saturating_sub(last) as f64 * 1e-9;
        if lost_for >= self.cfg.lost_timeout_s {
            self.finish(obs.stamp_ns, out);
        }
    }

    fn add(&mut self, s: PushSample, out: &mut Vec<DetectorEvent>) {
        if self.phase != Phase::InPush {
            return;
        }
        self.pending.push(s);
        self.collected += 1;
        if self.collected >= self.cfg.window_len() {
            self.finish(s.stamp_ns, out);
        } else if self.pending.len() > self.cfg.samples_per_step() {
            let step = self.cfg.samples_per_step();
            let samples: Vec<PushSample> = self.pending.drain(..step).collect();
            self.emit(samples, false, out);
        }
    }

    fn finish(&mut self, now_ns: u64, out: &mut Vec<DetectorEvent>) {
        let samples = std::mem::take(&mut self.pending);
        if !samples.is_empty() {
            self.emit(samples, true, out);
        }
        self.phase = Phase::Cooldown;
        self.cooldown_until_ns = now_ns + (self.cfg.cooldown_s * 1e9) as u64;
    }

    fn emit(&mut self, samples: Vec<PushSample>, last: bool, out: &mut Vec<DetectorEvent>) {
        let first_index = self.sent;
        self.sent += samples.len() as u32;
        out.push(DetectorEvent::Increment {
            push_id: self.push_id,
            first_index,
            samples,
            last,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT_NS: u64 = 8_333_333;

    fn obs(i: u64, v: [f64; 2]) -> Observation {
        Observation {
            stamp_ns: 1_000_000_000 + i * DT_NS,
            position: [i as f64 * 0.001, 0.0],
            velocity: v,
            tracked: true,
        }
    }

    /// A detector that has seen the blimp at rest just before pose 0 (its
    /// first tracked pose anchors what it expects).
    fn at_rest(cfg: DetectorConfig) -> PushDetector {
        let mut d = PushDetector::new(cfg).unwrap();
        let mut out = Vec::new();
        d.observe(
            Observation {
                stamp_ns: 1_000_000_000 - DT_NS,
                ..obs(0, [0.0, 0.0])
            },
            [0.0, 0.0],
            &mut out,
        );
        assert!(out.is_empty());
        d
    }

    fn run(
        d: &mut PushDetector,
        range: std::ops::Range<u64>,
        v: [f64; 2],
        cmd: [f64; 2],
    ) -> Vec<DetectorEvent> {
        let mut out = Vec::new();
        for i in range {
            d.observe(obs(i, v), cmd, &mut out);
        }
        out
    }

    fn increments(events: &[DetectorEvent]) -> Vec<(u32, usize, bool)> {
        events
            .iter()
            .filter_map(|e| match e {
                DetectorEvent::Increment {
                    first_index,
                    samples,
                    last,
                    ..
                } => Some((*first_index, samples.len(), *last)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_shove_opens_a_window_of_n_tau_samples_in_step_increments() {
        let mut d = at_rest(DetectorConfig::default());
        assert!(run(&mut d, 0..50, [0.0, 0.0], [0.0, 0.0]).is_empty());
        let ev = run(&mut d, 50..50 + 700, [0.4, 0.1], [0.0, 0.0]);
        assert_eq!(ev[0], DetectorEvent::Started { push_id: 1 });
        let inc = increments(&ev);
        let total: usize = inc.iter().map(|i| i.1).sum();
        assert_eq!(total, 600, "N_τ = 5 s · 120 Hz");
        assert!(inc[..inc.len() - 1].iter().all(|i| i.1 == 12 && !i.2));
        assert!(inc.last().unwrap().2, "the final increment is marked last");
        // Indices are contiguous.
        let mut next = 0;
        for (first, len, _) in &inc {
            assert_eq!(*first, next);
            next += *len as u32;
        }
        assert_eq!(d.phase(), Phase::Cooldown);
    }

    #[test]
    fn noise_below_the_threshold_and_short_blips_are_not_pushes() {
        let mut d = at_rest(DetectorConfig::default());
        assert!(run(&mut d, 0..100, [0.05, -0.05], [0.0, 0.0]).is_empty());
        // Two deviating samples (onset needs three), then back to normal.
        let mut out = Vec::new();
        d.observe(obs(100, [0.5, 0.0]), [0.0, 0.0], &mut out);
        d.observe(obs(101, [0.5, 0.0]), [0.0, 0.0], &mut out);
        d.observe(obs(102, [0.0, 0.0]), [0.0, 0.0], &mut out);
        // No push (and the 0.07 m/s deviation is not over yet: no weak shove either).
        assert!(out.is_empty(), "{out:?}");
        assert_eq!(d.phase(), Phase::Idle);
    }

    #[test]
    fn a_blimp_speeding_up_after_a_new_command_is_not_a_push() {
        // The controller's lag: the measured velocity follows the command with τ.
        let cfg = DetectorConfig::default();
        let mut d = PushDetector::new(cfg.clone()).unwrap();
        let mut out = Vec::new();
        let mut v = 0.0;
        for i in 0..600 {
            let dt = DT_NS as f64 * 1e-9;
            v += (1.0 - (-dt / cfg.controller_tau_s).exp()) * (0.4 - v);
            d.observe(obs(i, [v, 0.0]), [0.4, 0.0], &mut out);
        }
        assert!(out.is_empty(), "{out:?}");
    }

    #[test]
    fn lost_tracking_ends_the_push_early_with_a_last_increment() {
        let mut d = at_rest(DetectorConfig::default());
        let mut ev = run(&mut d, 0..40, [0.4, 0.0], [0.0, 0.0]);
        for i in 40..80 {
            d.observe(
                Observation {
                    tracked: false,
                    ..obs(i, [0.0, 0.0])
                },
                [0.0, 0.0],
                &mut ev,
            );
        }
        let inc = increments(&ev);
        assert_eq!(inc.iter().map(|i| i.1).sum::<usize>(), 40);
        assert!(inc.last().unwrap().2);
        assert_eq!(inc.iter().filter(|i| i.2).count(), 1);
        assert_eq!(d.phase(), Phase::Cooldown);
    }

    #[test]
    fn a_glide_through_a_gap_in_the_poses_is_not_a_push() {
        // Streaming at 0.3 m/s (the detector's first pose already moving:
        // a detector restarted mid-flight); the link goes down for 1 s (no
        // poses), this radio holds zero meanwhile, but the blimp never got
        // the zero and glided on.
        let mut d = PushDetector::new(DetectorConfig::default()).unwrap();
        assert!(run(&mut d, 0..240, [0.3, 0.0], [0.3, 0.0]).is_empty());
        // When the poses come back the blimp still glides at 0.3, and from
        // then on it gets the zero and follows it (with the lag): no push.
        let cfg = DetectorConfig::default();
        let mut out = Vec::new();
        let mut v = 0.3;
        for i in 240..640 {
            d.observe(obs(i + 120, [v, 0.0]), [0.0, 0.0], &mut out);
            v += (1.0 - (-(DT_NS as f64 * 1e-9) / cfg.controller_tau_s).exp()) * (0.0 - v);
        }
        assert!(out.is_empty(), "{out:?}");
        // (Without the re-anchoring the first poses after the gap, 0.3 m/s
        // against the zero the lag had reached, were a push.) A shove after
        // the gap is one.
        let ev = run(&mut d, 760..770, [0.0, 0.5], [0.0, 0.0]);
        assert!(
            ev.contains(&DetectorEvent::Started { push_id: 1 }),
            "{ev:?}"
        );
    }

    #[test]
    fn a_gap_in_the_poses_ends_the_push_under_way() {
        let mut d = at_rest(DetectorConfig::default());
        let mut ev = run(&mut d, 0..40, [0.4, 0.0], [0.0, 0.0]);
        assert!(ev.contains(&DetectorEvent::Started { push_id: 1 }));
        // 60 poses missing (0.5 s), then one more.
        ev.extend(run(&mut d, 100..101, [0.4, 0.0], [0.0, 0.0]));
        let inc = increments(&ev);
        assert_eq!(
            inc.iter().map(|i| i.1).sum::<usize>(),
            40,
            "the window ends at the gap"
        );
        assert!(inc.last().unwrap().2);
        assert_eq!(d.phase(), Phase::Cooldown);
    }

    #[test]
    fn the_cooldown_holds_off_a_second_push_then_rearms() {
        let mut d = at_rest(DetectorConfig::default());
        run(&mut d, 0..605, [0.4, 0.0], [0.0, 0.0]);
        assert_eq!(d.phase(), Phase::Cooldown);
        // Still moving fast just after: no new push during the cooldown.
        let ev = run(&mut d, 605..700, [0.4, 0.0], [0.0, 0.0]);
        assert!(ev.is_empty(), "{ev:?}");
        let ev = run(&mut d, 700..900, [0.0, 0.0], [0.0, 0.0]);
        assert!(ev.contains(&DetectorEvent::Armed));
        let ev = run(&mut d, 900..910, [0.0, 0.5], [0.0, 0.0]);
        assert!(ev.contains(&DetectorEvent::Started { push_id: 2 }));
    }

    fn weak_shoves(events: &[DetectorEvent]) -> Vec<(f64, f64)> {
        events
            .iter()
            .filter_map(|e| match e {
                DetectorEvent::WeakShove {
                    peak_m_s,
                    duration_s,
                } => Some((*peak_m_s, *duration_s)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_shove_below_the_threshold_is_reported_once_when_it_ends_and_is_no_push() {
        let mut d = at_rest(DetectorConfig::default());
        run(&mut d, 0..50, [0.0, 0.0], [0.0, 0.0]);
        // 0.09 m/s for 24 samples (0.2 s), a wobble back under the band and
        // up again (one shove), then still again for 0.4 s.
        let mut during = run(&mut d, 50..70, [0.09, 0.0], [0.0, 0.0]);
        during.extend(run(&mut d, 70..72, [0.03, 0.0], [0.0, 0.0]));
        during.extend(run(&mut d, 72..74, [0.09, 0.0], [0.0, 0.0]));
        during.extend(run(&mut d, 74..100, [0.0, 0.0], [0.0, 0.0]));
        assert!(
            during.is_empty(),
            "nothing until 0.3 s after it ends: {during:?}"
        );
        let after = run(&mut d, 100..130, [0.0, 0.0], [0.0, 0.0]);
        let weak = weak_shoves(&after);
        assert_eq!(weak.len(), 1, "{after:?}");
        assert!((weak[0].0 - 0.09).abs() < 1e-12);
        assert!((weak[0].1 - 23.0 * DT_NS as f64 * 1e-9).abs() < 1e-6);
        assert_eq!(d.weak_shoves(), (1, weak[0].0));
        assert_eq!(d.phase(), Phase::Idle);
        assert_eq!(d.push_id(), 0);
    }

    #[test]
    fn noise_and_a_push_are_not_weak_shoves() {
        let mut d = at_rest(DetectorConfig::default());
        // Mocap-like noise under 0.06 m/s, and two samples above it.
        let mut ev = run(&mut d, 0..100, [0.03, -0.03], [0.0, 0.0]);
        ev.extend(run(&mut d, 100..102, [0.08, 0.0], [0.0, 0.0]));
        ev.extend(run(&mut d, 102..110, [0.0, 0.0], [0.0, 0.0]));
        assert!(weak_shoves(&ev).is_empty(), "{ev:?}");
        // A real push rises through the weak band on its way up.
        ev.extend(run(&mut d, 110..113, [0.08, 0.0], [0.0, 0.0]));
        ev.extend(run(&mut d, 113..900, [0.4, 0.0], [0.0, 0.0]));
        assert!(ev.contains(&DetectorEvent::Started { push_id: 1 }));
        assert!(weak_shoves(&ev).is_empty(), "{ev:?}");
        assert!((d.push_peak() - 0.4).abs() < 1e-12);
    }

    /// The field named when the default config, edited by `edit`, is refused.
    fn refused_field(edit: fn(&mut DetectorConfig)) -> &'static str {
        let mut cfg = DetectorConfig::default();
        edit(&mut cfg);
        PushDetector::new(cfg).unwrap_err().field
    }

    #[test]
    fn a_weak_shove_band_at_or_above_the_threshold_is_refused() {
        assert_eq!(refused_field(|c| c.weak_shove_m_s = 0.12), "weak_shove_m_s");
    }

    #[test]
    fn a_bad_config_names_its_field() {
        assert_eq!(refused_field(|c| c.step_hz = 500.0), "step_hz");
    }
}
