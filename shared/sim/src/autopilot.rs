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
    /// Uncertainty-aware flight: the speed (after the limit) scales with the
    /// committed goal's posterior, so a goal held at 40% is flown to at 40%
    /// of the speed, and a wrong commitment costs less. Off by default.
    pub speed_by_posterior: bool,
}

impl Default for AutopilotParams {
    fn default() -> Self {
        Self {
            arrival_radius_m: 0.2,
            speed_by_posterior: false,
        }
    }
}

/// `command` limited to `limit` m/s, then scaled by `belief` ∈ [0, 1]: the
/// committed goal's posterior.
pub fn scaled_by_belief(command: Vector2<f64>, limit: f64, belief: f64) -> Vector2<f64> {
    let speed = command.norm();
    let limited = if speed > limit {
        command * (limit / speed)
    } else {
        command
    };
    limited * belief.clamp(0.0, 1.0)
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

    #[test]
    fn a_goal_held_at_forty_percent_is_flown_to_at_forty_percent_of_the_limit() {
        let v = scaled_by_belief(Vector2::new(3.0, 4.0), 0.5, 0.4);
        assert!((v - Vector2::new(0.12, 0.16)).norm() < 1e-12, "{v}");
        // Below the limit only the belief scales it; a certain goal is flown as before.
        let slow = Vector2::new(0.1, 0.0);
        assert_eq!(scaled_by_belief(slow, 0.5, 1.0), slow);
        assert_eq!(scaled_by_belief(slow, 0.5, 0.5), Vector2::new(0.05, 0.0));
    }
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
