//! The simulated lab's parameters as one TOML-able value, with
//! `section.key=value` overrides for flags.

use crate::autopilot::AutopilotParams;
use crate::blimp::{BlimpParams, RadioYield};
use crate::mocap::MocapParams;
use crate::participant::ParticipantParams;
use crate::pointing::PointingParams;
use crate::speech::SpeechParams;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Everything the sim needs besides the scene and the filter's parameters.
/// Every field has a default; a file gives only what it changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    pub blimp: BlimpParams,
    pub mocap: MocapParams,
    pub autopilot: AutopilotParams,
    pub participant: ParticipantParams,
    pub speech: SpeechParams,
    /// How the camera and hint-gesture read a pointing hand.
    pub pointing: PointingParams,
    /// What the radio does during a push window: `coast` (default) or `brake`.
    pub radio_yield: RadioYield,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    #[error("unknown sim parameter `{key}` (known: {known})")]
    UnknownKey { key: String, known: String },
    #[error("sim parameter `{key}`: cannot use `{value}`: {reason}")]
    BadValue {
        key: String,
        value: String,
        reason: String,
    },
    #[error("sim parameter `{key}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        key: &'static str,
        value: f64,
        expected: &'static str,
    },
}

impl SimConfig {
    /// Every `section.key` that [`SimConfig::set`] accepts.
    pub fn keys() -> Vec<String> {
        let v = serde_json::to_value(SimConfig::default()).expect("plain data");
        let mut keys = Vec::new();
        if let serde_json::Value::Object(sections) = v {
            for (section, inner) in sections {
                match inner {
                    serde_json::Value::Object(fields) => {
                        keys.extend(fields.keys().map(|k| format!("{section}.{k}")))
                    }
                    _ => keys.push(section),
                }
            }
        }
        keys
    }

    /// Override one parameter, e.g. `participant.push_direction_sd_deg` = `25`.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ConfigError> {
        let unknown = || ConfigError::UnknownKey {
            key: key.to_string(),
            known: Self::keys().join(", "),
        };
        let mut tree = serde_json::to_value(*self).expect("plain data");
        let mut slot = &mut tree;
        for part in key.split('.') {
            slot = slot.get_mut(part).ok_or_else(unknown)?;
        }
        if slot.is_object() {
            return Err(unknown());
        }
        let parsed: serde_json::Value = match serde_json::from_str(value.trim()) {
            Ok(v @ (serde_json::Value::Number(_) | serde_json::Value::Bool(_))) => v,
            _ => serde_json::Value::String(value.trim().to_string()),
        };
        *slot = parsed;
        *self = serde_json::from_value(tree).map_err(|e| ConfigError::BadValue {
            key: key.to_string(),
            value: value.to_string(),
            reason: e.to_string(),
        })?;
        Ok(())
    }

    /// Reject values that would make the physics or the participant meaningless.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let checks: [(&'static str, f64, bool, &'static str); 14] = [
            (
                "blimp.controller_tau_s",
                self.blimp.controller_tau_s,
                self.blimp.controller_tau_s > 0.0,
                "> 0",
            ),
            (
                "blimp.drag_tau_s",
                self.blimp.drag_tau_s,
                self.blimp.drag_tau_s > 0.0,
                "> 0",
            ),
            (
                "blimp.speed_limit_mps",
                self.blimp.speed_limit_mps,
                self.blimp.speed_limit_mps > 0.0,
                "> 0",
            ),
            (
                "blimp.yaw_rate_deg_s",
                self.blimp.yaw_rate_deg_s,
                self.blimp.yaw_rate_deg_s > 0.0,
                "> 0",
            ),
            (
                "blimp.body_radius_m",
                self.blimp.body_radius_m,
                self.blimp.body_radius_m >= 0.0,
                ">= 0",
            ),
            (
                "mocap.position_noise_m",
                self.mocap.position_noise_m,
                self.mocap.position_noise_m >= 0.0,
                ">= 0",
            ),
            (
                "mocap.velocity_noise_mps",
                self.mocap.velocity_noise_mps,
                self.mocap.velocity_noise_mps >= 0.0,
                ">= 0",
            ),
            (
                "speech.word_error_rate",
                self.speech.word_error_rate,
                (0.0..=1.0).contains(&self.speech.word_error_rate),
                "in [0, 1]",
            ),
            (
                "speech.decode_latency_s",
                self.speech.decode_latency_s,
                self.speech.decode_latency_s >= 0.0,
                ">= 0",
            ),
            (
                "pointing.direction_sd_deg",
                self.pointing.direction_sd_deg,
                self.pointing.direction_sd_deg >= 0.0,
                ">= 0",
            ),
            (
                "pointing.latency_s",
                self.pointing.latency_s,
                self.pointing.latency_s >= 0.0,
                ">= 0",
            ),
            (
                "participant.watch_s",
                self.participant.watch_s,
                self.participant.watch_s >= 0.0,
                ">= 0",
            ),
            (
                "participant.push_speed_mps",
                self.participant.push_speed_mps,
                self.participant.push_speed_mps > self.participant.push_speed_spread_mps.abs(),
                "> push_speed_spread_mps",
            ),
            (
                "participant.catch_fraction",
                self.participant.catch_fraction,
                (0.0..=1.0).contains(&self.participant.catch_fraction),
                "in [0, 1]",
            ),
        ];
        for (key, value, ok, expected) in checks {
            if !value.is_finite() || !ok {
                return Err(ConfigError::OutOfRange {
                    key,
                    value,
                    expected,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_changes_one_field_and_names_unknown_keys() {
        let mut c = SimConfig::default();
        c.set("participant.push_direction_sd_deg", "25").unwrap();
        assert_eq!(c.participant.push_direction_sd_deg, 25.0);
        c.set("radio_yield", "brake").unwrap();
        assert_eq!(c.radio_yield, RadioYield::Brake);
        c.set("blimp.substeps", "8").unwrap();
        assert_eq!(c.blimp.substeps, 8);
        c.set("autopilot.speed_by_posterior", "true").unwrap();
        assert!(c.autopilot.speed_by_posterior);
        let e = c.set("participant.push_sd", "3").unwrap_err().to_string();
        assert!(
            e.contains("participant.push_sd") && e.contains("participant.watch_s"),
            "{e}"
        );
        assert!(c.set("participant", "3").is_err());
        assert!(c.set("speech.word_error_rate", "often").is_err());
        c.set("speech.word_error_rate", "2").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("word_error_rate"));
    }
}
