//! What the radio commands, and why: the LDS velocity law with its speed
//! limit, yielding to pushes, and the safety watchdog. Pure: inputs and the
//! current time in, a decision out.

pub use crate::control::{ControlConfig, YieldMode};
use hint_intent::frames::wrap_pi;

/// The latest pose the radio has, with its stamp (monotonic ns).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseInput {
    pub stamp_ns: u64,
    /// When the radio took it off the bus (monotonic ns; 0 if unknown):
    /// carried into the setpoint, so a latency tool can tell the hop's IPC
    /// from the radio's compute.
    pub received_ns: u64,
    pub position: [f64; 2],
    pub heading: f64,
    pub tracked: bool,
}

/// The latest committed intent the radio has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntentInput {
    pub stamp_ns: u64,
    /// The filter's commitments so far; 0 until it has committed on real
    /// evidence (the radio holds still until then).
    pub commitments: u64,
    pub goal: [f64; 2],
    /// A, row-major.
    pub a: [f64; 4],
    pub seq: u64,
}

/// The newest push state hint-push published, as the radio holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushInput {
    /// It says a push is open.
    pub in_push: bool,
    /// Its publish stamp (monotonic ns).
    pub stamp_ns: u64,
    /// False once its publisher was found dead.
    pub publisher_alive: bool,
    /// The filter's commitment count when the state arrived: a later
    /// commitment means the filter has closed the push (it abandons one whose
    /// increments stop), so a silent detector no longer holds the blimp.
    pub commitments_then: u64,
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
    /// A push is open by a state too old, or from a publisher found dead.
    StalePushState,
    NoPose,
    NoEstimate,
    EStop,
}

