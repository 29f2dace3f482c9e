//! `hint-sim`'s flags.

use crate::config::Rate;
use hint_service::ServiceArgs;
use std::path::PathBuf;

/// The simulated lab's world: blimp physics and mocap, in real time.
#[derive(clap::Parser, Debug)]
#[command(name = "hint-sim", version, about, long_about = None)]
pub struct Args {
    /// `--config` (sim parameters, TOML: `[blimp]`, `[mocap]`,
    /// `radio_yield`, ...), `--domain`, `--blimp` (the one blimp's id when
    /// there is no roster).
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Scene file: goals, `[[obstacle]]` circles and the `[start]` pose.
    #[arg(long)]
    pub scene: PathBuf,
    /// Seed of the mocap noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Mocap rate f_m, Hz.
    #[arg(long, default_value_t = 120.0)]
    pub rate_hz: f64,
    /// Hover height reported in the pose's z (m).
    #[arg(long, default_value_t = 1.0)]
    pub height_m: f64,
    /// The lab's blimps (deploy/lab/multi/blimps.toml), each with a
    /// `start`; without it one blimp (`--blimp`, else $HINT_BLIMP, else
    /// "one") at the scene's `[start]`.
    #[arg(long)]
    pub roster: Option<PathBuf>,
}

impl Args {
    /// The mocap stream's flags, checked.
    pub fn rate(&self) -> anyhow::Result<Rate> {
        let rate = Rate {
            rate_hz: self.rate_hz,
            height_m: self.height_m,
            seed: self.seed,
        };
        rate.validate()?;
        Ok(rate)
    }
}
