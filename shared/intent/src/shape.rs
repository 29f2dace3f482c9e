//! The shape of an intent: the eigen-structure of the LDS matrix
//! A = V diag(−1, −1/r) V⁻¹ with unit eigenvectors at ϑ₁, ϑ₂.

use crate::fastmath::sin_cos_half_turn;
use crate::params::FilterParams;
use nalgebra::Matrix2;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One shape hypothesis: eigenvector angles in [0, π) and eigenvalue ratio r.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    pub theta1: f64,
    pub theta2: f64,
    pub r: f64,
}

/// The four entries of A, row-major.
pub type MatrixEntries = [f64; 4];

impl Shape {
    /// The LDS matrix A of this shape.
    pub fn matrix(&self) -> Matrix2<f64> {
        let [a11, a12, a21, a22] = lds_entries(self.theta1, self.theta2, self.r);
        Matrix2::new(a11, a12, a21, a22)
    }

    /// Angular separation of the two eigenvectors, modulo π.
    pub fn separation(&self) -> f64 {
        separation(self.theta1, self.theta2)
    }

    /// Draw from the shape prior: ϑ₁ ~ U[0, π), s ~ U[min_sep, π − min_sep],
    /// ϑ₂ = (ϑ₁ + s) mod π, r ~ U[r_min, 1].
    pub fn sample_prior<R: Rng + ?Sized>(rng: &mut R, p: &FilterParams) -> Self {
        loop {
            let theta1 = rng.random_range(0.0..PI);
            let s = rng.random_range(p.min_sep..=PI - p.min_sep);
            let theta2 = wrap_half_turn(theta1 + s);
            let r = rng.random_range(p.r_min..=1.0);
            // Rounding in the wrap can land a hair inside min_sep; draw again.
            if separation(theta1, theta2) >= p.min_sep {
                return Self { theta1, theta2, r };
            }
        }
    }
}

/// d = min(|ϑ₁ − ϑ₂|, π − |ϑ₁ − ϑ₂|) for angles in [0, π).
pub fn separation(theta1: f64, theta2: f64) -> f64 {
    let d = (theta1 - theta2).abs();
    d.min(PI - d)
}

/// Wrap an eigenvector angle into [0, π): a direction and its opposite are one eigenvector.
pub fn wrap_half_turn(theta: f64) -> f64 {
    let w = theta.rem_euclid(PI);
    if w >= PI {
        0.0
    } else {
        w
    }
}

/// A = V diag(−1, −1/r) V⁻¹ written out, for V = [v(ϑ₁) v(ϑ₂)], v(ϑ) = (cos ϑ, sin ϑ).
/// With det V = sin(ϑ₂ − ϑ₁):
///   A = 1/det · [[−c₁s₂ + c₂s₁/r,  c₁c₂(1 − 1/r)],
///                [s₁s₂(1/r − 1),   s₁c₂ − s₂c₁/r]].
#[inline(always)]
pub fn lds_entries(theta1: f64, theta2: f64, r: f64) -> MatrixEntries {
    let (s1, c1) = sin_cos_half_turn(theta1);
    let (s2, c2) = sin_cos_half_turn(theta2);
    entries_from_trig(s1, c1, s2, c2, r)
}

#[inline(always)]
pub(crate) fn entries_from_trig(s1: f64, c1: f64, s2: f64, c2: f64, r: f64) -> MatrixEntries {
    // r ≥ r_min > 0 and |det| = |sin(ϑ₂ − ϑ₁)| ≥ sin(min_sep) > 0.
    let inv_r = 1.0 / r;
    let inv_det = 1.0 / (c1 * s2 - s1 * c2);
    [
        (c2 * s1 * inv_r - c1 * s2) * inv_det,
        c1 * c2 * (1.0 - inv_r) * inv_det,
        s1 * s2 * (inv_r - 1.0) * inv_det,
        (s1 * c2 - s2 * c1 * inv_r) * inv_det,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn v(theta: f64) -> Vector2<f64> {
        Vector2::new(theta.cos(), theta.sin())
    }

    #[test]
    fn eigenvectors_and_eigenvalues_are_the_shape() {
        let s = Shape {
            theta1: 30f64.to_radians(),
            theta2: 100f64.to_radians(),
            r: 0.25,
        };
        let a = s.matrix();
        // A v1 = −v1 and A v2 = −(1/r) v2.
        assert!((a * v(s.theta1) + v(s.theta1)).norm() < 1e-12);
        assert!((a * v(s.theta2) + 4.0 * v(s.theta2)).norm() < 1e-12);
        // Trace and determinant of diag(−1, −4).
        assert!((a.trace() + 5.0).abs() < 1e-12);
        assert!((a.determinant() - 4.0).abs() < 1e-12);
    }

    #[test]
    fn worked_example_orthogonal_axes() {
        // ϑ₁ = 0, ϑ₂ = 90°, r = 0.5: A = diag(−1, −2) exactly.
        let a = Shape {
            theta1: 0.0,
            theta2: PI / 2.0,
            r: 0.5,
        }
        .matrix();
        let expect = Matrix2::new(-1.0, 0.0, 0.0, -2.0);
        assert!((a - expect).norm() < 1e-12, "{a}");
        // ϑ₁ = 45°, ϑ₂ = 135°, r = 1: isotropic, A = −I.
        let a = Shape {
            theta1: PI / 4.0,
            theta2: 3.0 * PI / 4.0,
            r: 1.0,
        }
        .matrix();
        assert!((a + Matrix2::identity()).norm() < 1e-12);
    }

    #[test]
    fn matrix_matches_the_textbook_product() {
        let s = Shape {
            theta1: 2.9,
            theta2: 0.4,
            r: 0.13,
        };
        let vm = Matrix2::from_columns(&[v(s.theta1), v(s.theta2)]);
        let d = Matrix2::new(-1.0, 0.0, 0.0, -1.0 / s.r);
        let reference = vm * d * vm.try_inverse().unwrap();
        assert!((s.matrix() - reference).norm() < 1e-9);
    }

    #[test]
    fn separation_is_modulo_pi() {
        assert!((separation(0.1, PI - 0.1) - 0.2).abs() < 1e-12);
        assert!((separation(0.5, 1.0) - 0.5).abs() < 1e-12);
    }
}
