//! The frames HINT works in, and the one place where "right" is defined.
//!
//! World: z up, x/y on the floor, heading ψ counter-clockwise from +x.
//! Command frame: (1, 0) is forward along the heading, (0, 1) is to the
//! robot's **right**, i.e. clockwise of the heading seen from above. Bearings
//! in the command frame are therefore positive to the right, the convention
//! the paper's cross/dot formulas assume (y clockwise of x).

use nalgebra::Vector2;
use std::f64::consts::{PI, TAU};

/// Wrap an angle to [−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    // rem_euclid can round up to TAU for tiny negative inputs.
    if w > PI {
        w - TAU
    } else {
        w
    }
}

/// Bearing of `target` seen from `position` with heading `heading`,
/// positive to the right (clockwise from above), in [−π, π].
pub fn bearing_right(position: Vector2<f64>, heading: f64, target: Vector2<f64>) -> f64 {
    let d = target - position;
    let world = d.y.atan2(d.x);
    wrap_pi(heading - world)
}

/// Bearing of a command-frame direction, positive to the right.
pub fn command_bearing(d_cmd: Vector2<f64>) -> f64 {
    d_cmd.y.atan2(d_cmd.x)
}

/// A world-frame vector expressed in the command frame of a robot with `heading`.
pub fn world_to_command(v_world: Vector2<f64>, heading: f64) -> Vector2<f64> {
    let (s, c) = heading.sin_cos();
    let forward = c * v_world.x + s * v_world.y;
    // Right is the heading turned clockwise: (sin ψ, −cos ψ).
    let right = s * v_world.x - c * v_world.y;
    Vector2::new(forward, right)
}

/// A command-frame vector expressed in the world frame of a robot with `heading`.
pub fn command_to_world(v_cmd: Vector2<f64>, heading: f64) -> Vector2<f64> {
    let (s, c) = heading.sin_cos();
    Vector2::new(c * v_cmd.x + s * v_cmd.y, s * v_cmd.x - c * v_cmd.y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_goal_below_the_x_axis_is_on_the_right_of_a_robot_facing_x() {
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(0.0, -2.0));
        assert!((b - PI / 2.0).abs() < 1e-12, "{b}");
        let b = bearing_right(Vector2::zeros(), 0.0, Vector2::new(0.0, 2.0));
        assert!((b + PI / 2.0).abs() < 1e-12, "{b}");
        // Facing +y, +x is on the right.
        let b = bearing_right(Vector2::zeros(), PI / 2.0, Vector2::new(3.0, 0.0));
        assert!((b - PI / 2.0).abs() < 1e-12, "{b}");
    }

    #[test]
    fn command_right_is_world_clockwise_of_heading() {
        let w = command_to_world(Vector2::new(0.0, 1.0), 0.0);
        assert!((w - Vector2::new(0.0, -1.0)).norm() < 1e-12);
        let w = command_to_world(Vector2::new(0.0, 1.0), PI / 2.0);
        assert!((w - Vector2::new(1.0, 0.0)).norm() < 1e-12);
        let v = Vector2::new(0.3, -1.7);
        let back = world_to_command(command_to_world(v, 0.7), 0.7);
        assert!((back - v).norm() < 1e-12);
        assert!((command_bearing(Vector2::new(0.0, 1.0)) - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn wrap_stays_in_range() {
        for a in [-10.0, -PI, -1e-18, 0.0, PI, 3.5, 100.0] {
            let w = wrap_pi(a);
            assert!((-PI..=PI).contains(&w), "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-9);
        }
    }
}
