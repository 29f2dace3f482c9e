//! What the filter believes: the committed and provisional intent and the goal posterior.

use crate::error::{finite, in_range};
use crate::message::{impl_header_access, wire_enum};
use crate::{CapacityError, Header, InvalidMessage, Message};
use iceoryx2::prelude::ZeroCopySend;
use std::f64::consts::PI;

/// Goals a scene may have (the filter's own limit, `hint_intent::scene::MAX_GOALS`).
pub const MAX_GOALS: usize = 16;

/// One intent: a goal and the LDS ẋ = A(x − x*) that leads there.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Intent.v1")]
pub struct Intent {
    /// x* (world x, y) of the goal, so the radio needs no scene file.
    pub goal_position: [f64; 2],
    /// A, row-major (a11, a12, a21, a22).
    pub a: [f64; 4],
    /// ϑ₁, ϑ₂: eigenvector angles in [0, π).
    pub theta1: f64,
    pub theta2: f64,
    /// r: eigenvalue ratio in (0, 1].
    pub r: f64,
    /// Index of the goal in the scene.
    pub goal: u32,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 4],
}

impl Intent {
    pub fn new(
        goal: u32,
        goal_position: [f64; 2],
        a: [f64; 4],
        theta1: f64,
        theta2: f64,
        r: f64,
    ) -> Self {
        Self {
            goal_position,
            a,
            theta1,
            theta2,
            r,
            goal,
            _reserved: [0; 4],
        }
    }

    fn validate(&self, goal_count: u32) -> Result<(), InvalidMessage> {
        if self.goal >= goal_count {
            return Err(InvalidMessage::Inconsistent {
                field: "intent goal",
                why: "goal index is not below goal_count",
            });
        }
        finite("intent goal position", &self.goal_position)?;
        finite("intent A", &self.a)?;
        in_range("intent theta1", self.theta1, 0.0, PI)?;
        in_range("intent theta2", self.theta2, 0.0, PI)?;
        in_range("intent r", self.r, f64::MIN_POSITIVE, 1.0)?;
        Ok(())
    }
}

wire_enum! {
    /// Which evidence produced an estimate.
    pub enum EvidenceKind as "estimate evidence kind" {
        /// The prior, or a belief restored from a checkpoint, or a periodic republish.
        None = 0,
        Push = 1,
        Hint = 2,
    }
}

/// Allowed |Σ posterior − 1|: the filter normalises in f64, so anything
/// further off is corruption, not rounding.
const POSTERIOR_SUM_TOLERANCE: f64 = 1e-6;

/// `hint-filter`'s belief after an evidence step.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Estimate.v3")]
pub struct Estimate {
    /// `source_stamp_ns`: the originating mocap sample of the evidence.
    pub header: Header,
    /// Evidence steps the filter has taken (survives a restart via its checkpoint).
    pub step: u64,
    /// Commitments made on evidence (ends of pushes, hints). 0: the committed
    /// intent is still the prior's, and the radio holds still.
    pub commitments: u64,
    /// Tasks begun: the filter starts a new one (the goals back to the scene
    /// prior) once the robot has settled at its committed goal; 0 before the
    /// first. A change marks a task boundary. (Absent in older recordings: 0.)
    #[cfg_attr(feature = "serde", serde(default))]
    pub task: u64,
    /// `header.stamp_ns` of the push increment or hint that produced this
    /// step, so hint → estimate latency can be measured; 0 for none.
    pub evidence_stamp_ns: u64,
    /// What the radio steers by: changes at the end of a push or on a hint.
    pub committed: Intent,
    /// The best guess mid-push, for the monitor.
    pub provisional: Intent,
    /// ς, the filter's current concentration.
    pub varsigma: f64,
    /// P(goal | evidence) for goals `0..goal_count`.
    pub posterior: [f64; MAX_GOALS],
    pub goal_count: u32,
    /// An [`EvidenceKind`] code.
    pub evidence_kind: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
}

