//! From a direction in the image to one in the world, then in the robot's
//! command frame.
//!
//! The image is taken as a map of the floor seen from above: pointing to
//! the top of the image means the world heading `camera_yaw_deg` (ψ,
//! counter-clockwise from world +x), pointing to the image's right means
//! 90° clockwise of that. This holds for a camera looking down on the
//! floor, and for a camera facing the person if "up in the image" is taken
//! as "away from the camera". A selfie view (the image mirrored, as most
//! webcam previews are) swaps left and right: `mirrored = true` undoes it.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Calibration {
    /// World heading (degrees, CCW from +x) of "towards the image's top".
    pub camera_yaw_deg: f64,
    /// The image is mirrored left-right (a selfie view).
    pub mirrored: bool,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            camera_yaw_deg: 0.0,
            mirrored: false,
        }
    }
}

impl Calibration {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        let y = self.camera_yaw_deg;
        hint_runtime::check_ranges(&[(
            "calibration.camera_yaw_deg",
            y,
            (-360.0..=360.0).contains(&y),
            "in [-360, 360] degrees",
        )])
    }

    /// An image direction (x right, y down) as a world direction (x, y, z up).
    pub fn image_to_world(&self, d: [f64; 2]) -> [f64; 2] {
        let right = if self.mirrored { -d[0] } else { d[0] };
        let up = -d[1];
        let (s, c) = self.camera_yaw_deg.to_radians().sin_cos();
        // up ↦ (cos ψc, sin ψc); right ↦ clockwise of it, (sin ψc, −cos ψc).
        [up * c + right * s, up * s - right * c]
    }
}

/// A world direction in the command frame of a robot with heading ψ
/// ((1, 0) forward, (0, 1) right).
pub fn world_to_command(d: [f64; 2], heading: f64) -> [f64; 2] {
    let v = hint_intent::frames::world_to_command(nalgebra::Vector2::new(d[0], d[1]), heading);
    [v.x, v.y]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn pointing_right_in_the_image_is_right_of_the_robot_when_the_image_looks_along_its_heading() {
        // Image up = world +x = the robot's heading.
        let cal = Calibration::default();
        let world = cal.image_to_world([1.0, 0.0]);
        assert!(close(world, [0.0, -1.0]), "{world:?}");
        assert!(
            close(world_to_command(world, 0.0), [0.0, 1.0]),
            "right means right"
        );
        assert!(
            close(
                world_to_command(cal.image_to_world([0.0, -1.0]), 0.0),
                [1.0, 0.0]
            ),
            "up means forward"
        );
    }

    #[test]
    fn a_mirrored_image_swaps_left_and_right() {
        let cal = Calibration {
            mirrored: true,
            ..Calibration::default()
        };
        assert!(close(
            world_to_command(cal.image_to_world([1.0, 0.0]), 0.0),
            [0.0, -1.0]
        ));
        assert!(
            close(cal.image_to_world([0.0, -1.0]), [1.0, 0.0]),
            "up is unchanged"
        );
    }

    #[test]
    fn the_camera_yaw_turns_the_image_in_the_world() {
        // Image up = world +y (north); a robot heading north sees image-right as its right.
        let cal = Calibration {
            camera_yaw_deg: 90.0,
            mirrored: false,
        };
        let world = cal.image_to_world([1.0, 0.0]);
        assert!(close(world, [1.0, 0.0]), "east: {world:?}");
        let heading = std::f64::consts::FRAC_PI_2;
        assert!(close(world_to_command(world, heading), [0.0, 1.0]));
        // The same gesture seen by a robot facing east is straight ahead.
        assert!(close(world_to_command(world, 0.0), [1.0, 0.0]));
    }
}
