//! A motion-capture model: what the tracking pipeline reports about the blimp.
//! Its rate is the filter's f_m (one number for both, so a push window holds
//! exactly τ·f_m samples).

use crate::blimp::Blimp;
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MocapParams {
    /// Standard deviation of position noise per axis, m (marker jitter).
    pub position_noise_m: f64,
    /// Standard deviation of the velocity estimate's noise per axis, m/s
    /// (a differentiated, smoothed position is much noisier than the position).
    pub velocity_noise_mps: f64,
    /// Standard deviation of heading noise, degrees.
    pub heading_noise_deg: f64,
}

impl Default for MocapParams {
    fn default() -> Self {
        Self {
            position_noise_m: 0.002,
            velocity_noise_mps: 0.02,
            heading_noise_deg: 0.5,
        }
    }
}

/// One mocap frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MocapSample {
    pub t: f64,
    pub position: Vector2<f64>,
    pub velocity: Vector2<f64>,
    pub heading: f64,
}

#[derive(Debug, Clone)]
pub struct Mocap {
    params: MocapParams,
    rng: Xoshiro256PlusPlus,
}

impl Mocap {
    pub fn new(params: MocapParams, seed: u64) -> Self {
        Self {
            params,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        }
    }

    /// The frame the pipeline reports for the blimp's true state at time `t`.
    pub fn sample(&mut self, t: f64, blimp: &Blimp) -> MocapSample {
        let p = self.params;
        let mut noise = |sd: f64| {
            if sd > 0.0 {
                Normal::new(0.0, sd).expect("sd > 0").sample(&mut self.rng)
            } else {
                0.0
            }
        };
        let position =
            blimp.position + Vector2::new(noise(p.position_noise_m), noise(p.position_noise_m));
        let velocity =
            blimp.velocity + Vector2::new(noise(p.velocity_noise_mps), noise(p.velocity_noise_mps));
        let heading =
            hint_intent::frames::wrap_pi(blimp.heading + noise(p.heading_noise_deg.to_radians()));
        MocapSample {
            t,
            position,
            velocity,
            heading,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_the_configured_spread_and_the_seed_fixes_it() {
        let b = Blimp::at_rest(Vector2::new(1.0, 2.0), 0.3);
        let mut m = Mocap::new(MocapParams::default(), 9);
        let n = 4000;
        let samples: Vec<_> = (0..n).map(|k| m.sample(k as f64, &b)).collect();
        let var_v: f64 = samples.iter().map(|s| s.velocity.x.powi(2)).sum::<f64>() / n as f64;
        assert!((var_v.sqrt() - 0.02).abs() < 0.002, "{}", var_v.sqrt());
        let mean_x: f64 = samples.iter().map(|s| s.position.x).sum::<f64>() / n as f64;
        assert!((mean_x - 1.0).abs() < 1e-3);
        let mut again = Mocap::new(MocapParams::default(), 9);
        assert_eq!(again.sample(0.0, &b), samples[0]);
    }
}
