//! The flags every service binary has, defined once.

use anyhow::Context;
use hint_bus::{Bus, BusConfig};
use serde::de::DeserializeOwned;
use std::path::PathBuf;

/// `--config`, `--domain`, `--blimp`: flatten into a binary's clap struct
/// with `#[command(flatten)]`. Global, so they also follow a subcommand.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ServiceArgs {
    /// Config file (TOML; the service's README lists its keys); defaults
    /// apply without one. Unknown keys and out-of-range values are refused,
    /// naming the field.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// iceoryx2 domain; $HINT_DOMAIN wins over it (so a supervisor's
    /// environment places every process), else "lab".
    #[arg(long, global = true)]
    pub domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long, global = true)]
    pub blimp: Option<String>,
}

/// A service's config file: parsed with `deny_unknown_fields`, then checked.
pub trait ServiceConfig: DeserializeOwned + Default {
    /// Every value in range; the error names the field.
    fn validate(&self) -> anyhow::Result<()>;
}

impl ServiceArgs {
    /// The `--config` file (defaults without one), validated.
    pub fn config<C: ServiceConfig>(&self) -> anyhow::Result<C> {
        let c: C = hint_runtime::load_toml_or_default(self.config.as_deref())?;
        c.validate().with_context(|| match &self.config {
            Some(p) => format!("in {}", p.display()),
            None => "the default config".to_string(),
        })?;
        Ok(c)
    }

    /// What the bus needs to know of this process.
    pub fn bus_config(&self, node_name: &str) -> BusConfig {
        BusConfig::new(node_name, self.domain.as_deref()).for_blimp(self.blimp.as_deref())
    }

    /// The bus of this process's domain, as node `node_name`.
    pub fn open_bus(&self, node_name: &str) -> anyhow::Result<Bus> {
        Bus::open(&self.bus_config(node_name)).context("opening the bus")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        service: ServiceArgs,
        #[command(subcommand)]
        command: Option<Cmd>,
    }

    #[derive(clap::Subcommand)]
    enum Cmd {
        Run,
    }

    #[derive(Debug, Default, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Rate {
        #[serde(default)]
        rate_hz: f64,
    }

    impl ServiceConfig for Rate {
        fn validate(&self) -> anyhow::Result<()> {
            Ok(hint_runtime::check_ranges(&[(
                "rate_hz",
                self.rate_hz,
                self.rate_hz >= 0.0,
                ">= 0",
            )])?)
        }
    }

    #[test]
    fn the_common_flags_parse_before_and_after_a_subcommand() {
        let c = Cli::parse_from(["x", "--domain", "d", "run", "--blimp", "two"]);
        assert_eq!(c.service.domain.as_deref(), Some("d"));
        assert_eq!(c.service.blimp.as_deref(), Some("two"));
        assert!(matches!(c.command, Some(Cmd::Run)));
    }

    #[test]
    fn a_bad_config_value_is_refused_naming_the_file_and_field() {
        let dir = std::env::temp_dir().join(format!("hint-service-args-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, "rate_hz = -1.0\n").unwrap();
        let args = ServiceArgs {
            config: Some(path.clone()),
            ..ServiceArgs::default()
        };
        let e = format!("{:#}", args.config::<Rate>().unwrap_err());
        assert!(e.contains("rate_hz") && e.contains("bad.toml"), "{e}");
        std::fs::write(&path, "rate_hx = 1.0\n").unwrap();
        let e = format!("{:#}", args.config::<Rate>().unwrap_err());
        assert!(e.contains("rate_hx"), "{e}");
        assert_eq!(
            ServiceArgs::default().config::<Rate>().unwrap().rate_hz,
            0.0
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
