//! Decoders behind one trait: an utterance in, what was heard (text and a
//! confidence) out. Each real engine is its own cargo feature, so a build
//! without its C library still works; [`typed`] is the fake, for an
//! operator at a keyboard and for tests.

#[cfg(feature = "pocketsphinx")]
pub mod garbage;
#[cfg(feature = "moonshine")]
pub mod moonshine;
#[cfg(all(feature = "moonshine", feature = "pocketsphinx"))]
pub mod paired;
#[cfg(feature = "pocketsphinx")]
pub mod pocketsphinx;
#[cfg(test)]
pub mod testing;
pub mod typed;
#[cfg(feature = "vosk")]
pub mod vosk;

use thiserror::Error;

/// What one utterance is: 16 kHz mono audio, or a typed line.
#[derive(Debug, Clone)]
pub enum Utterance {
    #[allow(dead_code)] // read by the audio engines (features)
    Audio(Vec<i16>),
    Text(String),
}

/// What the decoder heard.
#[derive(Debug, Clone, PartialEq)]
pub struct Heard {
    pub text: String,
    /// In [0, 1]; compared with the config's `min_confidence`.
    pub confidence: f32,
    /// Why the decoder itself rejects it (out-of-grammar check), if it does.
    pub rejected: Option<String>,
    /// What the rejection measured, for logs and `--decode`.
    pub note: Option<String>,
}

impl Heard {
    /// `said` before the note it has ("said; note"), or as its note.
    #[cfg_attr(
        not(all(feature = "moonshine", feature = "pocketsphinx")),
        allow(dead_code)
    )]
    pub fn note_first(&mut self, said: String) {
        self.note = Some(match self.note.take() {
            Some(n) => format!("{said}; {n}"),
            None => said,
        });
    }
}

#[derive(Debug, Error)]
pub enum DecodeError {
    #[error("{decoder} cannot decode {what}")]
    WrongInput {
        decoder: &'static str,
        what: &'static str,
    },
    #[error("{decoder}: {why}")]
    #[cfg_attr(
        not(any(feature = "pocketsphinx", feature = "vosk", feature = "moonshine")),
        allow(dead_code)
    )]
    Engine { decoder: &'static str, why: String },
}

pub trait Decoder {
    /// The engine ("typed", "pocketsphinx", "vosk", "moonshine").
    fn engine(&self) -> &'static str;
    /// `Ok(None)`: nothing heard (an empty hypothesis).
    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError>;
    /// Called once the utterance's hint is out: slow per-utterance set-up
    /// (PocketSphinx's fresh decoder) goes here, off the latency path.
    fn prepare(&mut self) -> Result<(), DecodeError> {
        Ok(())
    }
}

/// The decoder the config names; an engine this build lacks is an error
/// that says which feature to build with.
pub fn open(cfg: &crate::config::VoiceConfig) -> anyhow::Result<Box<dyn Decoder>> {
    use crate::config::Engine;
    match cfg.engine {
        Engine::Typed => Ok(Box::new(typed::TypedDecoder)),
        #[cfg(feature = "pocketsphinx")]
        Engine::Pocketsphinx => Ok(Box::new(pocketsphinx::PocketsphinxDecoder::new(
            &cfg.pocketsphinx,
            &cfg.vocabulary,
        )?)),
        #[cfg(feature = "vosk")]
        Engine::Vosk => Ok(Box::new(vosk::VoskDecoder::new(
            &cfg.vosk,
            &cfg.vocabulary,
        )?)),
        #[cfg(feature = "moonshine")]
        Engine::Moonshine => {
            use crate::config::Beside;
            let transcript = moonshine::MoonshineDecoder::new(&cfg.moonshine, &cfg.vocabulary)?;
            match cfg.moonshine.beside {
                Beside::None => Ok(Box::new(transcript)),
                #[cfg(feature = "pocketsphinx")]
                Beside::Pocketsphinx => Ok(Box::new(paired::PairedDecoder::new(
                    transcript,
                    pocketsphinx::PocketsphinxDecoder::new(&cfg.pocketsphinx, &cfg.vocabulary)?,
                    &cfg.vocabulary,
                    cfg.moonshine.veto.clone(),
                    cfg.moonshine.again_at_speeds.clone(),
                ))),
                #[cfg(not(feature = "pocketsphinx"))]
                Beside::Pocketsphinx => anyhow::bail!(
                    "moonshine.beside = \"pocketsphinx\" needs a build with `--features pocketsphinx`"
                ),
            }
        }
        #[allow(unreachable_patterns)]
        other => anyhow::bail!(
            "engine {other:?} is not in this build: build hint-voice with `--features {}`",
            format!("{other:?}").to_lowercase()
        ),
    }
}

