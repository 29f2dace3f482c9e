//! A push in the simulated lab: the simulated participant's hand.

use crate::error::finite;
use crate::message::impl_header_access;
use crate::{Header, InvalidMessage, Message, MAX_SPEED_M_S};
use iceoryx2::prelude::ZeroCopySend;

/// `hint-participant` shoves the simulated blimp: `hint-sim` adds `delta_v`
/// to its velocity at once. (A real lab has a real hand instead.)
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Impulse.v1")]
pub struct Impulse {
    pub header: Header,
    /// Velocity change, world frame, m/s.
    pub delta_v: [f64; 2],
}
const _: () = assert!(core::mem::size_of::<Impulse>() == 32 + 16);

impl Impulse {
    pub fn new(delta_v: [f64; 2]) -> Self {
        Self {
            header: Header::default(),
            delta_v,
        }
    }
}

impl Message for Impulse {
    impl_header_access!("Impulse");

    fn validate(&self) -> Result<(), InvalidMessage> {
        finite("impulse delta_v", &self.delta_v)?;
        if self.delta_v[0].hypot(self.delta_v[1]) > MAX_SPEED_M_S {
            return Err(InvalidMessage::Inconsistent {
                field: "impulse delta_v",
                why: "faster than any blimp flies",
            });
        }
        Ok(())
    }
}
