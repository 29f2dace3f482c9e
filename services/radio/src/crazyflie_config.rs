//! The `[crazyflie]` table of the radio config, and the link's timing. Kept
//! apart from the link itself so that a radio built without the
//! `crazyflie` feature still reads (and checks) a real lab's config, and
//! can say why it will not fly it.

use serde::{Deserialize, Serialize};
use std::time::Duration;

/// The `[crazyflie]` table of the radio config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrazyflieConfig {
    /// `radio://0/80/2M/E7E7E7E7E7`, `usb://0` or `udp://127.0.0.1:19850`.
    pub uri: String,
    /// Link open plus crazyflie-lib's handshake (ms).
    pub connect_timeout_ms: u64,
    /// A liveness ping (the link echo) this often (ms)…
    pub ping_period_ms: u64,
    /// …unanswered this long: the link is lost (ms).
    pub link_timeout_ms: u64,
    /// Reconnect backoff: the first delay, doubling up to the last (ms).
    pub reconnect_min_ms: u64,
    pub reconnect_max_ms: u64,
}

impl Default for CrazyflieConfig {
    fn default() -> Self {
        Self {
            uri: "radio://0/80/2M/E7E7E7E7E7".into(),
            connect_timeout_ms: 5000,
            ping_period_ms: 200,
            link_timeout_ms: 300,
            reconnect_min_ms: 100,
            reconnect_max_ms: 2000,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CrazyflieConfigError {
    #[error("`crazyflie.uri` = {0:?}: expected radio://N/CHANNEL/RATE/ADDRESS, usb://N or udp://HOST:PORT")]
    Uri(String),
    #[error(transparent)]
    Range(#[from] hint_runtime::OutOfRange),
}

impl CrazyflieConfig {
    pub fn validate(&self) -> Result<(), CrazyflieConfigError> {
        let scheme_ok = ["radio://", "usb://", "udp://"]
            .iter()
            .any(|s| self.uri.starts_with(s));
        let udp_ok = self.uri.strip_prefix("udp://").is_none_or(|hp| {
            hp.rsplit_once(':')
                .is_some_and(|(_, p)| p.parse::<u16>().is_ok())
        });
        if !(scheme_ok && udp_ok) {
            return Err(CrazyflieConfigError::Uri(self.uri.clone()));
        }
        let ms = |v: u64| v as f64;
        hint_runtime::check_ranges(&[
            (
                "crazyflie.connect_timeout_ms",
                ms(self.connect_timeout_ms),
                self.connect_timeout_ms >= 100,
                ">= 100",
            ),
            (
                "crazyflie.ping_period_ms",
                ms(self.ping_period_ms),
                self.ping_period_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.link_timeout_ms",
                ms(self.link_timeout_ms),
                self.link_timeout_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.reconnect_min_ms",
                ms(self.reconnect_min_ms),
                self.reconnect_min_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.reconnect_max_ms",
                ms(self.reconnect_max_ms),
                self.reconnect_max_ms >= self.reconnect_min_ms,
                ">= reconnect_min_ms",
            ),
        ])?;
        Ok(())
    }

    /// The session's timing, with setpoints at `rate_hz` (the `[control]` rate).
    pub fn timing(&self, rate_hz: f64) -> Timing {
        let ms = Duration::from_millis;
        Timing {
            setpoint_period: Duration::from_secs_f64(1.0 / rate_hz),
            connect_timeout: ms(self.connect_timeout_ms),
            ping_period: ms(self.ping_period_ms),
            link_timeout: ms(self.link_timeout_ms),
            reconnect_min: ms(self.reconnect_min_ms),
            reconnect_max: ms(self.reconnect_max_ms),
        }
    }
}

/// The link's timing (from the `[crazyflie]` config).
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub connect_timeout: Duration,
    /// A liveness ping (the link echo) this often…
    pub ping_period: Duration,
    /// …unanswered this long: the link is lost.
    pub link_timeout: Duration,
    pub reconnect_min: Duration,
    pub reconnect_max: Duration,
    /// At most one setpoint per this (the link's rate; the newest wins).
    pub setpoint_period: Duration,
}
