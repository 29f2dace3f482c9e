//! Moonshine's transcript with PocketSphinx's grammar beside it (the
//! config's `[moonshine] beside = "pocketsphinx"`): both decode the
//! utterance at once, on two threads, and the phrase table reads both.
//!
//! - A stop from either is the stop (the safety word: a false stop is
//!   preferred to a missed one).
//! - Else Moonshine's command, if its transcript is one.
//! - Else PocketSphinx's answer, as PocketSphinx gave it (its garbage path
//!   and quiet-word filter did the rejecting).
//!
//! Fitted on the corpus's development half (services/voice/README.md):
//! Moonshine alone misses directions in the synthetic voices ("ghost raid"
//! for "go straight") but rejects what is no command; PocketSphinx's grammar
//! hears the directions. A veto of PocketSphinx's direction by a Moonshine
//! sentence was measured and lost more directions than it gained rejections.

use super::moonshine::MoonshineDecoder;
use super::pocketsphinx::PocketsphinxDecoder;
use super::{DecodeError, Decoder, Heard, Utterance};
use crate::vocab::{Command, Vocabulary};

pub struct PairedDecoder {
    moonshine: MoonshineDecoder,
    pocketsphinx: PocketsphinxDecoder,
    vocabulary: Vocabulary,
}

impl PairedDecoder {
    pub fn new(
        moonshine: MoonshineDecoder,
        pocketsphinx: PocketsphinxDecoder,
        vocabulary: &Vocabulary,
    ) -> Self {
        Self {
            moonshine,
            pocketsphinx,
            vocabulary: vocabulary.clone(),
        }
    }
}

/// What the phrase table makes of a decoder's answer (`None`: no command).
fn command(vocabulary: &Vocabulary, heard: &Option<Heard>) -> Option<Command> {
    let h = heard.as_ref()?;
    if h.rejected.is_some() {
        return None;
    }
    vocabulary.classify(&h.text).ok()
}

/// The pair's rule (module docs): which of the two answers stands.
pub fn choose(
    vocabulary: &Vocabulary,
    transcript: Option<Heard>,
    grammar: Option<Heard>,
) -> Option<Heard> {
    let (t, g) = (
        command(vocabulary, &transcript),
        command(vocabulary, &grammar),
    );
    let note = format!(
        "moonshine {:?}, pocketsphinx {:?}",
        transcript.as_ref().map_or("", |h| h.text.as_str()),
        grammar.as_ref().map_or("", |h| h.text.as_str()),
    );
    let with_note = |h: Option<Heard>| {
        h.map(|mut h| {
            h.note = Some(match h.note.take() {
                Some(n) => format!("{note}; {n}"),
                None => note.clone(),
            });
            h
        })
    };
    if t == Some(Command::Stop) {
        return with_note(transcript);
    }
    if g == Some(Command::Stop) {
        return with_note(grammar);
    }
    if t.is_some() {
        return with_note(transcript);
    }
    match grammar {
        Some(_) => with_note(grammar),
        None => with_note(transcript),
    }
}

impl Decoder for PairedDecoder {
    fn engine(&self) -> &'static str {
        "moonshine"
    }

    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        let (moonshine, pocketsphinx) = (&mut self.moonshine, &mut self.pocketsphinx);
        let (transcript, grammar) = std::thread::scope(|s| {
            let g = s.spawn(|| pocketsphinx.decode(utterance));
            let t = moonshine.decode(utterance);
            (t, g.join())
        });
        let grammar = grammar.map_err(|_| DecodeError::Engine {
            decoder: "pocketsphinx",
            why: "its thread panicked".into(),
        })??;
        Ok(choose(&self.vocabulary, transcript?, grammar))
    }

    fn prepare(&mut self) -> Result<(), DecodeError> {
        self.pocketsphinx.prepare()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heard(text: &str) -> Option<Heard> {
        Some(Heard {
            text: text.into(),
            confidence: 1.0,
            rejected: None,
            note: None,
        })
    }

    fn pick(t: Option<Heard>, g: Option<Heard>) -> Option<Command> {
        let v = Vocabulary::english();
        choose(&v, t, g).and_then(|h| v.classify(&h.text).ok())
    }

    #[test]
    fn a_stop_from_either_side_is_the_stop() {
        assert_eq!(pick(heard("Go left."), heard("stop")), Some(Command::Stop));
        assert_eq!(
            pick(heard("Stop it!"), heard("go left")),
            Some(Command::Stop)
        );
        assert_eq!(pick(None, heard("stop")), Some(Command::Stop));
    }

    #[test]
    fn the_transcripts_command_wins_over_the_grammars() {
        assert_eq!(
            pick(heard("Go to the left."), heard("right")),
            Some(Command::Left)
        );
    }

    #[test]
    fn the_grammar_answers_when_the_transcript_is_no_command() {
        assert_eq!(
            pick(heard("Ghost raid."), heard("go straight")),
            Some(Command::Straight)
        );
        assert_eq!(pick(None, heard("go back")), Some(Command::Back));
        assert_eq!(pick(heard("All right, then."), None), None);
        assert_eq!(
            pick(heard("All right, then."), heard("all right then")),
            None
        );
    }
}
