//! A decoder for unit tests that need one that hears something.

use super::{DecodeError, Decoder, Heard, Utterance};

/// Hears "go right" in any audio.
pub struct GoRight;

impl Decoder for GoRight {
    fn engine(&self) -> &'static str {
        "test"
    }
    fn decode(&mut self, _: &Utterance) -> Result<Option<Heard>, DecodeError> {
        Ok(Some(Heard {
            text: "go right".into(),
            confidence: 0.9,
            rejected: None,
            note: None,
        }))
    }
}
