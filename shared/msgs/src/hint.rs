//! "Go that way": a directional hint from voice (`hint-voice`) or a gesture.

use crate::error::{finite, in_range};
use crate::message::{impl_header_access, wire_enum};
use crate::{BlimpId, BlimpName, Header, InvalidMessage, Label, Message};
use iceoryx2::prelude::ZeroCopySend;

wire_enum! {
    /// Where a hint came from.
    pub enum HintSource as "hint source" {
        Voice = 1,
        Gesture = 2,
        /// An operator at a keyboard, or a test.
        Typed = 3,
    }
}

impl HintSource {
    /// Whether the direction is fixed in the room rather than in the robot:
    /// a pointing arm shows a way across the room whichever blimp follows it,
    /// while "left" means the addressed blimp's own left. The cue router
    /// uses this when it gives a cue to another blimp than the one whose
    /// pose the producer used.
    pub fn is_world_fixed(self) -> bool {
        matches!(self, Self::Gesture)
    }
}

/// A direction in the command frame ((1,0) forward, (0,1) right) with the
/// robot's pose when the person gave it.
///
/// Producers (voice, gesture, the participant) publish it on the lab-wide
/// [`DIRECTIONAL_HINT`](crate::topics::DIRECTIONAL_HINT) topic, naming the
/// `addressee` if the person named one; `hint-attention` decides which blimp
/// it is for and republishes it on that blimp's
/// [`ROUTED_HINT`](crate::topics::ROUTED_HINT), with `addressee` set and the
/// pose that blimp's.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.DirectionalHint.v2")]
pub struct DirectionalHint {
    /// `source_stamp_ns`: the stamp of the pose at the hint.
    pub header: Header,
    /// Unique per decoder instance (e.g. the utterance counter, from 1):
    /// (publisher id, decoder, hint_id) is what the filter deduplicates on, so
    /// a repeated hint counts once, a restarted decoder (new publisher id) is
    /// heard, and several decoders' hints behind one publisher (a bridge from
    /// another host) are all heard.
    pub hint_id: u64,
    /// Command frame, need not be unit length but not zero.
    pub direction: [f64; 2],
    /// Robot position (world x, y) at the hint.
    pub position: [f64; 2],
    /// Robot heading ψ at the hint, radians.
    pub heading: f64,
    /// The decoder (or gesture model) that made it: "pocketsphinx-en", "vosk-ko".
    pub decoder: Label,
    /// The recognizer's confidence in [0, 1]; 1 for typed hints.
    pub confidence: f32,
    /// A [`HintSource`] code.
    pub source: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 7],
    /// The blimp the person named ("two, go left"); empty if none was named.
    pub addressee: BlimpName,
    /// The blimp whose pose is in `position` and `heading` (empty: no blimp's,
    /// e.g. a typed hint with a made-up pose).
    pub pose_of: BlimpName,
}
const _: () =
    assert!(core::mem::size_of::<DirectionalHint>() == 32 + 8 + 16 + 16 + 8 + 40 + 8 + 8 + 48);

impl DirectionalHint {
    pub fn new(
        source: HintSource,
        decoder: Label,
        hint_id: u64,
        direction: [f64; 2],
        position: [f64; 2],
        heading: f64,
        confidence: f32,
    ) -> Self {
        Self {
            header: Header::default(),
            hint_id,
            direction,
            position,
            heading,
            decoder,
            confidence,
            source: source as u8,
            _reserved: [0; 7],
            addressee: BlimpName::empty(),
            pose_of: BlimpName::empty(),
        }
    }

    /// Names the blimp the person addressed.
    pub fn addressed_to(mut self, blimp: &BlimpId) -> Self {
        self.addressee = blimp.to_name();
        self
    }

    /// Says whose pose `position` and `heading` are.
    pub fn with_pose_of(mut self, blimp: &BlimpId) -> Self {
        self.pose_of = blimp.to_name();
        self
    }

    /// The named blimp, if any (an invalid id is refused by `validate`).
    pub fn addressee(&self) -> Option<BlimpId> {
        BlimpId::from_name(&self.addressee).ok().flatten()
    }

    /// The blimp whose pose the hint carries, if any.
    pub fn pose_of(&self) -> Option<BlimpId> {
        BlimpId::from_name(&self.pose_of).ok().flatten()
    }

    pub fn source(&self) -> Result<HintSource, InvalidMessage> {
        HintSource::from_code(self.source)
    }
}

impl Message for DirectionalHint {
    impl_header_access!("DirectionalHint");

    fn validate(&self) -> Result<(), InvalidMessage> {
        self.source()?;
        finite("hint direction", &self.direction)?;
        if self.direction[0] == 0.0 && self.direction[1] == 0.0 {
            return Err(InvalidMessage::Inconsistent {
                field: "hint direction",
                why: "zero length",
            });
        }
        finite("hint position", &self.position)?;
        finite("hint heading", &[self.heading])?;
        in_range("hint confidence", self.confidence as f64, 0.0, 1.0)?;
        self.decoder.validate()?;
        BlimpId::from_name(&self.addressee)?;
        BlimpId::from_name(&self.pose_of)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn left() -> DirectionalHint {
        let decoder = Label::new("decoder", "typed").unwrap();
        DirectionalHint::new(
            HintSource::Voice,
            decoder,
            7,
            [0.0, -1.0],
            [1.0, 2.0],
            0.5,
            0.9,
        )
    }

    #[test]
    fn a_well_formed_hint_is_valid() {
        assert_eq!(left().validate(), Ok(()));
        assert_eq!(left().source(), Ok(HintSource::Voice));
    }

    #[test]
    fn a_zero_direction_is_invalid() {
        let mut h = left();
        h.direction = [0.0, 0.0];
        assert!(!h.is_valid());
    }

    #[test]
    fn the_addressee_and_pose_owner_round_trip_and_a_bad_id_is_invalid() {
        let two = BlimpId::new("two").unwrap();
        let h = left().addressed_to(&two);
        assert_eq!(h.addressee(), Some(two.clone()));
        assert_eq!(h.pose_of(), None);
        assert_eq!(h.validate(), Ok(()));
        let mut bad = h;
        bad.addressee = BlimpName::new("t", "Not An Id").unwrap();
        assert!(!bad.is_valid());
    }

    #[test]
    fn only_a_gesture_is_fixed_in_the_room() {
        assert!(HintSource::Gesture.is_world_fixed());
        assert!(!HintSource::Voice.is_world_fixed());
        assert!(!HintSource::Typed.is_world_fixed());
    }

    #[test]
    fn a_confidence_above_one_is_out_of_range() {
        let mut h = left();
        h.confidence = 1.5;
        assert!(matches!(
            h.validate(),
            Err(InvalidMessage::OutOfRange { .. })
        ));
    }
}
