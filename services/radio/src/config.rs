//! `hint-radio --config`: which link, the control law, the Crazyflie link.

use crate::control::ControlConfig;
use crate::crazyflie_config::{CrazyflieConfig, CrazyflieConfigError};
use serde::Deserialize;

#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LinkKind {
    /// The simulated lab (`hint-sim` reads the setpoint topic).
    #[default]
    Sim,
    /// A Crazyflie by the `[crazyflie]` table's `uri` (radio://, usb://, udp://).
    Crazyflie,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioConfig {
    #[serde(default)]
    pub link: LinkKind,
    #[serde(default)]
    pub control: ControlConfig,
    /// Required for `link = "crazyflie"` (its `uri` at least).
    pub crazyflie: Option<CrazyflieConfig>,
}

#[derive(Debug, thiserror::Error)]
pub enum RadioConfigError {
    #[error("`link = \"crazyflie\"` needs a `[crazyflie]` table with its `uri`")]
    NoCrazyflieTable,
    #[error("`link = \"crazyflie\"` (uri {0:?}): this hint-radio was built without the Crazyflie link; rebuild it with the `crazyflie` feature (the default: `cargo build -p hint-radio`)")]
    BuiltWithoutCrazyflie(String),
    #[error(transparent)]
    Control(#[from] hint_runtime::OutOfRange),
    #[error(transparent)]
    Crazyflie(#[from] CrazyflieConfigError),
}

impl RadioConfig {
    pub fn validate(&self) -> Result<(), RadioConfigError> {
        self.control.validate()?;
        match (self.link, &self.crazyflie) {
            (LinkKind::Crazyflie, None) => return Err(RadioConfigError::NoCrazyflieTable),
            (_, Some(cf)) => cf.validate()?,
            (LinkKind::Sim, None) => {}
        }
        if self.link == LinkKind::Crazyflie && !cfg!(feature = "crazyflie") {
            return Err(RadioConfigError::BuiltWithoutCrazyflie(
                self.crazyflie().uri.clone(),
            ));
        }
        Ok(())
    }

    /// The Crazyflie link's settings (defaults if the table is absent).
    pub fn crazyflie(&self) -> &CrazyflieConfig {
        static DEFAULT: std::sync::OnceLock<CrazyflieConfig> = std::sync::OnceLock::new();
        self.crazyflie
            .as_ref()
            .unwrap_or_else(|| DEFAULT.get_or_init(CrazyflieConfig::default))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deployed(path: &str) -> RadioConfig {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../deploy/lab")
            .join(path);
        let text = std::fs::read_to_string(&file).unwrap();
        hint_runtime::parse_toml(&text).unwrap()
    }

    #[cfg(not(feature = "crazyflie"))]
    #[test]
    fn a_radio_built_without_the_crazyflie_link_refuses_the_real_lab_by_name() {
        let e = deployed("real/radio.toml")
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("radio://0/80/2M/E7E7E7E7E7") && e.contains("`crazyflie` feature"),
            "{e}"
        );
        deployed("radio.toml").validate().unwrap();
    }

    #[cfg(feature = "crazyflie")]
    #[test]
    fn the_deployed_configs_parse_and_pick_their_links() {
        deployed("radio.toml").validate().unwrap();
        deployed("real/radio.toml").validate().unwrap();
        assert_eq!(deployed("radio.toml").link, LinkKind::Sim);
        let real = deployed("real/radio.toml");
        assert_eq!(real.link, LinkKind::Crazyflie);
        assert_eq!(real.crazyflie().uri, "radio://0/80/2M/E7E7E7E7E7");
        assert_eq!(
            real.crazyflie(),
            &CrazyflieConfig::default(),
            "the file states the defaults"
        );
    }

    /// The error a config text gets, from parsing or from its checks.
    fn error_of(text: &str) -> String {
        match hint_runtime::parse_toml::<RadioConfig>(text) {
            Err(e) => e,
            Ok(cfg) => cfg.validate().expect_err("a bad config").to_string(),
        }
    }

    #[test]
    fn a_bad_crazyflie_table_names_its_field() {
        let cases = [
            ("link = \"crazyflie\"", "[crazyflie]"),
            (
                "link = \"crazyflie\"\n[crazyflie]\nuri = \"udp://localhost\"",
                "crazyflie.uri",
            ),
            (
                "[crazyflie]\nuri = \"usb://0\"\nlink_timout_ms = 5",
                "link_timout_ms",
            ),
            (
                "[crazyflie]\nuri = \"usb://0\"\nreconnect_min_ms = 500\nreconnect_max_ms = 100",
                "reconnect_max_ms",
            ),
        ];
        for (text, named) in cases {
            let e = error_of(text);
            assert!(e.contains(named), "{text:?}: {e}");
        }
    }
}

impl hint_service::ServiceConfig for RadioConfig {
    fn validate(&self) -> anyhow::Result<()> {
        Ok(RadioConfig::validate(self)?)
    }
}
