//! Flying the committed intent: the velocity command ẋ = A(x − x*) of the
//! estimate's linear dynamical system, until the blimp is at its goal.

use hint_intent::Estimate;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AutopilotParams {
    /// Within this distance of the goal the blimp holds position, m.
    pub arrival_radius_m: f64,
}

impl Default for AutopilotParams {
    fn default() -> Self {
        Self {
            arrival_radius_m: 0.2,
        }
    }
}

/// The velocity the LDS asks for at `position` (before the speed limit).
pub fn lds_velocity(
    estimate: &Estimate,
    goal: Vector2<f64>,
    position: Vector2<f64>,
) -> Vector2<f64> {
    estimate.matrix() * (position - goal)
}

/// The command for the onboard controller: the LDS flow, or hold at the goal.
pub fn command(
    params: &AutopilotParams,
    estimate: &Estimate,
    goal: Vector2<f64>,
    position: Vector2<f64>,
) -> Vector2<f64> {
    if (position - goal).norm() <= params.arrival_radius_m {
        Vector2::zeros()
    } else {
        lds_velocity(estimate, goal, position)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_intent::Shape;

    #[test]
    fn the_command_points_at_the_goal_for_an_isotropic_system_and_stops_there() {
        let e = Estimate {
            goal: 0,
            shape: Shape {
                theta1: 0.0,
                theta2: std::f64::consts::FRAC_PI_2,
                r: 1.0,
            },
        };
        let g = Vector2::new(2.0, 1.0);
        let v = command(&AutopilotParams::default(), &e, g, Vector2::zeros());
        assert!((v - g).norm() < 1e-12, "{v}");
        let v = command(
            &AutopilotParams::default(),
            &e,
            g,
            g + Vector2::new(0.1, 0.0),
        );
        assert_eq!(v, Vector2::zeros());
    }
}
