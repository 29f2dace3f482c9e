//! From Motive's axes to our z-up world, and the heading ψ.

use serde::Deserialize;

/// Which of the server's axes points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpAxis {
    /// Motive's default: x right, y up, z towards the viewer.
    #[default]
    Y,
    /// Motive set to Z up: already our world's axes.
    Z,
}

/// A position in the z-up world, metres. Y-up: (x, y, z) → (x, −z, y), a
/// proper rotation (+90° about x), so handedness is kept.
pub fn position_to_world(up: UpAxis, p: [f32; 3]) -> [f64; 3] {
    let [x, y, z] = p.map(f64::from);
    match up {
        UpAxis::Y => [x, -z, y],
        UpAxis::Z => [x, y, z],
    }
}

/// A quaternion `[qx, qy, qz, qw]` in the z-up world. Rotating the frame by
/// R maps q to R q R⁻¹, whose vector part is R applied to q's vector part:
/// the same (x, y, z) → (x, −z, y) as for positions.
pub fn orientation_to_world(up: UpAxis, q: [f32; 4]) -> [f64; 4] {
    let [x, y, z, w] = q.map(f64::from);
    match up {
        UpAxis::Y => [x, -z, y, w],
        UpAxis::Z => [x, y, z, w],
    }
}

/// ψ: yaw of the body in the z-up world, counter-clockwise from +x, in
/// (−π, π]: the z-y-x Euler yaw, atan2(2(wz + xy), 1 − 2(y² + z²)).
pub fn heading(q_world: [f64; 4]) -> f64 {
    let [x, y, z, w] = q_world;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn y_up_height_becomes_world_z() {
        assert_eq!(
            position_to_world(UpAxis::Y, [1.0, 2.0, 3.0]),
            [1.0, -3.0, 2.0]
        );
        assert_eq!(
            position_to_world(UpAxis::Z, [1.0, 2.0, 3.0]),
            [1.0, 2.0, 3.0]
        );
    }

    #[test]
    fn a_turn_about_motive_up_is_a_turn_about_world_z() {
        // 90° about Motive's y (up) axis: q = (0, sin 45°, 0, cos 45°).
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let q = orientation_to_world(UpAxis::Y, [0.0, s, 0.0, s]);
        // About Motive's +y, x turns towards −z, which is world +y: CCW seen from above.
        assert!((heading(q) - FRAC_PI_2).abs() < 1e-6, "{}", heading(q));
    }

    #[test]
    fn identity_faces_plus_x() {
        assert_eq!(heading([0.0, 0.0, 0.0, 1.0]), 0.0);
    }
}
