//! The flags of `hint-gesture`: the common three from `hint_service`, and
//! those that override the config file or run it offline.

use crate::config::GestureConfig;
use crate::net::Backend;
use crate::service::RunOptions;
use hint_service::ServiceArgs;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Debug, clap::Parser)]
#[command(
    version,
    about = "Pointing gestures (camera, video or images) to directional hints"
)]
pub struct Args {
    /// `--config` (the gesture TOML, deploy/lab/gesture*.toml), `--domain`
    /// (over the config's `domain`; HINT_DOMAIN wins over both), `--blimp`.
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Overrides the config's source: a camera index, a video file, an
    /// image-sequence pattern (`frames/%03d.jpg`) or an MJPEG stream in a
    /// FIFO (`fifo:PATH`, read as a camera).
    #[arg(long)]
    pub source: Option<String>,
    /// Overrides the config's inference backend.
    #[arg(long, value_enum)]
    pub backend: Option<Backend>,
    /// Write annotated frames here (each hint's frame; with --detect, every image).
    #[arg(long)]
    pub debug_dir: Option<PathBuf>,
    /// Pace a video file at its own frame rate, as a camera would deliver it.
    #[arg(long)]
    pub realtime: bool,
    /// After a video ends, stay this long so subscribers take the last hint.
    #[arg(long, default_value_t = 500)]
    pub linger_ms: u64,
    /// Offline: find hands in these images, print one JSON line per image, no bus.
    #[arg(long, num_args = 1..)]
    pub detect: Vec<PathBuf>,
}

impl Args {
    /// The config file, validated, with the flags that override it applied
    /// (none of them is a value the validation ranges over).
    pub fn config(&self) -> anyhow::Result<GestureConfig> {
        let mut cfg: GestureConfig = self.service.config()?;
        if let Some(s) = &self.source {
            cfg.source = s.clone();
        }
        if let Some(b) = self.backend {
            cfg.backend = b;
        }
        if let Some(d) = &self.debug_dir {
            cfg.debug.dir = Some(d.clone());
            cfg.debug.on_hint = true;
        }
        Ok(cfg)
    }

    /// The common flags the bus is opened with: `--domain`, else the
    /// config's `domain` (and `HINT_DOMAIN` over both, as for every service).
    pub fn bus_args(&self, cfg: &GestureConfig) -> ServiceArgs {
        let mut args = self.service.clone();
        args.domain = args.domain.or_else(|| cfg.domain.clone());
        args
    }

    pub fn run_options(&self) -> RunOptions {
        RunOptions {
            realtime: self.realtime,
            linger: Duration::from_millis(self.linger_ms),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn the_domain_flag_wins_over_the_configs_and_the_config_fills_in_without_it() {
        let cfg = GestureConfig {
            domain: Some("from-file".into()),
            ..GestureConfig::default()
        };
        let flag = Args::parse_from(["hint-gesture", "--domain", "from-flag", "--blimp", "two"]);
        let bus = flag.bus_args(&cfg);
        assert_eq!(bus.domain.as_deref(), Some("from-flag"));
        assert_eq!(bus.blimp.as_deref(), Some("two"));
        let none = Args::parse_from(["hint-gesture"]);
        assert_eq!(none.bus_args(&cfg).domain.as_deref(), Some("from-file"));
        assert_eq!(none.bus_args(&GestureConfig::default()).domain, None);
    }

    #[test]
    fn the_flags_override_the_config_file() {
        let a = Args::parse_from([
            "hint-gesture",
            "--source",
            "clip.avi",
            "--debug-dir",
            "/tmp/seen",
        ]);
        let cfg = a.config().unwrap();
        assert_eq!(cfg.source, "clip.avi");
        assert_eq!(cfg.debug.dir, Some(PathBuf::from("/tmp/seen")));
        assert!(cfg.debug.on_hint, "each hint's frame is written");
        assert_eq!(cfg.hold, GestureConfig::default().hold);
    }
}
