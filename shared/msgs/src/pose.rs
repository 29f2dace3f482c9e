//! The robot's pose, from mocap (`hint-mocap`) or the simulator (`hint-sim`).

use crate::error::{finite, flag, in_range};
use crate::message::impl_header_access;
use crate::{Header, InvalidMessage, Message};
use iceoryx2::prelude::ZeroCopySend;

/// Largest |coordinate| a pose may have: far outside any lab, so a value past
/// it is a unit or frame bug, not a position.
pub const MAX_POSITION_M: f64 = 1_000.0;
/// Largest speed a blimp can have (it flies at well under 1 m/s).
pub const MAX_SPEED_M_S: f64 = 20.0;

/// Position and velocity in the z-up world frame, with the mocap frame it came from.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Pose.v1")]
pub struct Pose {
    /// A pose is its own origin: `source_stamp_ns` is the time the mocap
    /// frame arrived (set by the source), or `stamp_ns` if left at 0.
    pub header: Header,
    /// Metres, world frame, z up.
    pub position: [f64; 3],
    /// m/s, world frame (estimated from positions: NatNet sends none).
    pub velocity: [f64; 3],
    /// ψ, radians, counter-clockwise from world +x.
    pub heading: f64,
    /// Motive's frame number (or the simulator's step), to count mocap drops.
    pub mocap_frame_id: u64,
    /// Motive's own latency figure for this frame (camera mid-exposure to
    /// frame sent), ns; 0 when the source does not report one.
    pub mocap_latency_ns: u64,
    /// Motive's mid-exposure timestamp, ns on Motive's clock; 0 when unknown.
    pub mocap_exposure_ns: u64,
    /// The tracked rigid body's id in the mocap system.
    pub rigid_body_id: i32,
    /// 1: tracked; 0: tracking lost, position and velocity must not be used
    /// (a lost body is published as such, never as the last good pose).
    pub valid: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
}
const _: () = assert!(core::mem::size_of::<Pose>() == 32 + 48 + 8 + 24 + 8);

impl Pose {
    pub fn tracked(position: [f64; 3], velocity: [f64; 3], heading: f64) -> Self {
        Self {
            position,
            velocity,
            heading,
            valid: 1,
            ..Self::default()
        }
    }

    /// A pose that says "tracking lost" (position and velocity zeroed).
    pub fn lost() -> Self {
        Self::default()
    }

    pub fn is_tracked(&self) -> bool {
        self.valid == 1
    }
}

impl Message for Pose {
    impl_header_access!("Pose");
    const IS_SOURCE: bool = true;

    fn validate(&self) -> Result<(), InvalidMessage> {
        let tracked = flag("pose valid flag", self.valid)?;
        if !tracked {
            // An untracked pose is a valid message: it says "don't steer on me".
            return Ok(());
        }
        for &p in &self.position {
            in_range("pose position", p, -MAX_POSITION_M, MAX_POSITION_M)?;
        }
        finite("pose velocity", &self.velocity)?;
        let speed = self.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        in_range("pose speed", speed, 0.0, MAX_SPEED_M_S)?;
        finite("pose heading", &[self.heading])?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_position_is_invalid() {
        let p = Pose::tracked([f64::NAN, 0.0, 1.0], [0.0; 3], 0.0);
        assert_eq!(
            p.validate(),
            Err(InvalidMessage::NonFinite {
                field: "pose position"
            })
        );
    }

    #[test]
    fn a_position_in_millimetres_by_mistake_is_out_of_range() {
        let p = Pose::tracked([1500.0, 0.0, 1.0], [0.0; 3], 0.0);
        assert!(matches!(
            p.validate(),
            Err(InvalidMessage::OutOfRange { .. })
        ));
    }

    #[test]
    fn a_lost_pose_is_a_valid_message_that_is_not_tracked() {
        let mut p = Pose::lost();
        p.position = [f64::NAN; 3];
        assert!(p.is_valid());
        assert!(!p.is_tracked());
    }

    #[test]
    fn an_unknown_valid_code_is_invalid() {
        let mut p = Pose::tracked([0.0; 3], [0.0; 3], 0.0);
        p.valid = 7;
        assert!(matches!(
            p.validate(),
            Err(InvalidMessage::UnknownCode { code: 7, .. })
        ));
    }
}
