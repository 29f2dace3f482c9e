//! Pointing as the lab's camera and `hint-gesture` read it: the person
//! points from the blimp at the target ([`crate::Action::Point`]); the hint
//! the filter receives is that direction turned by the reading's angular
//! error, once the gesture has been held.
//!
//! The error model is measured, not assumed: the service's open-hand
//! direction on the two hand photos turned every 15° over the full circle
//! (`services/gesture/tests/sweep.rs`), against the direction a person reads
//! off each photo (its label) turned the same way. Over those 46 frames the
//! error has a mean of −0.7° and a standard deviation of 1.3°, at most 2.3°
//! (the two photos' biases, +0.6° for `handSrc.jpg` and −2.0° for
//! `handDst.jpg`, each ±0.2°, are most of it: which hand a person holds up
//! is not known in advance, so the bias is taken as noise); modelled as a
//! Gaussian of 1.45° (the root mean square). How precisely a person aims at a target
//! is not measured here and is not added: the person points exactly.
//!
//! The latency is the hold (`[hold] hold_s`, 0.5 s) plus the frames it
//! takes to see the hand and the look at the last: from the hand coming up
//! in the participant's camera to `hint published`, 0.64, 0.66 and 0.71 s
//! for the three points of a live-lab run (`--strategy point`, 2026-12-20,
//! the shared two-core machine; `run-lab.sh --gesture --strategy point`
//! under more load later: 0.74, 0.77, 0.81 and 1.39 s); 0.7 s here.

use nalgebra::{Rotation2, Vector2};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointingParams {
    /// Standard deviation of the read direction around the pointed one,
    /// degrees (measured on the hand photos, above).
    pub direction_sd_deg: f64,
    /// From the hand coming up to the hint reaching the filter, s.
    pub latency_s: f64,
}

impl Default for PointingParams {
    fn default() -> Self {
        Self {
            direction_sd_deg: 1.45,
            latency_s: 0.7,
        }
    }
}

/// The camera and `hint-gesture` as the lab sees them: a pointed direction
/// in, the same turned by the reading's error out, later.
#[derive(Debug, Clone)]
pub struct GestureReader {
    params: PointingParams,
    rng: Xoshiro256PlusPlus,
}

impl GestureReader {
    pub fn new(params: PointingParams, seed: u64) -> Self {
        Self {
            params,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        }
    }

    pub fn latency(&self) -> f64 {
        self.params.latency_s
    }

    /// The direction read off a hand pointing along `pointed` (world frame).
    pub fn read(&mut self, pointed: Vector2<f64>) -> Vector2<f64> {
        let sd = self.params.direction_sd_deg.to_radians();
        let error = if sd > 0.0 {
            Normal::new(0.0, sd).expect("sd > 0").sample(&mut self.rng)
        } else {
            0.0
        };
        Rotation2::new(error) * pointed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_read_direction_scatters_by_the_measured_error_around_the_pointed_one() {
        let mut r = GestureReader::new(PointingParams::default(), 3);
        let pointed = Vector2::new(0.0, 1.0);
        let errors: Vec<f64> = (0..4000)
            .map(|_| {
                let d = r.read(pointed);
                assert!((d.norm() - 1.0).abs() < 1e-12);
                d.y.atan2(d.x).to_degrees() - 90.0
            })
            .collect();
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let sd =
            (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / errors.len() as f64).sqrt();
        assert!(mean.abs() < 0.1, "{mean}");
        assert!((sd - 1.45).abs() < 0.1, "{sd}");
    }

    #[test]
    fn a_pointed_hint_reaches_the_filter_once_held_and_points_at_the_target() {
        use crate::trial::{run_trial, tests::setup, CueKind};
        use crate::Strategy;
        // Pointing alone at goal 1, (0, 3), from the start at the origin.
        let r = run_trial(&setup(Strategy::Point, 1, 5)).unwrap();
        let c = &r.cues[0];
        let CueKind::Point { pointed, read } = c.cue else {
            panic!("a point, not {:?}", c.cue);
        };
        assert!((pointed[0] - 0.0).abs() < 1e-9 && (pointed[1] - 1.0).abs() < 1e-9);
        let off = (read[1].atan2(read[0]) - pointed[1].atan2(pointed[0])).to_degrees();
        assert!(off.abs() < 4.0 * 1.45, "{off}°");
        let lag = c.t_committed.unwrap() - c.t_given;
        assert!((lag - 0.7).abs() < 1.0 / 120.0 + 1e-9, "{lag}");
        assert_eq!(c.committed_goal, Some(1));
        assert!(r.success);
    }

    #[test]
    fn push_then_point_pushes_first_and_points_after() {
        use crate::trial::{run_trial, tests::setup, CueKind};
        use crate::Strategy;
        // A coarse push (30°) lands on a neighbour of the target now and then.
        let records: Vec<_> = (0..40)
            .map(|s| run_trial(&setup(Strategy::PushPoint, 3, s)).unwrap())
            .collect();
        for r in &records {
            assert!(matches!(r.cues[0].cue, CueKind::Push { .. }));
            assert!(r.cues[1..]
                .iter()
                .all(|c| matches!(c.cue, CueKind::Point { .. })));
        }
        assert!(
            records.iter().any(|r| r.cues.len() > 1),
            "some push needed a pointed correction"
        );
        assert!(records.iter().filter(|r| r.success).count() >= 38);
    }

    #[test]
    fn no_error_reads_the_pointed_direction() {
        let p = PointingParams {
            direction_sd_deg: 0.0,
            latency_s: 0.7,
        };
        let d = GestureReader::new(p, 1).read(Vector2::new(1.0, 0.0));
        assert_eq!(d, Vector2::new(1.0, 0.0));
    }
}