/// A relative model or library path is under the voice cache
/// (tools/voice/fetch.sh): `$HINT_VOICE_CACHE`, else ~/.cache/hint-voice,
/// else /var/cache/hint-voice.
#[allow(dead_code)] // used by the engines with models (features)
pub fn cache_path(path: &std::path::Path) -> std::path::PathBuf {
    use std::path::PathBuf;
    if path.is_absolute() {
        return path.into();
    }
    let cache = std::env::var_os("HINT_VOICE_CACHE")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/hint-voice")))
        .unwrap_or_else(|| PathBuf::from("/var/cache/hint-voice"));
    cache.join(path)
}

/// The out-of-grammar check shared by the engines: the free-vocabulary
/// transcript, read by the same phrase table (as a whole, or as a command
/// leading other words: "go left to the door"), must be the grammar's
/// command. A sentence that holds "right" out of a command's place is then
/// none by the table's own rules, not by its length. A stop from the grammar
/// stands whatever the free transcript says: the safety word is never
/// dropped for a disagreement. `Some(why)` rejects.
#[allow(dead_code)]
pub(crate) fn free_vocabulary_disagrees(
    vocabulary: &crate::vocab::Vocabulary,
    grammar_text: &str,
    free_text: &str,
) -> Option<String> {
    use crate::vocab::{normalise, Command};
    let Ok(command) = vocabulary.classify(grammar_text) else {
        return None; // the classifier drops it anyway
    };
    if command == Command::Stop {
        return None;
    }
    // The engines' own tokens for noise and unknown words ([noise], <UNK>).
    let free = normalise(
        &free_text
            .split_whitespace()
            .filter(|w| !w.starts_with('[') && !w.starts_with('<'))
            .collect::<Vec<_>>()
            .join(" "),
    );
    let heard = vocabulary
        .classify(&free)
        .ok()
        .or_else(|| vocabulary.leading_command(&free).map(|(c, _)| c));
    match heard {
        Some(c) if c == command => None,
        Some(c) => Some(format!(
            "free vocabulary heard {free_text:?}: {}, not {}",
            c.name(),
            command.name()
        )),
        None => Some(format!(
            "free vocabulary heard {free_text:?}: no command, not {}",
            command.name()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::free_vocabulary_disagrees;
    use crate::vocab::Vocabulary;

    #[test]
    fn the_free_transcript_must_read_as_the_grammars_command() {
        let v = Vocabulary::english();
        // The same command, as a whole or leading other words, of any length.
        assert_eq!(
            free_vocabulary_disagrees(&v, "left", "go to the left please"),
            None
        );
        assert_eq!(
            free_vocabulary_disagrees(&v, "go left", "go left to the door over there"),
            None
        );
        assert_eq!(
            free_vocabulary_disagrees(&v, "right", "[noise] right <unk>"),
            None
        );
        // Another command, a command word out of place, or no command.
        assert!(free_vocabulary_disagrees(&v, "left", "go right").is_some());
        assert!(free_vocabulary_disagrees(&v, "right", "all right then").is_some());
        assert!(free_vocabulary_disagrees(&v, "left", "i left my keys").is_some());
        assert!(free_vocabulary_disagrees(&v, "left", "hello robot").is_some());
        // The safety word stands whatever the free transcript says.
        assert_eq!(free_vocabulary_disagrees(&v, "stop", "hello robot"), None);
        // Not a command in the grammar: nothing to check.
        assert_eq!(free_vocabulary_disagrees(&v, "hello", "hello"), None);
    }
}
