//! What the radio commands on each tick, and why: the LDS velocity law with
//! its speed limit, yielding to pushes, and the safety watchdog. Pure: inputs
//! and the current time in, a decision out.

use hint_intent::frames::wrap_pi;
use serde::{Deserialize, Serialize};

/// How the radio yields while a person pushes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum YieldMode {
    /// No velocity command: the blimp coasts on drag (the paper's behaviour).
    Coast,
    /// Zero velocity: the onboard controller brakes the blimp.
    Brake,
}

/// The radio's control parameters (TOML `[control]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Setpoint rate (Hz). The Crazyflie firmware needs at least 20 Hz.
    pub rate_hz: f64,
    /// Speed limit of the commanded velocity (m/s).
    pub max_speed_m_s: f64,
    /// A pose older than this is stale (ms).
    pub pose_timeout_ms: f64,
    /// An estimate older than this is stale (ms); the filter republishes its
    /// estimate at a steady rate, so silence means it is down.
    pub estimate_timeout_ms: f64,
    pub yield_mode: YieldMode,
    /// Yaw-rate command = gain · heading error towards the velocity (1/s).
    pub yaw_gain: f64,
    /// Yaw-rate limit (deg/s).
    pub max_yaw_rate_deg_s: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            max_speed_m_s: 0.5,
            pose_timeout_ms: 100.0,
            estimate_timeout_ms: 500.0,
            yield_mode: YieldMode::Coast,
            yaw_gain: 1.0,
            max_yaw_rate_deg_s: 45.0,
        }
    }
}

/// A control parameter out of range (names the field).
pub type ControlConfigError = hint_runtime::OutOfRange;

impl ControlConfig {
    pub fn validate(&self) -> Result<(), ControlConfigError> {
        hint_runtime::check_ranges(&[
            (
                "rate_hz",
                self.rate_hz,
                (20.0..=1000.0).contains(&self.rate_hz),
                "in [20, 1000] (the firmware levels out below 20 Hz)",
            ),
            (
                "max_speed_m_s",
                self.max_speed_m_s,
                self.max_speed_m_s > 0.0 && self.max_speed_m_s <= 5.0,
                "in (0, 5]",
            ),
            (
                "pose_timeout_ms",
                self.pose_timeout_ms,
                self.pose_timeout_ms > 0.0,
                "> 0",
            ),
            (
                "estimate_timeout_ms",
                self.estimate_timeout_ms,
                self.estimate_timeout_ms > 0.0,
                "> 0",
            ),
            ("yaw_gain", self.yaw_gain, self.yaw_gain >= 0.0, ">= 0"),
            (
                "max_yaw_rate_deg_s",
                self.max_yaw_rate_deg_s,
                self.max_yaw_rate_deg_s >= 0.0,
                ">= 0",
            ),
        ])?;
        Ok(())
    }
}

/// The latest pose the radio has, with its stamp (monotonic ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseInput {
    pub stamp_ns: u64,
    pub position: [f64; 2],
    pub heading: f64,
    pub tracked: bool,
}

/// The latest committed intent the radio has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntentInput {
    pub stamp_ns: u64,
    /// False until the filter has committed on real evidence: the radio holds still.
    pub committed_on_evidence: bool,
    pub goal: [f64; 2],
    /// A, row-major.
    pub a: [f64; 4],
    pub seq: u64,
}

/// Why the radio sends what it sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Reason {
    /// Flying the committed intent.
    Streaming,
    /// No commitment yet: holding still.
    Holding,
    Yielding(YieldMode),
    StalePose,
    StaleEstimate,
    NoPose,
    NoEstimate,
    EStop,
}

impl Reason {
    /// The watchdog reasons: zero velocity because an input is missing or old.
    pub fn is_watchdog(self) -> bool {
        matches!(
            self,
            Self::StalePose | Self::StaleEstimate | Self::NoPose | Self::NoEstimate
        )
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub reason: Reason,
    /// World-frame velocity (m/s); None when coasting (send no setpoint).
    pub velocity: Option<[f64; 2]>,
    pub yaw_rate: f64,
    /// The estimate the command came from (0 if none).
    pub estimate_seq: u64,
    /// The pose stamp the command came from (0 if none).
    pub pose_stamp_ns: u64,
}

/// One tick's inputs.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs {
    pub pose: Option<PoseInput>,
    pub intent: Option<IntentInput>,
    pub pushing: bool,
    pub estop: bool,
}

