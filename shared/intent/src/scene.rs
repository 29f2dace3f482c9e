//! The candidate goals of a scene and the prior over them.
//!
//! [`SceneFile`] is the TOML form shared by `hint-filter replay --scene`, the
//! simulator and the live services; [`Scene`] is its validated form.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// At most this many candidate goals (message capacities depend on it).
pub const MAX_GOALS: usize = 16;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalSpec {
    pub name: String,
    pub position: [f64; 2],
    /// Prior plausibility π_i; all goals give one, or none does (uniform).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    pub center: [f64; 2],
    pub radius: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    pub position: [f64; 2],
    #[serde(default)]
    pub heading_deg: f64,
}

/// A scene file: `[[goal]]` tables, optional `prior_fractions`, and for the
/// simulator `[[obstacle]]` tables and a `[start]` pose (the filter ignores those).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// A free-text description of the scene.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    pub goal: Vec<GoalSpec>,
    /// Fractions of the particles placed on each goal (instead of per-goal `prior`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior_fractions: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacle: Vec<ObstacleSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<StartSpec>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    pub name: String,
    pub position: Vector2<f64>,
}

/// How particles take their goals at the start.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalPrior {
    /// Each particle samples its goal from these plausibilities (sum 1).
    Plausibility(Vec<f64>),
    /// Exactly this fraction of the particles sits on each goal (sum 1).
    Fractions(Vec<f64>),
}

