//! The two kinds of evidence a person gives, and their validation.

use nalgebra::Vector2;
use thiserror::Error;

/// Where a directional hint came from (for logs; the likelihood is the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HintSource {
    Voice,
    Gesture,
    /// An operator at a keyboard, or a test.
    Typed,
}

/// The mocap samples of one push since the previous filter step, world frame.
#[derive(Debug, Clone, Copy)]
pub struct PushIncrement<'a> {
    pub positions: &'a [Vector2<f64>],
    pub velocities: &'a [Vector2<f64>],
    /// This increment ends the push: the filter commits after it.
    pub last: bool,
}

/// "Go that way": a direction in the command frame ((1,0) forward, (0,1) right)
/// with the robot's pose when it was given.
#[derive(Debug, Clone, Copy)]
pub struct DirectionalHint {
    pub direction: Vector2<f64>,
    pub position: Vector2<f64>,
    /// Heading ψ, radians, counter-clockwise from world +x.
    pub heading: f64,
    pub source: HintSource,
}

/// "The window": a goal named by the person (an answer to the robot's
/// question, or a name said unprompted), from a recognizer that confuses
/// one goal's name with another's at `confusion` (uniformly among the others).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NamedGoal {
    /// The goal the recognizer heard, an index into the scene.
    pub goal: usize,
    /// P(heard a different goal than was said), in (0, 1): 0 would make one
    /// answer infinitely sure, beyond any later cue's power to correct.
    pub confusion: f64,
    pub source: HintSource,
}

/// The confusion rate HINT documents for a goal's name: a few percent, as for
/// the four direction words (a small closed vocabulary of distinct names).
pub const NAME_CONFUSION: f64 = 0.05;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvidenceError {
    #[error("push increment holds no samples")]
    EmptyIncrement,
    #[error("push increment has {positions} positions but {velocities} velocities")]
    LengthMismatch { positions: usize, velocities: usize },
    #[error("push sample {index}: {what} is not finite or beyond ±1e6")]
    NonFiniteSample { index: usize, what: &'static str },
    #[error("directional hint: {what} is not finite")]
    NonFiniteHint { what: &'static str },
    #[error("directional hint: direction has zero length")]
    ZeroDirection,
    #[error("named goal {goal}: the scene has {goals} goals")]
    UnknownGoal { goal: usize, goals: usize },
    #[error("named goal: confusion rate {0} is not in (0, 1)")]
    BadConfusion(f64),
}

fn finite(v: &Vector2<f64>) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

/// Finite and within the bound the filter's arithmetic is built for.
fn in_range(v: &Vector2<f64>) -> bool {
    let bound = crate::kernels::MAX_COMPONENT;
    finite(v) && v.x.abs() <= bound && v.y.abs() <= bound
}

impl PushIncrement<'_> {
    pub fn validate(&self) -> Result<(), EvidenceError> {
        if self.positions.len() != self.velocities.len() {
            return Err(EvidenceError::LengthMismatch {
                positions: self.positions.len(),
                velocities: self.velocities.len(),
            });
        }
        if self.positions.is_empty() {
            return Err(EvidenceError::EmptyIncrement);
        }
        for (index, (x, v)) in self.positions.iter().zip(self.velocities).enumerate() {
            if !in_range(x) {
                return Err(EvidenceError::NonFiniteSample {
                    index,
                    what: "position",
                });
            }
            if !in_range(v) {
                return Err(EvidenceError::NonFiniteSample {
                    index,
                    what: "velocity",
                });
            }
        }
        Ok(())
    }
}

impl DirectionalHint {
    pub fn validate(&self) -> Result<(), EvidenceError> {
        if !finite(&self.direction) {
            return Err(EvidenceError::NonFiniteHint { what: "direction" });
        }
        if !finite(&self.position) {
            return Err(EvidenceError::NonFiniteHint { what: "position" });
        }
        if !self.heading.is_finite() {
            return Err(EvidenceError::NonFiniteHint { what: "heading" });
        }
        if self.direction.norm_squared() == 0.0 {
            return Err(EvidenceError::ZeroDirection);
        }
        Ok(())
    }
}

impl NamedGoal {
    pub fn validate(&self, goals: usize) -> Result<(), EvidenceError> {
        if self.goal >= goals {
            return Err(EvidenceError::UnknownGoal {
                goal: self.goal,
                goals,
            });
        }
        if !(self.confusion > 0.0 && self.confusion < 1.0) {
            return Err(EvidenceError::BadConfusion(self.confusion));
        }
        Ok(())
    }
}
