//! Typed lines: the text is the transcript, with confidence 1.

use super::{DecodeError, Decoder, Heard, Utterance};

pub struct TypedDecoder;

impl Decoder for TypedDecoder {
    fn engine(&self) -> &'static str {
        "typed"
    }

    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        match utterance {
            Utterance::Text(t) if t.trim().is_empty() => Ok(None),
            Utterance::Text(t) => Ok(Some(Heard {
                text: t.trim().to_string(),
                confidence: 1.0,
                rejected: None,
                note: None,
            })),
            Utterance::Audio(_) => Err(DecodeError::WrongInput {
                decoder: "typed",
                what: "audio",
            }),
        }
    }
}