/// ẋ_d = A(x − x*), scaled down to the speed limit if faster.
pub fn lds_velocity(a: [f64; 4], goal: [f64; 2], x: [f64; 2], max_speed: f64) -> [f64; 2] {
    let d = [x[0] - goal[0], x[1] - goal[1]];
    let v = [a[0] * d[0] + a[1] * d[1], a[2] * d[0] + a[3] * d[1]];
    let speed = v[0].hypot(v[1]);
    if speed > max_speed {
        [v[0] * max_speed / speed, v[1] * max_speed / speed]
    } else {
        v
    }
}

/// Decide this tick's command.
pub fn decide(cfg: &ControlConfig, now_ns: u64, inp: &Inputs) -> Command {
    let zero = |reason, estimate_seq, pose_stamp_ns| Command {
        reason,
        velocity: Some([0.0, 0.0]),
        yaw_rate: 0.0,
        estimate_seq,
        pose_stamp_ns,
    };
    if inp.estop {
        return zero(Reason::EStop, 0, 0);
    }
    let age_ms = |stamp: u64| now_ns.saturating_sub(stamp) as f64 * 1e-6;
    let Some(pose) = inp.pose else {
        return zero(Reason::NoPose, 0, 0);
    };
    if !pose.tracked || age_ms(pose.stamp_ns) > cfg.pose_timeout_ms {
        return zero(Reason::StalePose, 0, pose.stamp_ns);
    }
    if inp.pushing {
        return match cfg.yield_mode {
            YieldMode::Coast => Command {
                reason: Reason::Yielding(YieldMode::Coast),
                velocity: None,
                yaw_rate: 0.0,
                estimate_seq: 0,
                pose_stamp_ns: pose.stamp_ns,
            },
            YieldMode::Brake => zero(Reason::Yielding(YieldMode::Brake), 0, pose.stamp_ns),
        };
    }
    let Some(intent) = inp.intent else {
        return zero(Reason::NoEstimate, 0, pose.stamp_ns);
    };
    if age_ms(intent.stamp_ns) > cfg.estimate_timeout_ms {
        return zero(Reason::StaleEstimate, intent.seq, pose.stamp_ns);
    }
    if !intent.committed_on_evidence {
        return zero(Reason::Holding, intent.seq, pose.stamp_ns);
    }
    let v = lds_velocity(intent.a, intent.goal, pose.position, cfg.max_speed_m_s);
    // Turn to face the direction of travel; not at all when nearly stopped.
    let speed = v[0].hypot(v[1]);
    let yaw_rate = if speed > 0.02 {
        let err = wrap_pi(v[1].atan2(v[0]) - pose.heading);
        let limit = cfg.max_yaw_rate_deg_s.to_radians();
        (cfg.yaw_gain * err).clamp(-limit, limit)
    } else {
        0.0
    };
    Command {
        reason: Reason::Streaming,
        velocity: Some(v),
        yaw_rate,
        estimate_seq: intent.seq,
        pose_stamp_ns: pose.stamp_ns,
    }
}

/// Logs a change of reason once, not once per tick.
#[derive(Debug, Default)]
pub struct ReasonLog {
    last: Option<Reason>,
}

