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

#[derive(Debug, Error)]
pub enum DecodeError {
    #[error("{decoder} cannot decode {what}")]
    WrongInput {
        decoder: &'static str,
        what: &'static str,
    },
    #[error("{decoder}: {why}")]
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
/// transcript must contain the grammar's command word and be short (a
/// command, not a sentence that happens to hold "right"). `Some(why)` rejects.
#[allow(dead_code)]
pub(crate) fn free_vocabulary_disagrees(
    vocabulary: &crate::vocab::Vocabulary,
    grammar_text: &str,
    free_text: &str,
) -> Option<String> {
    use crate::vocab::normalise;
    let Ok(command) = vocabulary.classify(grammar_text) else {
        return None; // the classifier drops it anyway
    };
    let free = normalise(free_text);
    let words: Vec<&str> = free
        .split_whitespace()
        .filter(|w| !w.starts_with('[') && !w.starts_with('<'))
        .collect();
    let hears = words.iter().any(|w| vocabulary.classify(w) == Ok(command));
    if !hears {
        return Some(format!(
            "free vocabulary heard {free_text:?}, not {}",
            command.name()
        ));
    }
    if words.len() > 3 {
        return Some(format!("free vocabulary heard a sentence: {free_text:?}"));
    }
    None
}
