//! The likelihoods written plainly, one particle at a time: the reference the
//! fast per-particle loops in `kernels` are tested against, and a tool for
//! anyone checking the filter by hand.

use crate::frames::{bearing_right, command_bearing, wrap_pi};
use crate::kernels::MIN_SPEED;
use crate::params::FilterParams;
use crate::shape::Shape;
use nalgebra::Vector2;

/// cos(ẋ, A(x − x*)), or 0 when either speed is below 1e-6 m/s.
pub fn push_cosine(shape: &Shape, goal: Vector2<f64>, x: Vector2<f64>, v: Vector2<f64>) -> f64 {
    let predicted = shape.matrix() * (x - goal);
    let (pn, vn) = (predicted.norm(), v.norm());
    if pn < MIN_SPEED || vn < MIN_SPEED {
        0.0
    } else {
        predicted.dot(&v) / (pn * vn)
    }
}

/// (κ_p / N_τ) · Σₜ cos(ẋₜ, A(xₜ − x*)) over the samples of one increment.
pub fn push_log_likelihood(
    p: &FilterParams,
    shape: &Shape,
    goal: Vector2<f64>,
    positions: &[Vector2<f64>],
    velocities: &[Vector2<f64>],
) -> f64 {
    let c: f64 = positions
        .iter()
        .zip(velocities)
        .map(|(x, v)| push_cosine(shape, goal, *x, *v))
        .sum();
    p.kappa_p / p.window_samples * c
}

/// γ·ln κ_d with γ = max(exp(−Δα²/2σ_d²), ε_d), Δα the bearing error to `goal`.
pub fn direction_log_likelihood(
    p: &FilterParams,
    goal: Vector2<f64>,
    direction_cmd: Vector2<f64>,
    position: Vector2<f64>,
    heading: f64,
) -> f64 {
    let d = wrap_pi(command_bearing(direction_cmd) - bearing_right(position, heading, goal));
    let gamma = (-d * d / (2.0 * p.sigma_d * p.sigma_d)).exp().max(p.eps_d);
    gamma * p.kappa_d.ln()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn hint_straight_at_the_goal_is_worth_ln_kappa() {
        let p = FilterParams::default();
        let ll = direction_log_likelihood(
            &p,
            Vector2::new(0.0, -2.0),
            Vector2::new(0.0, 1.0),
            Vector2::zeros(),
            0.0,
        );
        assert!((ll - 30f64.ln()).abs() < 1e-12);
        // The goal on the left of a "right" hint: Δα = π, γ = ε_d.
        let ll = direction_log_likelihood(
            &p,
            Vector2::new(0.0, 2.0),
            Vector2::new(0.0, 1.0),
            Vector2::zeros(),
            0.0,
        );
        assert!((ll - 0.05 * 30f64.ln()).abs() < 1e-12);
        // 35° off: γ = e^{-1/2}.
        let goal = Vector2::new(35f64.to_radians().cos(), -35f64.to_radians().sin());
        let ll = direction_log_likelihood(&p, goal, Vector2::new(1.0, 0.0), Vector2::zeros(), 0.0);
        assert!((ll - (-0.5f64).exp() * 30f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn push_along_the_predicted_flow_scores_one_per_sample() {
        // A = −I: the flow at x points straight at the goal.
        let s = Shape {
            theta1: 0.0,
            theta2: PI / 2.0,
            r: 1.0,
        };
        let goal = Vector2::new(1.0, 0.0);
        assert!(
            (push_cosine(&s, goal, Vector2::zeros(), Vector2::new(0.2, 0.0)) - 1.0).abs() < 1e-12
        );
        assert!(
            (push_cosine(&s, goal, Vector2::zeros(), Vector2::new(-0.2, 0.0)) + 1.0).abs() < 1e-12
        );
        assert!(push_cosine(&s, goal, Vector2::zeros(), Vector2::new(0.0, 0.3)).abs() < 1e-12);
        // Standing still, or standing on the goal: no direction, no evidence.
        assert_eq!(
            push_cosine(&s, goal, Vector2::zeros(), Vector2::new(1e-7, 0.0)),
            0.0
        );
        assert_eq!(push_cosine(&s, goal, goal, Vector2::new(0.2, 0.0)), 0.0);
    }
}

/// ln P(heard `named` | the intent's goal is `goal`) for a recognizer that
/// hears the goal said with probability 1 − c and each of the other K − 1
/// goals with c / (K − 1). With one goal the name says nothing.
pub fn named_goal_log_likelihood(goal: usize, named: usize, goals: usize, confusion: f64) -> f64 {
    if goals <= 1 {
        return 0.0;
    }
    if goal == named {
        (1.0 - confusion).ln()
    } else {
        (confusion / (goals - 1) as f64).ln()
    }
}
