//! Planar blimp dynamics: what the onboard controller, the air and a
//! person's hand do to the robot's velocity and heading.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Physical parameters of the blimp. Defaults are a small indoor blimp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BlimpParams {
    /// Time constant of the onboard velocity controller, s: the commanded
    /// velocity is reached to 63% after this long (closed loop, drag included).
    pub controller_tau_s: f64,
    /// Largest speed the controller will command, m/s.
    pub speed_limit_mps: f64,
    /// Time constant of aerodynamic drag when nothing drives the blimp, s:
    /// a coasting blimp keeps e^-1 of its speed after this long.
    pub drag_tau_s: f64,
    /// Largest turn rate of the heading, degrees per second.
    pub yaw_rate_deg_s: f64,
    /// Below this commanded speed the heading is held, m/s (no turning on the spot).
    pub turn_min_speed_mps: f64,
    /// Radius of the envelope for collisions, m.
    pub body_radius_m: f64,
    /// Physics sub-steps per mocap sample.
    pub substeps: usize,
}

impl Default for BlimpParams {
    fn default() -> Self {
        Self {
            controller_tau_s: 0.6,
            speed_limit_mps: 0.5,
            drag_tau_s: 3.0,
            yaw_rate_deg_s: 90.0,
            turn_min_speed_mps: 0.03,
            body_radius_m: 0.25,
            substeps: 4,
        }
    }
}

/// What the radio does while a person pushes the blimp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RadioYield {
    /// Motors off: the blimp coasts on drag (the push's motion is the evidence).
    #[default]
    Coast,
    /// The controller holds zero velocity: the push decays with the controller's time constant.
    Brake,
}

/// What drives the blimp during one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// The controller tracks this velocity (clamped to the speed limit).
    Track(Vector2<f64>),
    /// The radio yields to a push.
    Yield(RadioYield),
}

/// The blimp's state in the world frame (z up, heading CCW from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blimp {
    pub position: Vector2<f64>,
    pub velocity: Vector2<f64>,
    /// Heading ψ, radians, counter-clockwise from +x.
    pub heading: f64,
}

impl Blimp {
    pub fn at_rest(position: Vector2<f64>, heading: f64) -> Self {
        Self {
            position,
            velocity: Vector2::zeros(),
            heading,
        }
    }

    /// A push: the hand changes the velocity at once by `delta_v`.
    pub fn push(&mut self, delta_v: Vector2<f64>) {
        self.velocity += delta_v;
    }

    /// Advance by `dt` seconds in `params.substeps` exact sub-steps.
    pub fn step(&mut self, params: &BlimpParams, drive: Drive, dt: f64) {
        let n = params.substeps.max(1);
        let h = dt / n as f64;
        for _ in 0..n {
            self.substep(params, drive, h);
        }
    }

    fn substep(&mut self, p: &BlimpParams, drive: Drive, h: f64) {
        let (target, tau) = match drive {
            Drive::Track(v) => (clamp_speed(v, p.speed_limit_mps), p.controller_tau_s),
            Drive::Yield(RadioYield::Brake) => (Vector2::zeros(), p.controller_tau_s),
            Drive::Yield(RadioYield::Coast) => (Vector2::zeros(), p.drag_tau_s),
        };
        // Exact solution of v' = (target − v)/τ over h, and its integral for x.
        let decay = (-h / tau).exp();
        let v0 = self.velocity - target;
        self.position += target * h + v0 * (tau * (1.0 - decay));
        self.velocity = target + v0 * decay;
        if let Drive::Track(_) = drive {
            if target.norm() >= p.turn_min_speed_mps {
                let want = target.y.atan2(target.x);
                let max_turn = p.yaw_rate_deg_s.to_radians() * h;
                let err = hint_intent::frames::wrap_pi(want - self.heading);
                self.heading = wrap_heading(self.heading + err.clamp(-max_turn, max_turn));
            }
        }
    }
}

