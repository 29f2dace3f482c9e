//! Moonshine's transcript with PocketSphinx's grammar beside it (the
//! config's `[moonshine] beside = "pocketsphinx"`): both decode the
//! utterance at once, on two threads, and the phrase table reads both.
//!
//! - A stop from either is the stop (the safety word: a false stop is
//!   preferred to a missed one).
//! - Else Moonshine's command, if its transcript is one.
//! - Else PocketSphinx's answer, as PocketSphinx gave it (its garbage path
//!   and quiet-word filter did the rejecting), unless Moonshine is sure of
//!   a transcript that is no command (`[moonshine.veto]`: its confidence at
//!   least `confidence`). A stop survives that veto unless the transcript
//!   also sounds like no stop phrase (its phonetic stop cost at least
//!   `stop_cost`; without `[moonshine.sounds_like]` a stop always survives).
//!   With `stop_amid_words`, PocketSphinx's stop amid that many words of no
//!   phrase (its garbage path) is dropped at any confidence of a
//!   transcript that is no stop and sounds like none.
//! - If that is no command, and `[moonshine] again_at_speeds` names speeds:
//!   the utterance again at each speed (slower and lower, faster and
//!   higher: another talker's tempo and vocal tract), each copy through
//!   the rule above; Moonshine's stop in any copy is the stop, else if
//!   every copy is the same command, it stands. One copy's direction alone
//!   was measured to let too much through; both agreeing gained directions
//!   in the accented voices, and a stop from one copy's transcript caught
//!   3 of the 5 stops the pair missed on dev for one false stop more.
//!
//! Fitted on the corpus's development half (services/voice/README.md):
//! Moonshine alone misses directions in the synthetic voices ("ghost raid"
//! for "go straight") but rejects what is no command; PocketSphinx's grammar
//! hears the directions, and also hears stops and directions in sentences
//! Moonshine transcribes clearly ("turn on the lights", "go ahead and sit
//! down"). A veto by the transcript's length lost more directions than it
//! gained rejections; the veto by its confidence (0.8) lost 1 direction and
//! gained 4 rejections.

use super::moonshine::MoonshineDecoder;
use super::pocketsphinx::PocketsphinxDecoder;
use super::{DecodeError, Decoder, Heard, Utterance};
use crate::config::Veto;
use crate::vocab::{Command, Vocabulary};

pub struct PairedDecoder {
    moonshine: MoonshineDecoder,
    pocketsphinx: PocketsphinxDecoder,
    vocabulary: Vocabulary,
    veto: Option<Veto>,
    again_at_speeds: Vec<f64>,
}

impl PairedDecoder {
    pub fn new(
        moonshine: MoonshineDecoder,
        pocketsphinx: PocketsphinxDecoder,
        vocabulary: &Vocabulary,
        veto: Option<Veto>,
        again_at_speeds: Vec<f64>,
    ) -> Self {
        Self {
            moonshine,
            pocketsphinx,
            vocabulary: vocabulary.clone(),
            veto,
            again_at_speeds,
        }
    }

    /// Both decoders on one utterance, at once, and the rule.
    fn hear(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        let (transcript, grammar, sure) = self.hear_both(utterance)?;
        Ok(choose(&self.vocabulary, transcript, grammar, sure))
    }

    /// Both decoders' answers on one utterance, decoded at once, and
    /// whether Moonshine is sure of its transcript.
    #[allow(clippy::type_complexity)]
    fn hear_both(
        &mut self,
        utterance: &Utterance,
    ) -> Result<(Option<Heard>, Option<Heard>, Option<Sure>), DecodeError> {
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
        let transcript = transcript?;
        let sure = self.sure(&transcript, &grammar);
        Ok((transcript, grammar, sure))
    }

    /// The utterance at each of `again_at_speeds`, and what the copies
    /// agree on ([`agreed`]).
    fn hear_again(&mut self, samples: &[i16]) -> Result<Option<Heard>, DecodeError> {
        let speeds = self.again_at_speeds.clone();
        let mut copies = Vec::new();
        for &speed in &speeds {
            let (transcript, grammar, sure) =
                self.hear_both(&Utterance::Audio(at_speed(samples, speed)))?;
            if let Some(stop) = moonshines_stop(&self.vocabulary, &transcript, speed) {
                return Ok(Some(stop));
            }
            copies.push(choose(&self.vocabulary, transcript, grammar, sure));
        }
        Ok(agreed(&self.vocabulary, copies, &speeds))
    }