impl ReasonLog {
    /// Some(previous) when `reason` differs from the last one seen.
    pub fn changed(&mut self, reason: Reason) -> Option<Option<Reason>> {
        if self.last == Some(reason) {
            None
        } else {
            Some(self.last.replace(reason))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn inputs(now: u64) -> Inputs {
        Inputs {
            pose: Some(PoseInput {
                stamp_ns: now - 5 * MS,
                position: [0.0, 0.0],
                heading: 0.0,
                tracked: true,
            }),
            intent: Some(IntentInput {
                stamp_ns: now - 50 * MS,
                committed_on_evidence: true,
                goal: [1.0, 0.0],
                a: [-1.0, 0.0, 0.0, -1.0],
                seq: 7,
            }),
            pushing: false,
            estop: false,
        }
    }

    #[test]
    fn streams_the_lds_velocity_clamped_to_the_speed_limit() {
        let cfg = ControlConfig::default();
        let now = 10_000 * MS;
        let c = decide(&cfg, now, &inputs(now));
        assert_eq!(c.reason, Reason::Streaming);
        // A = −I, x − x* = (−1, 0): ẋ = (1, 0), clamped to 0.5 m/s.
        assert_eq!(c.velocity, Some([0.5, 0.0]));
        assert_eq!(c.estimate_seq, 7);
        let slow = lds_velocity([-1.0, 0.0, 0.0, -2.0], [0.0, 0.0], [0.1, 0.1], 0.5);
        assert!((slow[0] + 0.1).abs() < 1e-12 && (slow[1] + 0.2).abs() < 1e-12);
    }

    #[test]
    fn turns_towards_the_direction_of_travel() {
        let cfg = ControlConfig::default();
        let now = 10_000 * MS;
        let mut inp = inputs(now);
        inp.intent.as_mut().unwrap().goal = [0.0, -1.0]; // to the right of a robot facing +x
        let c = decide(&cfg, now, &inp);
        assert!(c.yaw_rate < 0.0, "clockwise turn, {}", c.yaw_rate);
    }

    #[test]
    fn the_watchdog_zeroes_on_stale_or_missing_inputs() {
        let cfg = ControlConfig::default();
        let now = 10_000 * MS;
        let mut inp = inputs(now);
        inp.pose.as_mut().unwrap().stamp_ns = now - 150 * MS;
        assert_eq!(decide(&cfg, now, &inp).reason, Reason::StalePose);
        let mut inp = inputs(now);
        inp.intent.as_mut().unwrap().stamp_ns = now - 800 * MS;
        let c = decide(&cfg, now, &inp);
        assert_eq!(
            (c.reason, c.velocity),
            (Reason::StaleEstimate, Some([0.0, 0.0]))
        );
        let mut inp = inputs(now);
        inp.pose.as_mut().unwrap().tracked = false;
        assert_eq!(decide(&cfg, now, &inp).reason, Reason::StalePose);
        assert_eq!(
            decide(
                &cfg,
                now,
                &Inputs {
                    pose: None,
                    ..inputs(now)
                }
            )
            .reason,
            Reason::NoPose
        );
        assert_eq!(
            decide(
                &cfg,
                now,
                &Inputs {
                    intent: None,
                    ..inputs(now)
                }
            )
            .reason,
            Reason::NoEstimate
        );
        assert!(Reason::StaleEstimate.is_watchdog() && !Reason::Streaming.is_watchdog());
    }

    #[test]
    fn yields_during_a_push_and_holds_before_the_first_commitment() {
        let now = 10_000 * MS;
        let coast = decide(
            &ControlConfig::default(),
            now,
            &Inputs {
                pushing: true,
                ..inputs(now)
            },
        );
        assert_eq!(
            (coast.reason, coast.velocity),
            (Reason::Yielding(YieldMode::Coast), None)
        );
        let brake_cfg = ControlConfig {
            yield_mode: YieldMode::Brake,
            ..ControlConfig::default()
        };
        let brake = decide(
            &brake_cfg,
            now,
            &Inputs {
                pushing: true,
                ..inputs(now)
            },
        );
        assert_eq!(brake.velocity, Some([0.0, 0.0]));
        let mut inp = inputs(now);
        inp.intent.as_mut().unwrap().committed_on_evidence = false;
        assert_eq!(
            decide(&ControlConfig::default(), now, &inp).reason,
            Reason::Holding
        );
        let e = decide(
            &ControlConfig::default(),
            now,
            &Inputs {
                estop: true,
                ..inputs(now)
            },
        );
        assert_eq!((e.reason, e.velocity), (Reason::EStop, Some([0.0, 0.0])));
    }

    #[test]
    fn a_reason_is_logged_once_per_change() {
        let mut log = ReasonLog::default();
        assert_eq!(log.changed(Reason::Streaming), Some(None));
        assert_eq!(log.changed(Reason::Streaming), None);
        assert_eq!(
            log.changed(Reason::StalePose),
            Some(Some(Reason::Streaming))
        );
    }

    #[test]
    fn a_bad_config_names_its_field() {
        let cfg = ControlConfig {
            rate_hz: 5.0,
            ..ControlConfig::default()
        };
        assert_eq!(cfg.validate().unwrap_err().field, "rate_hz");
    }
}