/// Scale `v` down to at most `limit` in length, keeping its direction.
pub fn clamp_speed(v: Vector2<f64>, limit: f64) -> Vector2<f64> {
    let s = v.norm();
    if s > limit && s > 0.0 {
        v * (limit / s)
    } else {
        v
    }
}

fn wrap_heading(a: f64) -> f64 {
    let w = hint_intent::frames::wrap_pi(a);
    if w <= -PI {
        w + 2.0 * PI
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BlimpParams {
        BlimpParams::default()
    }

    #[test]
    fn a_push_is_a_velocity_jump_that_decays_on_drag_when_coasting() {
        let p = params();
        let mut b = Blimp::at_rest(Vector2::zeros(), 0.0);
        b.push(Vector2::new(0.4, 0.0));
        assert_eq!(b.velocity, Vector2::new(0.4, 0.0));
        b.step(&p, Drive::Yield(RadioYield::Coast), p.drag_tau_s);
        let expect = 0.4 * (-1f64).exp();
        assert!((b.velocity.x - expect).abs() < 1e-9, "{}", b.velocity.x);
        // Distance coasted is v0·τ·(1 − e^-1).
        let dist = 0.4 * p.drag_tau_s * (1.0 - (-1f64).exp());
        assert!((b.position.x - dist).abs() < 1e-9, "{}", b.position.x);
        assert_eq!(b.velocity.y, 0.0);
        assert_eq!(b.heading, 0.0, "a coasting blimp does not turn");
    }

    #[test]
    fn braking_stops_a_push_faster_than_coasting() {
        let p = params();
        let mut coast = Blimp::at_rest(Vector2::zeros(), 0.0);
        let mut brake = coast;
        coast.push(Vector2::new(0.4, 0.0));
        brake.push(Vector2::new(0.4, 0.0));
        coast.step(&p, Drive::Yield(RadioYield::Coast), 1.0);
        brake.step(&p, Drive::Yield(RadioYield::Brake), 1.0);
        assert!(brake.velocity.x < 0.5 * coast.velocity.x);
        assert!((brake.velocity.x - 0.4 * (-1.0 / p.controller_tau_s).exp()).abs() < 1e-9);
    }

    #[test]
    fn the_controller_tracks_a_command_with_its_time_constant() {
        let p = params();
        let mut b = Blimp::at_rest(Vector2::zeros(), 0.0);
        let cmd = Vector2::new(0.3, 0.0);
        b.step(&p, Drive::Track(cmd), p.controller_tau_s);
        assert!((b.velocity.x - 0.3 * (1.0 - (-1f64).exp())).abs() < 1e-9);
        b.step(&p, Drive::Track(cmd), 10.0 * p.controller_tau_s);
        assert!((b.velocity - cmd).norm() < 1e-4);
    }

    #[test]
    fn commands_beyond_the_speed_limit_are_clamped() {
        let p = params();
        let mut b = Blimp::at_rest(Vector2::zeros(), 0.0);
        b.step(&p, Drive::Track(Vector2::new(3.0, 4.0)), 20.0);
        assert!((b.velocity.norm() - p.speed_limit_mps).abs() < 1e-6);
        assert!((b.velocity.y / b.velocity.x - 4.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn heading_turns_toward_the_command_at_the_yaw_rate_limit() {
        let p = params();
        let mut b = Blimp::at_rest(Vector2::zeros(), 0.0);
        // Command straight to the left (+y, world): a 90° turn takes 1 s at 90°/s.
        b.step(&p, Drive::Track(Vector2::new(0.0, 0.3)), 0.5);
        assert!(
            (b.heading - 45f64.to_radians()).abs() < 1e-9,
            "{}",
            b.heading
        );
        b.step(&p, Drive::Track(Vector2::new(0.0, 0.3)), 1.0);
        assert!((b.heading - 90f64.to_radians()).abs() < 1e-9);
    }
}
