//! The router's `--config` file: its one tunable, the heartbeat.

use hint_service::ServiceConfig;
use serde::Deserialize;

/// `--config` (TOML). Without a file the defaults apply.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttentionConfig {
    /// The attention is republished at this rate when nothing changes, so
    /// the monitor can tell a quiet router from a dead one.
    pub heartbeat_hz: f64,
}

impl Default for AttentionConfig {
    fn default() -> Self {
        Self { heartbeat_hz: 2.0 }
    }
}

impl AttentionConfig {
    /// The heartbeat's period, ns.
    pub fn heartbeat_ns(&self) -> u64 {
        (1e9 / self.heartbeat_hz) as u64
    }
}

impl ServiceConfig for AttentionConfig {
    fn validate(&self) -> anyhow::Result<()> {
        Ok(hint_runtime::check_ranges(&[(
            "heartbeat_hz",
            self.heartbeat_hz,
            self.heartbeat_hz > 0.0,
            "> 0",
        )])?)
    }
}