impl Estimate {
    /// Refuses a posterior over more than [`MAX_GOALS`] goals (or none).
    pub fn new(
        step: u64,
        committed: Intent,
        provisional: Intent,
        varsigma: f64,
        posterior: &[f64],
        evidence_kind: EvidenceKind,
        evidence_stamp_ns: u64,
    ) -> Result<Self, CapacityError> {
        if posterior.is_empty() {
            return Err(CapacityError::Empty {
                what: "estimate posterior",
            });
        }
        if posterior.len() > MAX_GOALS {
            return Err(CapacityError::TooMany {
                what: "estimate posterior goals",
                len: posterior.len(),
                capacity: MAX_GOALS,
            });
        }
        let mut p = [0.0; MAX_GOALS];
        p[..posterior.len()].copy_from_slice(posterior);
        Ok(Self {
            header: Header::default(),
            step,
            commitments: 0,
            task: 0,
            evidence_stamp_ns,
            committed,
            provisional,
            varsigma,
            posterior: p,
            goal_count: posterior.len() as u32,
            evidence_kind: evidence_kind as u8,
            _reserved: [0; 3],
        })
    }

    /// The posterior over the scene's goals (empty if `goal_count` was corrupted).
    pub fn posterior(&self) -> &[f64] {
        self.posterior
            .get(..self.goal_count as usize)
            .unwrap_or(&[])
    }

    pub fn evidence_kind(&self) -> Result<EvidenceKind, InvalidMessage> {
        EvidenceKind::from_code(self.evidence_kind)
    }
}

impl Message for Estimate {
    impl_header_access!("Estimate");

    fn validate(&self) -> Result<(), InvalidMessage> {
        self.evidence_kind()?;
        let n = self.goal_count as usize;
        if n > MAX_GOALS {
            return Err(InvalidMessage::CountOverCapacity {
                field: "estimate goal_count",
                count: n,
                capacity: MAX_GOALS,
            });
        }
        if n == 0 {
            return Err(InvalidMessage::Inconsistent {
                field: "estimate goal_count",
                why: "a posterior needs at least one goal",
            });
        }
        for &p in self.posterior() {
            in_range("estimate posterior", p, 0.0, 1.0)?;
        }
        let sum: f64 = self.posterior().iter().sum();
        if (sum - 1.0).abs() > POSTERIOR_SUM_TOLERANCE {
            return Err(InvalidMessage::OutOfRange {
                field: "estimate posterior sum",
                value: sum,
                min: 1.0 - POSTERIOR_SUM_TOLERANCE,
                max: 1.0 + POSTERIOR_SUM_TOLERANCE,
            });
        }
        in_range("estimate varsigma", self.varsigma, 0.0, f64::MAX)?;
        self.committed.validate(self.goal_count)?;
        self.provisional.validate(self.goal_count)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intent(goal: u32) -> Intent {
        Intent::new(goal, [1.0, 2.0], [-1.0, 0.0, 0.0, -0.5], 0.1, 1.6, 0.5)
    }

    fn estimate() -> Estimate {
        Estimate::new(
            3,
            intent(1),
            intent(2),
            4.0,
            &[0.2, 0.5, 0.3],
            EvidenceKind::Hint,
            99,
        )
        .unwrap()
    }

    #[test]
    fn a_consistent_estimate_is_valid() {
        assert_eq!(estimate().validate(), Ok(()));
        assert_eq!(estimate().posterior(), &[0.2, 0.5, 0.3]);
    }

    #[test]
    fn seventeen_goals_are_refused() {
        let p = [1.0 / 17.0; 17];
        let err = Estimate::new(0, intent(0), intent(0), 1.0, &p, EvidenceKind::None, 0);
        assert!(matches!(err, Err(CapacityError::TooMany { len: 17, .. })));
    }

    #[test]
    fn a_committed_goal_outside_the_scene_is_invalid() {
        let mut e = estimate();
        e.committed.goal = 3;
        assert!(matches!(
            e.validate(),
            Err(InvalidMessage::Inconsistent { .. })
        ));
    }

    #[test]
    fn a_posterior_that_does_not_sum_to_one_is_invalid() {
        let mut e = estimate();
        e.posterior[0] = 0.4;
        assert!(!e.is_valid());
    }

    #[test]
    fn an_r_of_zero_or_a_nan_matrix_is_invalid() {
        let mut e = estimate();
        e.committed.r = 0.0;
        assert!(!e.is_valid());
        let mut e = estimate();
        e.provisional.a[2] = f64::NAN;
        assert!(!e.is_valid());
    }
}