    /// Whether Moonshine is sure of a transcript that is no command, and if
    /// so whether it also sounds like no stop; or, at any confidence,
    /// whether it drops the grammar's stop amid garbage words.
    fn sure(&self, transcript: &Option<Heard>, grammar: &Option<Heard>) -> Option<Sure> {
        let v = self.veto.as_ref()?;
        let h = transcript.as_ref()?;
        let t = command(&self.vocabulary, transcript);
        // The phonetic reading only where a rule below asks for it.
        let unlike_stop = || {
            self.moonshine
                .stop_cost(&h.text)
                .is_some_and(|c| c >= v.stop_cost)
        };
        let stop_amid_garbage = v.stop_amid_words.is_some_and(|n| {
            command(&self.vocabulary, grammar) == Some(Command::Stop)
                && grammar
                    .as_ref()
                    .is_some_and(|g| self.vocabulary.words_outside(&g.text) >= n)
        });
        if stop_amid_garbage && t != Some(Command::Stop) && unlike_stop() {
            return Some(Sure::OfNoStop);
        }
        if h.confidence < v.confidence || t.is_some() {
            return None;
        }
        Some(Sure::OfNoCommand {
            unlike_stop: unlike_stop(),
        })
    }
}

/// What Moonshine's transcript says against the grammar's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sure {
    /// Moonshine is sure of a transcript that is no command ...
    OfNoCommand {
        /// ... and it sounds like no stop phrase either.
        unlike_stop: bool,
    },
    /// The grammar's stop lies amid garbage words, and the transcript is no
    /// stop and sounds like none.
    OfNoStop,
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
    sure: Option<Sure>,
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
            h.note_first(note.clone());
            h
        })
    };
    if t == Some(Command::Stop) {
        return with_note(transcript);
    }
    // The transcript in the grammar's place, and why.
    let instead = |transcript: Option<Heard>, why: &str| {
        with_note(transcript).map(|mut h| {
            h.note = h.note.map(|n| format!("{n}; {why}"));
            h
        })
    };
    let vetoed = |transcript| instead(transcript, "pocketsphinx vetoed: moonshine is sure");
    if g == Some(Command::Stop) {
        return match sure {
            Some(Sure::OfNoCommand { unlike_stop: true }) => vetoed(transcript),
            Some(Sure::OfNoStop) => {
                instead(transcript, "pocketsphinx's stop amid garbage words dropped")
            }
            _ => with_note(grammar),
        };
    }
    if t.is_some() {
        return with_note(transcript);
    }
    if g.is_some() && matches!(sure, Some(Sure::OfNoCommand { .. })) {
        return vetoed(transcript);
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
        let first = self.hear(utterance)?;
        if self.again_at_speeds.is_empty() || command(&self.vocabulary, &first).is_some() {
            return Ok(first);
        }
        let Utterance::Audio(samples) = utterance else {
            return Ok(first);
        };
        Ok(self.hear_again(samples)?.or(first))
    }

    fn prepare(&mut self) -> Result<(), DecodeError> {
        self.pocketsphinx.prepare()
    }
}

/// Moonshine's transcript of a copy at `speed`, if it is a stop: that stop
/// stands alone (the safety word; PocketSphinx's stops in the copies are
/// not taken alone: on dev they caught no stop Moonshine's did not and
/// made 9 false stops more).
pub fn moonshines_stop(
    vocabulary: &Vocabulary,
    transcript: &Option<Heard>,
    speed: f64,
) -> Option<Heard> {
    if command(vocabulary, transcript) != Some(Command::Stop) {
        return None;
    }
    let mut h = transcript.clone()?;
    h.note_first(format!("heard again at speed {speed}: moonshine's stop"));
    Some(h)
}

/// The copies' command, if there is a copy for every speed and every copy
/// is that one command (a stop too: then every copy heard a stop).
pub fn agreed(
    vocabulary: &Vocabulary,
    copies: Vec<Option<Heard>>,
    speeds: &[f64],
) -> Option<Heard> {
    if speeds.is_empty() || copies.len() != speeds.len() {
        return None;
    }
    let first = command(vocabulary, &copies[0])?;
    if copies.iter().any(|h| command(vocabulary, h) != Some(first)) {
        return None;
    }
    let mut h = copies.into_iter().next().flatten()?;
    h.note_first(format!(
        "heard again at speeds {speeds:?}: every copy {}",
        first.name()
    ));
    Some(h)
}

