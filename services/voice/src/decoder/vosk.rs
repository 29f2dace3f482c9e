//! Vosk (Kaldi) through the `vosk` crate, libvosk.so from the PyPI wheel
//! (tools/voice/fetch.sh; build.rs links it with an rpath).
//!
//! The grammar recognizer knows only the command phrases, the fillers and
//! the model's garbage word (`[unk]` in most models, `<UNK>` in the Korean
//! one): out-of-grammar speech comes out as it, an unknown word to the
//! phrase table, which drops the transcript. The confidence is the lowest word confidence.
//! `free-vocabulary` rejection also decodes with the model's full graph and
//! wants the same command word.

use super::{DecodeError, Decoder, Heard, Utterance};
use crate::audio::DECODER_RATE;
use crate::config::{Rejection, VoskConfig};
use crate::vocab::Vocabulary;
use vosk::{CompleteResult, Model, Recognizer};

fn engine_err(why: impl Into<String>) -> DecodeError {
    DecodeError::Engine {
        decoder: "vosk",
        why: why.into(),
    }
}

pub struct VoskDecoder {
    // The recognizers borrow nothing from the model at the Rust level, but
    // libvosk reference-counts it: keep it alive as long as they are.
    _model: Model,
    grammar: Recognizer,
    free: Option<Recognizer>,
    vocabulary: Vocabulary,
}

// Used from one thread at a time.
unsafe impl Send for VoskDecoder {}

fn text_and_confidence(r: CompleteResult) -> (String, f32) {
    match r.single() {
        Some(s) => {
            let conf = s.result.iter().map(|w| w.conf).fold(1.0f32, f32::min);
            (
                s.text.to_string(),
                if s.result.is_empty() { 0.0 } else { conf },
            )
        }
        None => (String::new(), 0.0),
    }
}

/// The model's garbage word: the config's, else the first spelling the
/// model knows. A word the model does not know would be dropped from the
/// grammar with only Vosk's own warning, leaving no path for speech that is
/// no command: refused instead.
fn garbage_word(model: &mut Model, configured: Option<&str>) -> Result<String, DecodeError> {
    let candidates: &[&str] = match configured {
        Some(w) => &[w],
        None => &["[unk]", "<UNK>", "<unk>"],
    };
    candidates
        .iter()
        .find(|w| model.find_word(w).is_some())
        .map(|w| w.to_string())
        .ok_or_else(|| {
            engine_err(format!(
                "the model knows none of {candidates:?} (vosk.garbage_word)"
            ))
        })
}

impl VoskDecoder {
    pub fn new(cfg: &VoskConfig, vocabulary: &Vocabulary) -> Result<Self, DecodeError> {
        let path = cfg
            .model
            .as_deref()
            .map(super::cache_path)
            .ok_or_else(|| engine_err("no [vosk] model folder in the config"))?;
        if !path.join("am").exists() {
            return Err(engine_err(format!(
                "{} is no Vosk model (run tools/voice/fetch.sh)",
                path.display()
            )));
        }
        vosk::set_log_level(vosk::LogLevel::Error);
        let mut model = Model::new(path.to_string_lossy())
            .ok_or_else(|| engine_err(format!("loading {}", path.display())))?;
        let mut phrases = vocabulary.phrases();
        phrases.extend(
            vocabulary
                .fillers
                .iter()
                .map(|f| crate::vocab::normalise(f)),
        );
        // Vosk drops a word it does not know from the grammar with only its
        // own warning: say which phrase loses it.
        for phrase in &phrases {
            for word in phrase.split_whitespace() {
                if model.find_word(word).is_none() {
                    tracing::warn!(
                        word,
                        phrase = phrase.as_str(),
                        "not in the Vosk model: the grammar leaves it out"
                    );
                }
            }
        }
        let garbage = garbage_word(&mut model, cfg.garbage_word.as_deref())?;
        phrases.extend(std::iter::repeat_n(garbage, cfg.garbage_weight as usize));
        let mut grammar = Recognizer::new_with_grammar(&model, DECODER_RATE as f32, &phrases)
            .ok_or_else(|| engine_err("making the grammar recognizer"))?;
        grammar.set_words(true);
        let free = match cfg.rejection {
            Rejection::FreeVocabulary => {
                let mut r = Recognizer::new(&model, DECODER_RATE as f32)
                    .ok_or_else(|| engine_err("making the free recognizer"))?;
                r.set_words(true);
                Some(r)
            }
            _ => None,
        };
        Ok(Self {
            _model: model,
            grammar,
            free,
            vocabulary: vocabulary.clone(),
        })
    }
}

impl Decoder for VoskDecoder {
    fn engine(&self) -> &'static str {
        "vosk"
    }

    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        let Utterance::Audio(samples) = utterance else {
            return Err(DecodeError::WrongInput {
                decoder: "vosk",
                what: "text",
            });
        };
        self.grammar
            .accept_waveform(samples)
            .map_err(|e| engine_err(e.to_string()))?;
        // final_result also resets the recognizer: the next utterance starts fresh.
        let (text, confidence) = text_and_confidence(self.grammar.final_result());
        if text.trim().is_empty() {
            return Ok(None);
        }
        let (rejected, note) = match self.free.as_mut() {
            Some(free) => {
                free.accept_waveform(samples)
                    .map_err(|e| engine_err(e.to_string()))?;
                let (free_text, _) = text_and_confidence(free.final_result());
                (
                    super::free_vocabulary_disagrees(&self.vocabulary, &text, &free_text),
                    Some(format!("free vocabulary: {free_text:?}")),
                )
            }
            None => (None, None),
        };
        Ok(Some(Heard {
            text,
            confidence,
            rejected,
            note,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Korean model (tools/voice/fetch.sh) spells its garbage word
    /// `<UNK>`: a grammar with `[unk]` had no path for other speech.
    #[test]
    fn the_garbage_word_is_the_models_own_spelling() {
        let path = super::super::cache_path(std::path::Path::new("models/vosk-model-ko"));
        vosk::set_log_level(vosk::LogLevel::Error);
        let mut model = Model::new(path.to_string_lossy()).expect("the Korean Vosk model");
        assert_eq!(garbage_word(&mut model, None).unwrap(), "<UNK>");
        assert_eq!(garbage_word(&mut model, Some("<UNK>")).unwrap(), "<UNK>");
        let e = garbage_word(&mut model, Some("[unk]"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("vosk.garbage_word"), "{e}");
    }
}
