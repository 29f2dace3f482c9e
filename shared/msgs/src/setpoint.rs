//! What `hint-radio` commanded, on every radio tick.

use crate::error::{finite, in_range};
use crate::message::{impl_header_access, wire_enum};
use crate::{Header, InvalidMessage, Message};
use iceoryx2::prelude::ZeroCopySend;

/// Largest commanded speed a setpoint may carry; the radio's own speed limit
/// (config) is lower, this only catches a broken computation.
pub const MAX_SETPOINT_SPEED_M_S: f64 = 5.0;

wire_enum! {
    /// Why the radio sent what it sent.
    pub enum SetpointMode as "setpoint mode" {
        /// ẋ_d = A(x − x*) from the committed estimate, clamped.
        Streaming = 1,
        /// A push is under way: the person moves the blimp, the radio coasts or brakes.
        Yielding = 2,
        /// Stale pose, stale estimate or a dead upstream node: zero velocity.
        Watchdog = 3,
        /// Emergency stop engaged: zero velocity until reset.
        EStop = 4,
    }
}

/// A velocity command in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Setpoint.v2")]
pub struct Setpoint {
    /// `source_stamp_ns`: the pose the command was computed from.
    pub header: Header,
    /// m/s, world frame.
    pub velocity: [f64; 3],
    /// rad/s.
    pub yaw_rate: f64,
    /// `header.seq` of the estimate used (for tracing), 0 if none.
    pub estimate_seq: u64,
    /// `monotonic_ns()` when the radio took the pose of `source_stamp_ns` off
    /// the bus, 0 if none: pose publish → here is the hop's IPC, here →
    /// `stamp_ns` the radio's own work. (Absent in older recordings: 0.)
    #[cfg_attr(feature = "serde", serde(default))]
    pub pose_received_ns: u64,
    /// A [`SetpointMode`] code.
    pub mode: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 7],
}
const _: () = assert!(core::mem::size_of::<Setpoint>() == 32 + 24 + 8 + 8 + 8 + 8);

impl Setpoint {
    pub fn new(mode: SetpointMode, velocity: [f64; 3], yaw_rate: f64, estimate_seq: u64) -> Self {
        Self {
            header: Header::default(),
            velocity,
            yaw_rate,
            estimate_seq,
            pose_received_ns: 0,
            mode: mode as u8,
            _reserved: [0; 7],
        }
    }

    /// Zero velocity for the watchdog or the e-stop.
    pub fn stop(mode: SetpointMode) -> Self {
        Self::new(mode, [0.0; 3], 0.0, 0)
    }

    pub fn mode(&self) -> Result<SetpointMode, InvalidMessage> {
        SetpointMode::from_code(self.mode)
    }
}

impl Message for Setpoint {
    impl_header_access!("Setpoint");

    fn validate(&self) -> Result<(), InvalidMessage> {
        let mode = self.mode()?;
        finite("setpoint velocity", &self.velocity)?;
        finite("setpoint yaw rate", &[self.yaw_rate])?;
        let speed = self.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        in_range("setpoint speed", speed, 0.0, MAX_SETPOINT_SPEED_M_S)?;
        let moving = speed != 0.0 || self.yaw_rate != 0.0;
        if moving && matches!(mode, SetpointMode::Watchdog | SetpointMode::EStop) {
            return Err(InvalidMessage::Inconsistent {
                field: "setpoint velocity",
                why: "watchdog and e-stop setpoints are zero",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_moving_estop_setpoint_is_inconsistent() {
        let s = Setpoint::new(SetpointMode::EStop, [0.1, 0.0, 0.0], 0.0, 0);
        assert!(matches!(
            s.validate(),
            Err(InvalidMessage::Inconsistent { .. })
        ));
        assert!(Setpoint::stop(SetpointMode::EStop).is_valid());
    }

    #[test]
    fn a_setpoint_faster_than_any_blimp_is_out_of_range() {
        let s = Setpoint::new(SetpointMode::Streaming, [9.0, 0.0, 0.0], 0.0, 0);
        assert!(matches!(
            s.validate(),
            Err(InvalidMessage::OutOfRange { .. })
        ));
    }
}