/// The utterance played at `speed` (tempo and pitch together): read as
/// if sampled at 16 kHz × speed, resampled to 16 kHz.
pub fn at_speed(samples: &[i16], speed: f64) -> Vec<i16> {
    const RATE: f64 = 16_000.0;
    let mut r = crate::audio::Resampler::new((RATE * speed).round() as u32, RATE as u32);
    let mut out = r.push(samples);
    // The filter's look-ahead: a little silence so the last sound comes out.
    out.extend(r.push(&[0; 64]));
    out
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
        pick_sure(t, g, None)
    }

    fn pick_sure(t: Option<Heard>, g: Option<Heard>, sure: Option<Sure>) -> Option<Command> {
        let v = Vocabulary::english();
        choose(&v, t, g, sure).and_then(|h| v.classify(&h.text).ok())
    }

    #[test]
    fn the_copies_stand_only_if_every_one_is_the_same_command() {
        let v = Vocabulary::english();
        let speeds = [0.92, 1.08];
        let got = |copies: Vec<Option<Heard>>| {
            agreed(&v, copies, &speeds).and_then(|h| v.classify(&h.text).ok())
        };
        assert_eq!(
            got(vec![heard("left"), heard("go left")]),
            Some(Command::Left)
        );
        assert_eq!(
            got(vec![heard("stop"), heard("stop it")]),
            Some(Command::Stop)
        );
        assert_eq!(got(vec![heard("left"), heard("right")]), None);
        assert_eq!(got(vec![heard("left"), heard("I left my keys")]), None);
        assert_eq!(got(vec![heard("left"), None]), None);
        // Fewer copies than speeds: no agreement.
        assert_eq!(got(vec![heard("hello")]), None);
        let h = agreed(&v, vec![heard("back"), heard("back")], &speeds).unwrap();
        assert!(h.note.unwrap().contains("every copy back"));
    }

    #[test]
    fn moonshines_stop_in_a_copy_stands_alone_and_nothing_else_does() {
        let v = Vocabulary::english();
        let h = moonshines_stop(&v, &heard("Okay, stop."), 0.92).unwrap();
        assert_eq!(v.classify(&h.text), Ok(Command::Stop));
        assert!(h.note.unwrap().contains("speed 0.92"));
        assert!(moonshines_stop(&v, &heard("Go left."), 0.92).is_none());
        assert!(moonshines_stop(&v, &heard("Where is it going?"), 1.08).is_none());
        assert!(moonshines_stop(&v, &None, 1.08).is_none());
        // A transcript the decoder itself rejected is no stop.
        let rejected = Some(Heard {
            rejected: Some("below its confidence".into()),
            ..heard("stop").unwrap()
        });
        assert!(moonshines_stop(&v, &rejected, 1.08).is_none());
    }

    #[test]
    fn a_copy_at_a_speed_is_longer_or_shorter_and_its_tone_moves() {
        // 0.5 s of 500 Hz at 16 kHz.
        let tone: Vec<i16> = (0..8000)
            .map(|i| {
                (8000.0 * (2.0 * std::f64::consts::PI * 500.0 * i as f64 / 16_000.0).sin()) as i16
            })
            .collect();
        let crossings = |s: &[i16]| s.windows(2).filter(|w| (w[0] < 0) != (w[1] < 0)).count();
        for speed in [0.92, 1.08] {
            let copy = at_speed(&tone, speed);
            let secs = copy.len() as f64 / 16_000.0;
            assert!((secs - 0.5 / speed).abs() < 0.01, "{speed}: {secs} s");
            // Its first 0.4 s (the end rings a little around zero).
            let hz = crossings(&copy[..6400]) as f64 / 2.0 / 0.4;
            assert!((hz - 500.0 * speed).abs() < 10.0, "{speed}: {hz} Hz");
        }
    }

    #[test]
    fn a_sure_transcript_vetoes_the_grammars_direction() {
        let sure = Some(Sure::OfNoCommand { unlike_stop: false });
        assert_eq!(
            pick_sure(heard("Turn on the lights."), heard("turn left"), sure),
            None
        );
        // Its own command is no veto.
        assert_eq!(
            pick_sure(heard("Go left."), heard("right"), sure),
            Some(Command::Left)
        );
    }

    #[test]
    fn a_stop_survives_a_sure_transcript_unless_it_sounds_like_no_stop() {
        let t = || heard("How much does it cost?");
        assert_eq!(
            pick_sure(
                t(),
                heard("stop"),
                Some(Sure::OfNoCommand { unlike_stop: false })
            ),
            Some(Command::Stop)
        );
        assert_eq!(
            pick_sure(
                t(),
                heard("stop"),
                Some(Sure::OfNoCommand { unlike_stop: true })
            ),
            None
        );
        assert_eq!(pick_sure(t(), heard("stop"), None), Some(Command::Stop));
    }

    #[test]
    fn a_grammar_stop_amid_garbage_falls_to_a_transcript_unlike_a_stop() {
        let garbage_stop = || heard("where very stop like stop very");
        let dropped = Some(Sure::OfNoStop);
        assert_eq!(
            pick_sure(heard("The weather is nice today."), garbage_stop(), dropped),
            None
        );
        // The transcript's own command stands in its place.
        assert_eq!(
            pick_sure(heard("Go left."), garbage_stop(), dropped),
            Some(Command::Left)
        );
        // Without the reading, the stop stands as before.
        assert_eq!(
            pick_sure(heard("The weather is nice today."), garbage_stop(), None),
            Some(Command::Stop)
        );
        let v = Vocabulary::english();
        assert_eq!(v.words_outside("where very stop like stop very"), 4);
        assert_eq!(v.words_outside("okay please stop it now"), 0);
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
