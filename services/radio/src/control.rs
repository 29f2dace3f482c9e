//! The radio's control parameters (TOML `[control]`) and their ranges.
//! Every watchdog bound has a maximum as well as a minimum: a bound of
//! `inf` (or an hour) would turn the watchdog off without saying so.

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

/// Largest `pose_timeout_ms`: at 120 Hz that is 120 missed frames, and a
/// blimp at the 0.5 m/s speed limit flies half a metre on the last pose.
pub const MAX_POSE_TIMEOUT_MS: f64 = 1000.0;
/// Largest `estimate_timeout_ms`: 50 missed heartbeats of the filter's 10 Hz.
pub const MAX_ESTIMATE_TIMEOUT_MS: f64 = 5000.0;
/// `push_state_timeout_ms` must exceed hint-push's steady republish period
/// (100 ms), or a live push would flicker in and out of the watchdog…
pub const MIN_PUSH_STATE_TIMEOUT_MS: f64 = 100.0;
/// …and stay below the filter's 1 s abandon of a silent push, so a dead
/// detector stops the blimp before the filter commits on what it got.
pub const MAX_PUSH_STATE_TIMEOUT_MS: f64 = 1000.0;

/// The radio's control parameters (TOML `[control]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// The rate of setpoints to the Crazyflie link (at most this often,
    /// the newest wins), and the watchdog's heartbeat while inputs stop (Hz).
    /// The Crazyflie firmware needs at least 20 Hz.
    pub rate_hz: f64,
    /// Speed limit of the commanded velocity (m/s).
    pub max_speed_m_s: f64,
    /// A pose older than this is stale (ms), at most [`MAX_POSE_TIMEOUT_MS`].
    pub pose_timeout_ms: f64,
    /// An estimate older than this is stale (ms), at most
    /// [`MAX_ESTIMATE_TIMEOUT_MS`]; the filter republishes its estimate at a
    /// steady rate, so silence means it is down.
    pub estimate_timeout_ms: f64,
    /// A push state saying "in a push" counts only this long after it was
    /// published (ms); hint-push republishes it every 100 ms and with each
    /// 10 Hz increment, so past this the detector is hung or dead.
    pub push_state_timeout_ms: f64,
    pub yield_mode: YieldMode,
    /// Yaw-rate command = gain · heading error towards the velocity (1/s).
    pub yaw_gain: f64,
    /// Yaw-rate limit (deg/s).
    pub max_yaw_rate_deg_s: f64,
    /// Poll for the next pose from this long before it is due until as long
    /// after (µs), instead of sleeping until it wakes the radio: the pose is
    /// then steered on without an idle core's wake-up (0.1–0.2 ms on the
    /// workstation), for at most 2 · this / the pose period of a core
    /// (measured: 0.45 % at 300 µs and 120 Hz, most polls ending when the
    /// pose comes). 0: sleep until it comes. At most 2000.
    pub pose_poll_us: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            max_speed_m_s: 0.5,
            pose_timeout_ms: 100.0,
            estimate_timeout_ms: 500.0,
            push_state_timeout_ms: 300.0,
            yield_mode: YieldMode::Coast,
            yaw_gain: 1.0,
            max_yaw_rate_deg_s: 45.0,
            pose_poll_us: 0.0,
        }
    }
}

/// A control parameter out of range (names the field).
pub type ControlConfigError = hint_runtime::OutOfRange;

