//! What a voice decoder heard, for logs and the monitor.

use crate::error::in_range;
use crate::message::impl_header_access;
use crate::{CapacityError, FixedText, Header, InvalidMessage, Label, Message};
use iceoryx2::prelude::ZeroCopySend;

/// Bytes of transcript text: a spoken command is a few words; 256 bytes hold
/// a long sentence of out-of-grammar speech in Korean (3 bytes a syllable).
pub const TRANSCRIPT_CAPACITY: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[repr(C)]
#[type_name("hint.Transcript.v1")]
pub struct Transcript {
    pub header: Header,
    /// The utterance counter; equals the `hint_id` of the hint it produced, if any.
    pub utterance_id: u64,
    pub decoder: Label,
    pub text: FixedText<TRANSCRIPT_CAPACITY>,
    /// In [0, 1].
    pub confidence: f32,
    /// 1 if this transcript produced a hint, 0 if it was dropped (unknown word, low confidence).
    pub produced_hint: u8,
    #[cfg_attr(feature = "serde", serde(skip))]
    _reserved: [u8; 3],
}

impl Transcript {
    /// Refuses text over [`TRANSCRIPT_CAPACITY`] bytes: the decoder should
    /// publish it in parts or log it, not send half a sentence as if whole.
    pub fn new(
        utterance_id: u64,
        decoder: Label,
        text: &str,
        confidence: f32,
        produced_hint: bool,
    ) -> Result<Self, CapacityError> {
        Ok(Self {
            header: Header::default(),
            utterance_id,
            decoder,
            text: FixedText::new("transcript text", text)?,
            confidence,
            produced_hint: produced_hint as u8,
            _reserved: [0; 3],
        })
    }
}

impl Message for Transcript {
    impl_header_access!("Transcript");

    fn validate(&self) -> Result<(), InvalidMessage> {
        crate::error::flag("transcript produced_hint flag", self.produced_hint)?;
        in_range("transcript confidence", self.confidence as f64, 0.0, 1.0)?;
        self.decoder.validate()?;
        self.text.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transcript_text_over_capacity_is_refused() {
        let decoder = Label::new("decoder", "vosk-ko").unwrap();
        let long = "가".repeat(TRANSCRIPT_CAPACITY / 3 + 1);
        assert!(Transcript::new(1, decoder, &long, 0.5, false).is_err());
        let t = Transcript::new(1, decoder, "왼쪽", 0.5, true).unwrap();
        assert_eq!(t.text.as_str().unwrap(), "왼쪽");
        assert!(t.is_valid());
    }
}
