//! Which blimp the person is attending to: where an unaddressed cue goes.

use crate::message::{impl_header_access, wire_enum};
use crate::{BlimpId, BlimpName, Header, InvalidMessage, Message};
use iceoryx2::prelude::ZeroCopySend;

wire_enum! {
    /// Why `hint-attention` holds the blimp it holds.
    pub enum AttentionReason as "attention reason" {
        /// Nobody has interacted with any blimp yet (and there are several).
        Nobody = 0,
        /// The lab flies one blimp: every cue is for it.
        Only = 1,
        /// The person named it in a spoken cue.
        Named = 2,
        /// The person pushed it.
        Pushed = 3,
    }
}

/// The cue router's state, on every change and at a low steady rate.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Attention.v1")]
pub struct Attention {
    pub header: Header,
    /// The blimp an unaddressed cue goes to now; empty when none.
    pub blimp: BlimpName,
    /// `monotonic_ns()` of the interaction that made it so (0 if none).
    pub since_ns: u64,
    /// Cues routed so far, and cues dropped (no blimp to give them to, an
    /// unknown name, no pose of the addressee yet).
    pub routed: u64,
    pub dropped: u64,
    /// An [`AttentionReason`] code.
    pub reason: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 7],
}
const _: () = assert!(core::mem::size_of::<Attention>() == 32 + 24 + 8 + 16 + 8);

impl Attention {
    pub fn new(blimp: Option<&BlimpId>, reason: AttentionReason, since_ns: u64) -> Self {
        Self {
            header: Header::default(),
            blimp: blimp.map(BlimpId::to_name).unwrap_or_default(),
            since_ns,
            routed: 0,
            dropped: 0,
            reason: reason as u8,
            _reserved: [0; 7],
        }
    }

    pub fn blimp(&self) -> Option<BlimpId> {
        BlimpId::from_name(&self.blimp).ok().flatten()
    }

    pub fn reason(&self) -> Result<AttentionReason, InvalidMessage> {
        AttentionReason::from_code(self.reason)
    }
}

impl Message for Attention {
    impl_header_access!("Attention");

    fn validate(&self) -> Result<(), InvalidMessage> {
        let reason = self.reason()?;
        let blimp = BlimpId::from_name(&self.blimp)?;
        if blimp.is_none() != (reason == AttentionReason::Nobody) {
            return Err(InvalidMessage::Inconsistent {
                field: "attention blimp",
                why: "a blimp is held exactly when the reason is not `nobody`",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_blimp_needs_a_reason_and_no_blimp_needs_none() {
        let two = BlimpId::new("two").unwrap();
        assert!(Attention::new(Some(&two), AttentionReason::Named, 5).is_valid());
        assert!(Attention::new(None, AttentionReason::Nobody, 0).is_valid());
        assert!(!Attention::new(None, AttentionReason::Pushed, 0).is_valid());
        assert!(!Attention::new(Some(&two), AttentionReason::Nobody, 0).is_valid());
        let mut bad = Attention::new(Some(&two), AttentionReason::Named, 5);
        bad.reason = 9;
        assert!(!bad.is_valid());
    }
}
