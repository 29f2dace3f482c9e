//! The filter's whole state as a value a file can hold, and the fingerprint
//! that ties it to a scene and parameters.

use super::{Estimate, FilterRng, PushProgress};
use crate::params::FilterParams;
use crate::scene::Scene;

/// A filter's whole state, for a file (the live service writes it with bincode).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FilterCheckpoint {
    pub(super) format: u32,
    /// Of the scene and parameters it was made with.
    pub(super) fingerprint: u64,
    pub(super) theta1: Vec<f64>,
    pub(super) theta2: Vec<f64>,
    pub(super) r: Vec<f64>,
    pub(super) goal: Vec<u16>,
    pub(super) rng: FilterRng,
    pub(super) varsigma: f64,
    pub(super) push: PushProgress,
    pub(super) step: u64,
    pub(super) commitments: u64,
    pub(super) committed: Estimate,
    pub(super) provisional: Estimate,
    pub(super) posterior: Vec<f64>,
}

impl FilterCheckpoint {
    /// Bumped whenever the layout or the meaning of a field changes.
    pub const FORMAT: u32 = 2;

    pub fn step(&self) -> u64 {
        self.step
    }
}

/// FNV-1a over the scene's and parameters' exact values: stable across builds
/// and Rust versions (std's hasher is not), so a checkpoint written by one
/// build is recognised by the next.
pub fn fingerprint(scene: &Scene, p: &FilterParams) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    for g in &scene.goals {
        eat(g.name.as_bytes());
        eat(&[0xff]);
        eat(&g.position.x.to_le_bytes());
        eat(&g.position.y.to_le_bytes());
    }
    let (kind, masses) = match &scene.prior {
        crate::scene::GoalPrior::Plausibility(m) => (0u8, m),
        crate::scene::GoalPrior::Fractions(m) => (1u8, m),
    };
    eat(&[kind]);
    for m in masses {
        eat(&m.to_le_bytes());
    }
    for v in [
        p.kappa_p,
        p.kappa_d,
        p.sigma_d,
        p.eps_d,
        p.sigma_theta,
        p.sigma_r,
        p.r_min,
        p.min_sep,
        p.window_samples,
    ] {
        eat(&v.to_le_bytes());
    }
    eat(&(p.particles as u64).to_le_bytes());
    eat(&(p.floor_m as u64).to_le_bytes());
    h
}
