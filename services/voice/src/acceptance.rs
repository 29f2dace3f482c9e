//! Which decoder answers become commands: the phrase table reads the
//! transcript, and the command must be heard confidently enough. A stop has
//! a bound of its own, lower: the safety word is taken on less evidence (a
//! false stop costs a pause, a missed one a collision).

use crate::decoder::Heard;
use crate::vocab::{Command, Utterance, Vocabulary};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acceptance {
    /// A direction below this confidence is dropped.
    pub min_confidence: f32,
    /// A stop below this confidence is dropped.
    pub stop_min_confidence: f32,
}

impl Acceptance {
    /// The command in `heard`, or why there is none (logged).
    pub fn judge(&self, vocabulary: &Vocabulary, heard: &Heard) -> Result<Utterance, String> {
        if let Some(why) = &heard.rejected {
            return Err(why.clone());
        }
        let u = vocabulary.parse(&heard.text).map_err(|e| e.to_string())?;
        let min = match u.command {
            Command::Stop => self.stop_min_confidence,
            _ => self.min_confidence,
        };
        if heard.confidence < min {
            return Err(format!("confidence {:.2} below {min:.2}", heard.confidence));
        }
        Ok(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heard(text: &str, confidence: f32) -> Heard {
        Heard {
            text: text.into(),
            confidence,
            rejected: None,
            note: None,
        }
    }

    #[test]
    fn a_stop_is_taken_on_less_confidence_than_a_direction() {
        let a = Acceptance {
            min_confidence: 0.5,
            stop_min_confidence: 0.1,
        };
        let v = Vocabulary::english();
        let command = |t, c| a.judge(&v, &heard(t, c)).map(|u| u.command);
        assert_eq!(command("stop", 0.3), Ok(Command::Stop));
        assert!(command("stop", 0.05).is_err());
        assert!(command("go left", 0.3).unwrap_err().contains("below 0.50"));
        assert_eq!(command("go left", 0.6), Ok(Command::Left));
        assert!(command("all right then", 0.9).is_err());
    }
}