impl GoalPrior {
    pub fn masses(&self) -> &[f64] {
        match self {
            GoalPrior::Plausibility(p) | GoalPrior::Fractions(p) => p,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub goals: Vec<Goal>,
    pub prior: GoalPrior,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    #[error("a scene needs 1 to {MAX_GOALS} goals, this one has {0}")]
    GoalCount(usize),
    #[error("goal `{name}`: position {position:?} is not finite")]
    NonFinitePosition { name: String, position: [f64; 2] },
    #[error("goal `{name}` appears twice")]
    RepeatedName { name: String },
    #[error("goals `{first}` and `{second}` are at the same position {position:?}")]
    RepeatedPosition {
        first: String,
        second: String,
        position: [f64; 2],
    },
    #[error("{what}: value {value} for goal {index} is not a finite number >= 0")]
    BadPrior {
        what: &'static str,
        index: usize,
        value: f64,
    },
    #[error("{what}: all values are zero")]
    AllZero { what: &'static str },
    #[error("{what}: {given} values for {goals} goals")]
    PriorLength {
        what: &'static str,
        given: usize,
        goals: usize,
    },
    #[error("give `prior` for every goal or for none ({missing} goals lack one)")]
    PartialPrior { missing: usize },
    #[error("give either per-goal `prior` or `prior_fractions`, not both")]
    TwoPriors,
    #[error("obstacle {index}: center {center:?} / radius {radius} must be finite, radius > 0")]
    BadObstacle {
        index: usize,
        center: [f64; 2],
        radius: f64,
    },
}

/// Normalise non-negative masses to sum 1, warning when they did not already.
fn normalised(what: &'static str, values: &[f64]) -> Result<Vec<f64>, SceneError> {
    for (index, &value) in values.iter().enumerate() {
        if !value.is_finite() || value < 0.0 {
            return Err(SceneError::BadPrior { what, index, value });
        }
    }
    let sum: f64 = values.iter().sum();
    if sum <= 0.0 {
        return Err(SceneError::AllZero { what });
    }
    if (sum - 1.0).abs() > 1e-9 {
        tracing::warn!(what, sum, "prior does not sum to 1; normalising it");
    }
    Ok(values.iter().map(|v| v / sum).collect())
}

impl Scene {
    /// A scene with a uniform plausibility prior.
    pub fn uniform(goals: Vec<Goal>) -> Result<Self, SceneError> {
        let k = goals.len();
        Self::new(
            goals,
            GoalPrior::Plausibility(vec![1.0 / k.max(1) as f64; k]),
        )
    }

    pub fn new(goals: Vec<Goal>, prior: GoalPrior) -> Result<Self, SceneError> {
        if goals.is_empty() || goals.len() > MAX_GOALS {
            return Err(SceneError::GoalCount(goals.len()));
        }
        for (i, g) in goals.iter().enumerate() {
            if !(g.position.x.is_finite() && g.position.y.is_finite()) {
                return Err(SceneError::NonFinitePosition {
                    name: g.name.clone(),
                    position: [g.position.x, g.position.y],
                });
            }
            for h in &goals[..i] {
                if h.name == g.name {
                    return Err(SceneError::RepeatedName {
                        name: g.name.clone(),
                    });
                }
                if h.position == g.position {
                    return Err(SceneError::RepeatedPosition {
                        first: h.name.clone(),
                        second: g.name.clone(),
                        position: [g.position.x, g.position.y],
                    });
                }
            }
        }
        let (what, masses) = match &prior {
            GoalPrior::Plausibility(p) => ("prior", p),
            GoalPrior::Fractions(p) => ("prior_fractions", p),
        };
        if masses.len() != goals.len() {
            return Err(SceneError::PriorLength {
                what,
                given: masses.len(),
                goals: goals.len(),
            });
        }
        let masses = normalised(what, masses)?;
        let prior = match prior {
            GoalPrior::Plausibility(_) => GoalPrior::Plausibility(masses),
            GoalPrior::Fractions(_) => GoalPrior::Fractions(masses),
        };
        Ok(Self { goals, prior })
    }

    pub fn len(&self) -> usize {
        self.goals.len()
    }

    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    pub fn position(&self, goal: usize) -> Vector2<f64> {
        self.goals[goal].position
    }
}

impl SceneFile {
    /// The filter's view of this file: goals and prior, validated.
    pub fn to_scene(&self) -> Result<Scene, SceneError> {
        for (index, o) in self.obstacle.iter().enumerate() {
            let finite = o.center.iter().all(|c| c.is_finite()) && o.radius.is_finite();
            if !finite || o.radius <= 0.0 {
                return Err(SceneError::BadObstacle {
                    index,
                    center: o.center,
                    radius: o.radius,
                });
            }
        }
        let goals: Vec<Goal> = self
            .goal
            .iter()
            .map(|g| Goal {
                name: g.name.clone(),
                position: Vector2::new(g.position[0], g.position[1]),
            })
            .collect();
        let given: Vec<f64> = self.goal.iter().filter_map(|g| g.prior).collect();
        let prior = match (&self.prior_fractions, given.len()) {
            (Some(_), n) if n > 0 => return Err(SceneError::TwoPriors),
            (Some(f), _) => GoalPrior::Fractions(f.clone()),
            (None, 0) => {
                GoalPrior::Plausibility(vec![1.0 / goals.len().max(1) as f64; goals.len()])
            }
            (None, n) if n == goals.len() => GoalPrior::Plausibility(given),
            (None, n) => {
                return Err(SceneError::PartialPrior {
                    missing: goals.len() - n,
                })
            }
        };
        Scene::new(goals, prior)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(name: &str, x: f64, y: f64, prior: Option<f64>) -> GoalSpec {
        GoalSpec {
            name: name.into(),
            position: [x, y],
            prior,
        }
    }

    fn file(goal: Vec<GoalSpec>) -> SceneFile {
        SceneFile {
            description: None,
            goal,
            prior_fractions: None,
            obstacle: vec![],
            start: None,
        }
    }

    #[test]
    fn priors_are_normalised() {
        let s = file(vec![
            goal("a", 0.0, 1.0, Some(2.0)),
            goal("b", 1.0, 0.0, Some(6.0)),
        ])
        .to_scene()
        .unwrap();
        assert_eq!(s.prior, GoalPrior::Plausibility(vec![0.25, 0.75]));
    }

    #[test]
    fn bad_scenes_are_refused() {
        let f = file(vec![
            goal("a", 0.0, 1.0, Some(0.0)),
            goal("b", 1.0, 0.0, Some(0.0)),
        ]);
        assert!(matches!(f.to_scene(), Err(SceneError::AllZero { .. })));
        let f = file(vec![goal("a", 0.0, 1.0, None), goal("a", 1.0, 0.0, None)]);
        assert!(matches!(f.to_scene(), Err(SceneError::RepeatedName { .. })));
        let f = file(vec![goal("a", 0.0, 1.0, None), goal("b", 0.0, 1.0, None)]);
        assert!(matches!(
            f.to_scene(),
            Err(SceneError::RepeatedPosition { .. })
        ));
        let f = file(vec![goal("a", f64::NAN, 1.0, None)]);
        assert!(matches!(
            f.to_scene(),
            Err(SceneError::NonFinitePosition { .. })
        ));
        let f = file(vec![goal("a", 0.0, 1.0, Some(f64::INFINITY))]);
        assert!(matches!(f.to_scene(), Err(SceneError::BadPrior { .. })));
        let f = file(vec![
            goal("a", 0.0, 1.0, Some(1.0)),
            goal("b", 1.0, 0.0, None),
        ]);
        assert!(matches!(
            f.to_scene(),
            Err(SceneError::PartialPrior { missing: 1 })
        ));
        assert!(matches!(
            file(vec![]).to_scene(),
            Err(SceneError::GoalCount(0))
        ));
        let mut f = file(vec![goal("a", 0.0, 1.0, None)]);
        f.prior_fractions = Some(vec![0.5, 0.5]);
        assert!(matches!(f.to_scene(), Err(SceneError::PriorLength { .. })));
    }
}
