//! What the world is built from: the `--config` file (the sim's parameters,
//! `shared/sim`'s `SimConfig`) and the flags the world runs at.

use anyhow::Context;
use hint_service::ServiceConfig;
use hint_sim::SimConfig;
use serde::Deserialize;

/// `--config` (TOML: `[blimp]`, `[mocap]`, `radio_yield`, …), checked as a
/// service's config (a newtype: the parameters belong to `shared/sim`).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(transparent)]
pub struct SimFile(pub SimConfig);

impl ServiceConfig for SimFile {
    fn validate(&self) -> anyhow::Result<()> {
        self.0.validate().context("sim parameters")
    }
}

/// The mocap stream the world publishes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate {
    /// Mocap rate f_m, Hz: one physics step and one pose per blimp a frame.
    pub rate_hz: f64,
    /// Hover height reported in the pose's z, m.
    pub height_m: f64,
    /// Seed of the mocap noise (each blimp's stream is its own of it).
    pub seed: u64,
}

impl Rate {
    /// Every value in range; the error names the flag.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.rate_hz > 0.0 && self.rate_hz.is_finite(),
            "--rate-hz must be > 0"
        );
        anyhow::ensure!(self.height_m.is_finite(), "--height-m must be finite");
        Ok(())
    }

    /// One frame, ns.
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate_hz) as u64
    }
}