impl ControlConfig {
    pub fn validate(&self) -> Result<(), ControlConfigError> {
        let within = |v: f64, lo: f64, hi: f64| v > lo && v <= hi;
        hint_runtime::check_ranges(&[
            (
                "control.rate_hz",
                self.rate_hz,
                (20.0..=1000.0).contains(&self.rate_hz),
                "in [20, 1000] (the firmware levels out below 20 Hz)",
            ),
            (
                "control.max_speed_m_s",
                self.max_speed_m_s,
                within(self.max_speed_m_s, 0.0, 5.0),
                "in (0, 5]",
            ),
            (
                "control.pose_timeout_ms",
                self.pose_timeout_ms,
                within(self.pose_timeout_ms, 0.0, MAX_POSE_TIMEOUT_MS),
                "in (0, 1000]",
            ),
            (
                "control.estimate_timeout_ms",
                self.estimate_timeout_ms,
                within(self.estimate_timeout_ms, 0.0, MAX_ESTIMATE_TIMEOUT_MS),
                "in (0, 5000]",
            ),
            (
                "control.push_state_timeout_ms",
                self.push_state_timeout_ms,
                within(
                    self.push_state_timeout_ms,
                    MIN_PUSH_STATE_TIMEOUT_MS,
                    MAX_PUSH_STATE_TIMEOUT_MS,
                ),
                "in (100, 1000] (above hint-push's 100 ms republish, below the filter's 1 s abandon)",
            ),
            (
                "control.yaw_gain",
                self.yaw_gain,
                self.yaw_gain >= 0.0,
                ">= 0",
            ),
            (
                "control.max_yaw_rate_deg_s",
                self.max_yaw_rate_deg_s,
                self.max_yaw_rate_deg_s >= 0.0,
                ">= 0",
            ),
            (
                "control.pose_poll_us",
                self.pose_poll_us,
                (0.0..=2000.0).contains(&self.pose_poll_us),
                "in [0, 2000]",
            ),
        ])?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field a `[control]` table is refused for.
    fn refused(text: &str) -> &'static str {
        let cfg: ControlConfig = hint_runtime::parse_toml(text).expect("parses");
        cfg.validate().expect_err(text).field
    }

    #[test]
    fn the_defaults_are_valid() {
        ControlConfig::default().validate().unwrap();
    }

    #[test]
    fn a_bad_config_names_its_field() {
        assert_eq!(refused("rate_hz = 5.0"), "control.rate_hz");
        assert_eq!(refused("max_speed_m_s = 0.0"), "control.max_speed_m_s");
        assert_eq!(refused("yaw_gain = -1.0"), "control.yaw_gain");
        assert_eq!(refused("pose_poll_us = -1.0"), "control.pose_poll_us");
        assert_eq!(refused("pose_poll_us = 2500.0"), "control.pose_poll_us");
        assert_eq!(refused("pose_poll_us = nan"), "control.pose_poll_us");
    }

    #[test]
    fn watchdog_bounds_above_their_maximum_are_refused() {
        for (text, field) in [
            ("pose_timeout_ms = inf", "control.pose_timeout_ms"),
            ("pose_timeout_ms = 1000.5", "control.pose_timeout_ms"),
            ("pose_timeout_ms = nan", "control.pose_timeout_ms"),
            ("estimate_timeout_ms = inf", "control.estimate_timeout_ms"),
            (
                "estimate_timeout_ms = 3600000.0",
                "control.estimate_timeout_ms",
            ),
            (
                "push_state_timeout_ms = inf",
                "control.push_state_timeout_ms",
            ),
            (
                "push_state_timeout_ms = 1500.0",
                "control.push_state_timeout_ms",
            ),
            // At or below hint-push's republish period a live push flickers.
            (
                "push_state_timeout_ms = 100.0",
                "control.push_state_timeout_ms",
            ),
        ] {
            assert_eq!(refused(text), field, "{text}");
        }
    }

    #[test]
    fn watchdog_bounds_at_their_maximum_are_accepted() {
        let cfg: ControlConfig = hint_runtime::parse_toml(
            "pose_timeout_ms = 1000.0\nestimate_timeout_ms = 5000.0\npush_state_timeout_ms = 1000.0",
        )
        .unwrap();
        cfg.validate().unwrap();
    }

    #[test]
    fn the_error_says_the_allowed_range() {
        let cfg: ControlConfig = hint_runtime::parse_toml("pose_timeout_ms = inf").unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(
            e.contains("control.pose_timeout_ms") && e.contains("1000"),
            "{e}"
        );
    }
}