impl Reason {
    /// The watchdog reasons: zero velocity because an input is missing or old.
    pub fn is_watchdog(self) -> bool {
        matches!(
            self,
            Self::StalePose
                | Self::StaleEstimate
                | Self::StalePushState
                | Self::NoPose
                | Self::NoEstimate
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
    /// When the radio received that pose (0 if none).
    pub pose_received_ns: u64,
}

/// The inputs a decision is made on.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inputs {
    pub pose: Option<PoseInput>,
    pub intent: Option<IntentInput>,
    /// None before hint-push's first state.
    pub push: Option<PushInput>,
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

/// Decide the command for `inp` at `now_ns`. The watchdog's checks come
/// first (e-stop, pose, estimate, then the push state's own age), so no
/// yield ever outlives a dead input.
pub fn decide(cfg: &ControlConfig, now_ns: u64, inp: &Inputs) -> Command {
    let (pose_stamp_ns, pose_received_ns) =
        inp.pose.map_or((0, 0), |p| (p.stamp_ns, p.received_ns));
    let zero = |reason, estimate_seq| Command {
        reason,
        velocity: Some([0.0, 0.0]),
        yaw_rate: 0.0,
        estimate_seq,
        pose_stamp_ns,
        pose_received_ns,
    };
    if inp.estop {
        return Command {
            pose_stamp_ns: 0,
            pose_received_ns: 0,
            ..zero(Reason::EStop, 0)
        };
    }
    let age_ms = |stamp: u64| now_ns.saturating_sub(stamp) as f64 * 1e-6;
    let Some(pose) = inp.pose else {
        return zero(Reason::NoPose, 0);
    };
    if !pose.tracked || age_ms(pose.stamp_ns) > cfg.pose_timeout_ms {
        return zero(Reason::StalePose, 0);
    }
    let Some(intent) = inp.intent else {
        return zero(Reason::NoEstimate, 0);
    };
    if age_ms(intent.stamp_ns) > cfg.estimate_timeout_ms {
        return zero(Reason::StaleEstimate, intent.seq);
    }
    if let Some(push) = inp.push.filter(|p| p.in_push) {
        let live = push.publisher_alive && age_ms(push.stamp_ns) <= cfg.push_state_timeout_ms;
        if live {
            return match cfg.yield_mode {
                YieldMode::Coast => Command {
                    velocity: None,
                    ..zero(Reason::Yielding(YieldMode::Coast), 0)
                },
                YieldMode::Brake => zero(Reason::Yielding(YieldMode::Brake), 0),
            };
        }
        if intent.commitments <= push.commitments_then {
            return zero(Reason::StalePushState, intent.seq);
        }
        // A commitment after the push's last word: the filter closed it.
    }
    if intent.commitments == 0 {
        return zero(Reason::Holding, intent.seq);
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
        pose_stamp_ns,
        pose_received_ns,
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
                received_ns: now - 4 * MS,
                position: [0.0, 0.0],
                heading: 0.0,
                tracked: true,
            }),
            intent: Some(IntentInput {
                stamp_ns: now - 50 * MS,
                commitments: 1,
                goal: [1.0, 0.0],
                a: [-1.0, 0.0, 0.0, -1.0],
                seq: 7,
            }),
            push: None,
            estop: false,
        }
    }

    /// A push state published `age_ms` ago, with the filter at one commitment.
    fn push(now: u64, in_push: bool, age_ms: u64) -> Option<PushInput> {
        Some(PushInput {
            in_push,
            stamp_ns: now - age_ms * MS,
            publisher_alive: true,
            commitments_then: 1,
        })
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
                push: push(now, true, 50),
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
                push: push(now, true, 50),
                ..inputs(now)
            },
        );
        assert_eq!(brake.velocity, Some([0.0, 0.0]));
        let mut inp = inputs(now);
        inp.intent.as_mut().unwrap().commitments = 0;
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
    fn a_fresh_push_state_yields_and_a_stale_one_is_the_watchdog() {
        let cfg = ControlConfig::default(); // push_state_timeout_ms = 300
        let now = 10_000 * MS;
        let with = |push| {
            decide(
                &cfg,
                now,
                &Inputs {
                    push,
                    ..inputs(now)
                },
            )
        };
        assert_eq!(
            with(push(now, true, 250)).reason,
            Reason::Yielding(YieldMode::Coast)
        );
        let stale = with(push(now, true, 350));
        assert_eq!(
            (stale.reason, stale.velocity),
            (Reason::StalePushState, Some([0.0, 0.0]))
        );
        assert!(Reason::StalePushState.is_watchdog());
        // An old state that says "no push" holds nothing back.
        assert_eq!(with(push(now, false, 5000)).reason, Reason::Streaming);
    }

    #[test]
    fn a_push_whose_publisher_died_is_the_watchdog_however_fresh() {
        let now = 10_000 * MS;
        let mut p = push(now, true, 10);
        p.as_mut().unwrap().publisher_alive = false;
        let inp = Inputs {
            push: p,
            ..inputs(now)
        };
        let c = decide(&ControlConfig::default(), now, &inp);
        assert_eq!(
            (c.reason, c.velocity),
            (Reason::StalePushState, Some([0.0, 0.0]))
        );
    }

    #[test]
    fn a_commitment_after_the_stale_push_state_flies_again() {
        let now = 10_000 * MS;
        let mut inp = Inputs {
            push: push(now, true, 2000),
            ..inputs(now)
        };
        inp.intent.as_mut().unwrap().commitments = 2; // the filter closed the push
        let c = decide(&ControlConfig::default(), now, &inp);
        assert_eq!(
            (c.reason, c.velocity),
            (Reason::Streaming, Some([0.5, 0.0]))
        );
    }

    #[test]
    fn a_stale_estimate_wins_over_a_push() {
        let now = 10_000 * MS;
        let mut inp = Inputs {
            push: push(now, true, 10),
            ..inputs(now)
        };
        inp.intent.as_mut().unwrap().stamp_ns = now - 800 * MS;
        assert_eq!(
            decide(&ControlConfig::default(), now, &inp).reason,
            Reason::StaleEstimate
        );
    }

    #[test]
    fn the_command_carries_the_pose_it_was_made_from() {
        let now = 10_000 * MS;
        let c = decide(&ControlConfig::default(), now, &inputs(now));
        assert_eq!(
            (c.pose_stamp_ns, c.pose_received_ns),
            (now - 5 * MS, now - 4 * MS)
        );
    }
}
