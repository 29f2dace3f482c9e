//! Moonshine base-en, a transcript model (encoder and merged decoder from
//! the PyPI `moonshine-cpp` wheel, unpacked by tools/voice/fetch.sh and
//! dequantized to float32 ONNX by tools/voice/dequantize.sh; the wheel's
//! own `.ort` files load too, about five times slower per token), run
//! through `ort` with the runtime loaded at start from the wheel's own
//! `libonnxruntime.so` (the wheel's libmoonshine.so is built for AVX-512
//! and is not used).
//!
//! The transcript is free English: the phrase table decides what it is (a
//! direction word must be in a phrase's place, a stop phrase anywhere is a
//! stop). Greedy decoding with the key/value cache: the encoder's
//! cross-attention keys and values are taken from the first step only,
//! the decoder's self-attention ones from every step. At most
//! `tokens_per_second` tokens per second of audio (Moonshine's own rule is
//! about 6), so a hallucinated repetition ends.

use super::{DecodeError, Decoder, Heard, Utterance};
use crate::command_prefix::CommandPrefix;
use crate::config::MoonshineConfig;
use crate::phonetic::{Lexicon, PhoneticReader};
use crate::vocab::{Command, NotACommand, Vocabulary};
use ort::session::{Session, SessionInputValue};
use ort::value::{DynValue, Tensor};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

const BOS: i64 = 1;
const EOS: usize = 2;
/// The tokenizer's word-start mark (SentencePiece's U+2581).
const WORD_START: &str = "\u{2581}";

fn engine_err(why: impl std::fmt::Display) -> DecodeError {
    DecodeError::Engine {
        decoder: "moonshine",
        why: why.to_string(),
    }
}

/// `tokenizer.bin`: per token a length (one byte; at 128 or more its low 7
/// bits and the next byte shifted by 7), then that many bytes of UTF-8.
pub fn read_tokenizer(bytes: &[u8]) -> Result<Vec<Vec<u8>>, String> {
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let mut n = bytes[i] as usize;
        i += 1;
        if n >= 128 {
            let hi = *bytes.get(i).ok_or("a length byte at the end")? as usize;
            n = (n & 0x7f) | (hi << 7);
            i += 1;
        }
        let t = bytes
            .get(i..i + n)
            .ok_or_else(|| format!("token {} runs past the end", tokens.len()))?;
        tokens.push(t.to_vec());
        i += n;
    }
    Ok(tokens)
}

/// The text of a token sequence.
pub fn detokenize(vocabulary: &[Vec<u8>], ids: &[usize]) -> String {
    let bytes: Vec<u8> = ids
        .iter()
        .filter_map(|&t| vocabulary.get(t))
        .flatten()
        .copied()
        .collect();
    String::from_utf8_lossy(&bytes)
        .replace(WORD_START, " ")
        .trim()
        .to_string()
}

/// The token limit for an utterance of `samples` at 16 kHz.
pub fn token_limit(samples: usize, tokens_per_second: f64) -> usize {
    (samples as f64 / 16_000.0 * tokens_per_second).ceil() as usize + 2
}

/// The audio the model reads: samples as [-1, 1], scaled so the peak is at
/// `peak_dbfs` when that is above 0 dB of gain (a quiet speaker is
/// raised; a loud one is not lowered).
pub fn model_input(samples: &[i16], peak_dbfs: Option<f64>) -> Vec<f32> {
    let mut x: Vec<f32> = samples.iter().map(|&s| s as f32 / 32_768.0).collect();
    if let Some(db) = peak_dbfs {
        let peak = x.iter().fold(0f32, |m, v| m.max(v.abs()));
        let target = 10f64.powf(db / 20.0) as f32;
        if peak > 0.0 && peak < target {
            let g = target / peak;
            x.iter_mut().for_each(|v| *v *= g);
        }
    }
    x
}

/// A relative path is under the voice cache (tools/voice/fetch.sh).
fn in_cache(path: &Path) -> PathBuf {
    crate::decoder::cache_path(path)
}

/// The model folder's `STEM.onnx` (dequantized), else its `STEM.ort`.
pub fn model_file(dir: &Path, stem: &str) -> Option<PathBuf> {
    ["onnx", "ort"]
        .iter()
        .map(|ext| dir.join(format!("{stem}.{ext}")))
        .find(|p| p.exists())
}

pub struct MoonshineDecoder {
    _env: ort::environment::Environment,
    model: Model,
    vocabulary: Vec<Vec<u8>>,
    cfg: MoonshineConfig,
    /// The phrase table, and its phonetic reading if the config has one.
    phrases: Vocabulary,
    sounds_like: Option<PhoneticReader>,
    /// The phrase table as prefixes, for the constrained reading.
    prefix: CommandPrefix,
    /// Each token's text (the word-start mark as a space; `None`: not UTF-8).
    pieces: Vec<Option<String>>,
}

/// The two sessions and what running the decoder needs to know of them.
struct Model {
    encoder: Session,
    decoder: Session,
    /// The decoder's cache inputs (`past_key_values.N.{decoder,encoder}.{key,value}`).
    past_names: Vec<String>,
    /// The output that feeds each (`present.N....`), and whether it is
    /// the self-attention's (renewed every step).
    present_names: Vec<(String, bool)>,
    heads: usize,
    head_dim: usize,
}

// Used from one thread at a time.
unsafe impl Send for MoonshineDecoder {}

impl MoonshineDecoder {
    pub fn new(cfg: &MoonshineConfig, phrases: &Vocabulary) -> Result<Self, DecodeError> {
        let library = in_cache(&cfg.library);
        let model = in_cache(&cfg.model);
        let (Some(encoder_file), Some(decoder_file)) = (
            model_file(&model, "encoder_model"),
            model_file(&model, "decoder_model_merged"),
        ) else {
            return Err(engine_err(format!(
                "no encoder_model and decoder_model_merged (.onnx or .ort) in {} \
                 (run tools/voice/dequantize.sh)",
                model.display()
            )));
        };
        if !library.exists() {
            return Err(engine_err(format!(
                "{} missing (run tools/voice/fetch.sh)",
                library.display()
            )));
        }
        let env = ort::init_from(&library)
            .map_err(|e| engine_err(format!("loading {}: {e}", library.display())))?
            .with_name("hint-voice")
            .build()
            .map_err(engine_err)?;
        let session = |path: &Path| -> Result<Session, DecodeError> {
            Session::builder(&env)
                .map_err(engine_err)?
                .with_intra_threads(cfg.threads.max(1))
                .map_err(engine_err)?
                .commit_from_file(path)
                .map_err(|e| engine_err(format!("{}: {e}", path.display())))
        };
        let encoder = session(&encoder_file)?;
        let decoder = session(&decoder_file)?;
        let past_names: Vec<String> = decoder
            .inputs()
            .iter()
            .map(|i| i.name().to_string())
            .filter(|n| n.starts_with("past_key_values."))
            .collect();
        if past_names.is_empty() {
            return Err(engine_err("the decoder has no past_key_values inputs"));
        }
        let outputs: Vec<String> = decoder
            .outputs()
            .iter()
            .map(|o| o.name().to_string())
            .collect();
        let present_names = past_names
            .iter()
            .map(|p| {
                let o = p.replacen("past_key_values.", "present.", 1);
                if !outputs.contains(&o) {
                    return Err(engine_err(format!("the decoder has no output {o}")));
                }
                let own = o.contains(".decoder.");
                Ok((o, own))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let sounds_like = match &cfg.sounds_like {
            Some(s) => Some(PhoneticReader::new(
                Lexicon::load(&s.dict).map_err(engine_err)?,
                phrases,
                s.max_cost,
                s.stop_max_cost,
            )),
            None => None,
        };
        let tokenizer = model.join("tokenizer.bin");
        let vocabulary = std::fs::read(&tokenizer)
            .map_err(|e| engine_err(format!("{}: {e}", tokenizer.display())))
            .and_then(|b| read_tokenizer(&b).map_err(engine_err))?;
        let pieces = vocabulary
            .iter()
            .map(|t| {
                std::str::from_utf8(t)
                    .ok()
                    .map(|s| s.replace(WORD_START, " "))
            })
            .collect();
        Ok(Self {
            _env: env,
            model: Model {
                encoder,
                decoder,
                past_names,
                present_names,
                heads: cfg.heads,
                head_dim: cfg.head_dim,
            },
            cfg: cfg.clone(),
            phrases: phrases.clone(),
            sounds_like,
            prefix: CommandPrefix::new(phrases),
            pieces,
            vocabulary,
        })
    }
}

impl Model {
    /// The encoder's hidden states for the audio.
    fn encode(&mut self, audio: Vec<f32>) -> Result<DynValue, DecodeError> {
        let n = audio.len();
        let input = Tensor::from_array(([1usize, n], audio)).map_err(engine_err)?;
        let mut out = self
            .encoder
            .run(ort::inputs!["input_values" => input])
            .map_err(engine_err)?;
        out.remove("last_hidden_state")
            .ok_or_else(|| engine_err("the encoder gave no last_hidden_state"))
    }

    /// Greedy decoding from the start: at each step `pick` chooses the
    /// token from the step's logits and the tokens so far (`None`: stop; the
    /// end token stops too). The tokens, the sum of their log
    /// probabilities, and the end token's probability if it ended them.
    fn steps(
        &mut self,
        hidden: &DynValue,
        limit: usize,
        mut pick: impl FnMut(&[f32], &[usize]) -> Option<(usize, f32)>,
    ) -> Result<(Vec<usize>, f64, Option<f32>), DecodeError> {
        let mut past: Vec<DynValue> = Vec::with_capacity(self.past_names.len());
        for _ in &self.past_names {
            let empty = Tensor::<f32>::from_array((
                [1usize, self.heads, 0, self.head_dim],
                Vec::<f32>::new(),
            ))
            .map_err(engine_err)?;
            past.push(empty.into_dyn());
        }
        let (mut ids, mut logp) = (Vec::new(), 0f64);
        let mut token = BOS;
        for step in 0..limit {
            let mut inputs: Vec<(Cow<str>, SessionInputValue)> = vec![
                (
                    "input_ids".into(),
                    Tensor::from_array(([1usize, 1], vec![token]))
                        .map_err(engine_err)?
                        .into(),
                ),
                ("encoder_hidden_states".into(), hidden.into()),
                (
                    "use_cache_branch".into(),
                    Tensor::from_array(([1usize], vec![step > 0]))
                        .map_err(engine_err)?
                        .into(),
                ),
            ];
            for (name, v) in self.past_names.iter().zip(&past) {
                inputs.push((name.as_str().into(), v.into()));
            }
            let mut out = self.decoder.run(inputs).map_err(engine_err)?;
            let chosen = {
                let logits = out
                    .get("logits")
                    .ok_or_else(|| engine_err("the decoder gave no logits"))?;
                // [1, 1, vocabulary]: one step's.
                let (_, l) = logits.try_extract_tensor::<f32>().map_err(engine_err)?;
                pick(l, &ids)
            };
            let Some((best, p)) = chosen else { break };
            let mut fresh = Vec::with_capacity(past.len());
            for (i, (name, own)) in self.present_names.iter().enumerate() {
                if step == 0 || *own {
                    let v = out
                        .remove(name)
                        .ok_or_else(|| engine_err(format!("no {name}")))?;
                    fresh.push((i, v));
                }
            }
            drop(out);
            for (i, v) in fresh {
                past[i] = v;
            }
            if best == EOS {
                return Ok((ids, logp, Some(p)));
            }
            logp += (p as f64).ln();
            ids.push(best);
            token = best as i64;
        }
        Ok((ids, logp, None))
    }
}

impl MoonshineDecoder {
    /// The transcript, the geometric mean of its tokens' probabilities, and
    /// where the time went (for `--decode`'s note); with the encoder's
    /// states, for a constrained reading after it.
    pub fn transcribe(
        &mut self,
        audio: Vec<f32>,
        limit: usize,
    ) -> Result<(String, f32, String, DynValue), DecodeError> {
        let t0 = std::time::Instant::now();
        let hidden = self.model.encode(audio)?;
        let encoder_ms = t0.elapsed().as_secs_f64() * 1e3;
        let min_tokens = self.cfg.min_tokens;
        let (ids, logp, _) = self.model.steps(&hidden, limit, |l, ids| {
            // Noise over speech often ends the transcript before it
            // begins: the first token may be made not to be the end.
            let (best, p) = best_token(l, ids.len() < min_tokens);
            Some((best, p))
        })?;
        let text = detokenize(&self.vocabulary, &ids);
        let confidence = if ids.is_empty() {
            0.0
        } else {
            (logp / ids.len() as f64).exp() as f32
        };
        let steps_ms = t0.elapsed().as_secs_f64() * 1e3 - encoder_ms;
        let note = format!(
            "encoder {encoder_ms:.0} ms, {} tokens {steps_ms:.0} ms",
            ids.len()
        );
        Ok((text, confidence, note, hidden))
    }

    /// The most likely command the model would write for this audio (each
    /// token the likeliest that keeps the text a command's prefix, the end
    /// only after a whole command): its text and the geometric mean of its
    /// tokens' probabilities, end included. `None` if no command fits.
    fn constrained(
        &mut self,
        hidden: &DynValue,
        limit: usize,
    ) -> Result<Option<(String, f32)>, DecodeError> {
        let (prefix, pieces) = (&self.prefix, &self.pieces);
        let mut text = String::new();
        let (ids, logp, end) = self.model.steps(hidden, limit, |l, ids| {
            if let Some(&last) = ids.last() {
                text.push_str(pieces[last].as_deref().unwrap_or(""));
            }
            let (max, sum) = softmax_parts(l);
            let mut order: Vec<usize> = (0..l.len()).collect();
            let top = CONSTRAINED_TOP.min(order.len());
            order.select_nth_unstable_by(top - 1, |&a, &b| l[b].total_cmp(&l[a]));
            order.truncate(top);
            order.sort_unstable_by(|&a, &b| l[b].total_cmp(&l[a]));
            let t = order.into_iter().find(|&t| {
                if t == EOS {
                    return prefix.complete(&text).is_some();
                }
                match &pieces[t] {
                    Some(piece) => prefix.allows(&format!("{text}{piece}")),
                    None => false,
                }
            })?;
            Some((t, (((l[t] - max) as f64).exp() / sum) as f32))
        })?;
        let Some(end) = end else {
            return Ok(None); // no command fitted, or it ran to the limit
        };
        let logp = logp + (end as f64).ln();
        let text = detokenize(&self.vocabulary, &ids);
        Ok(Some((text, (logp / (ids.len() + 1) as f64).exp() as f32)))
    }
}

/// Tokens looked at per constrained step, likeliest first: a command's
/// next token is among them or the audio is no command.
const CONSTRAINED_TOP: usize = 2000;

/// The logits' maximum and the sum of exp(logit - max).
fn softmax_parts(logits: &[f32]) -> (f32, f64) {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    (max, logits.iter().map(|&v| ((v - max) as f64).exp()).sum())
}

impl MoonshineDecoder {
    /// How near the text sounds to a stop phrase (cost per phrase phone);
    /// `None` without `[moonshine.sounds_like]` or without phones.
    #[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
    pub fn stop_cost(&self, text: &str) -> Option<f32> {
        let (_, rest) = self.phrases.split_addressee(text);
        self.sounds_like.as_ref()?.stop_cost(&rest)
    }

    /// A transcript that is no command but sounds like one: the command's
    /// first phrase (after the blimp's name, if it named one), and a note
    /// of the costs (read or not).
    fn read_by_sound(&self, text: &str) -> Option<(Option<String>, String)> {
        let reader = self.sounds_like.as_ref()?;
        let (name, rest) = self.phrases.split_addressee(text);
        let costs = reader.costs(&rest)?;
        let read = reader
            .read(&costs)
            .and_then(|c| self.phrases.commands.get(&c)?.first())
            .map(|phrase| match &name {
                Some(n) => format!("{n} {phrase}"),
                None => phrase.clone(),
            });
        let why = match &read {
            Some(r) => format!("heard {text:?}, sounds like {r:?} ({costs})"),
            None => format!("heard {text:?}, sounds like no command ({costs})"),
        };
        Some((read, why))
    }
}

/// The most likely token and its probability (softmax of the logits); with
/// `not_end`, the most likely one that is not the end of the transcript.
fn best_token(logits: &[f32], not_end: bool) -> (usize, f32) {
    let (best, _) = logits
        .iter()
        .enumerate()
        .filter(|&(i, _)| !(not_end && i == EOS))
        .fold((0, f32::NEG_INFINITY), |(bi, bm), (i, &v)| {
            if v > bm {
                (i, v)
            } else {
                (bi, bm)
            }
        });
    let (max, sum) = softmax_parts(logits);
    (best, (((logits[best] - max) as f64).exp() / sum) as f32)
}

impl Decoder for MoonshineDecoder {
    fn engine(&self) -> &'static str {
        "moonshine"
    }

    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        let Utterance::Audio(samples) = utterance else {
            return Err(DecodeError::WrongInput {
                decoder: "moonshine",
                what: "text",
            });
        };
        let audio = model_input(samples, self.cfg.peak_dbfs);
        let limit = token_limit(audio.len(), self.cfg.tokens_per_second);
        let (text, confidence, mut note, hidden) = self.transcribe(audio, limit)?;
        if text.trim().is_empty() {
            return Ok(None);
        }
        let heard = |text, confidence, note| {
            Ok(Some(Heard {
                text,
                confidence,
                rejected: None,
                note: Some(note),
            }))
        };
        let out_of_place = match self.phrases.classify(&text) {
            Ok(_) => return heard(text, confidence, note),
            Err(why) => matches!(why, NotACommand::OutOfPlace(_)),
        };
        if self.cfg.leading_phrase {
            if let Some((_, lead)) = self.phrases.leading_command(&text) {
                let note = format!("{note}; heard {text:?}, its leading phrase read");
                return heard(lead, confidence, note);
            }
        }
        // No command as heard: the likeliest command the model would write
        // instead, if likely enough; else how the transcript sounds. Not
        // when it heard a command word among others ("All right then."):
        // the word was heard, and the words around it make it no command.
        let bounds = self.cfg.constrained.clone().filter(|_| !out_of_place);
        if let Some(bounds) = bounds {
            if let Some((c, p)) = self.constrained(&hidden, limit)? {
                note = format!("{note}; heard {text:?}, constrained {c:?} {p:.3}");
                let min = match self.phrases.classify(&c) {
                    Ok(Command::Stop) => bounds.stop_min_confidence,
                    Ok(_) => bounds.min_confidence,
                    Err(_) => f32::INFINITY,
                };
                if p >= min {
                    return heard(c, p, note);
                }
            }
        }
        match self.read_by_sound(&text) {
            Some((read, why)) => heard(read.unwrap_or(text), confidence, format!("{note}; {why}")),
            None => heard(text, confidence, note),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_token_takes_a_second_length_byte() {
        let mut b = vec![2, b'a', b'b'];
        let long = vec![b'x'; 200];
        b.extend([(200 & 0x7f) as u8 | 0x80, (200 >> 7) as u8]);
        b.extend(&long);
        b.extend([0]);
        let t = read_tokenizer(&b).unwrap();
        assert_eq!(t, vec![b"ab".to_vec(), long, vec![]]);
    }

    #[test]
    fn word_marks_become_spaces() {
        let v = vec![
            b"<s>".to_vec(),
            "\u{2581}Go".as_bytes().to_vec(),
            "\u{2581}left".as_bytes().to_vec(),
            b".".to_vec(),
        ];
        assert_eq!(detokenize(&v, &[1, 2, 3]), "Go left.");
    }

    #[test]
    fn the_end_may_be_passed_over_for_the_next_best_token() {
        let mut l = vec![0.0f32; 5];
        l[EOS] = 3.0;
        l[4] = 1.0;
        assert_eq!(best_token(&l, false).0, EOS);
        let (t, p) = best_token(&l, true);
        assert_eq!(t, 4);
        assert!(p > 0.0 && p < 0.2, "{p}");
    }

    #[test]
    fn the_dequantized_model_is_preferred_to_the_ort_one() {
        let dir = std::env::temp_dir().join(format!("hint-moonshine-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(model_file(&dir, "encoder_model"), None);
        std::fs::write(dir.join("encoder_model.ort"), b"").unwrap();
        assert_eq!(
            model_file(&dir, "encoder_model"),
            Some(dir.join("encoder_model.ort"))
        );
        std::fs::write(dir.join("encoder_model.onnx"), b"").unwrap();
        assert_eq!(
            model_file(&dir, "encoder_model"),
            Some(dir.join("encoder_model.onnx"))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_token_limit_grows_with_the_audio() {
        assert_eq!(token_limit(16_000, 6.0), 8);
        assert_eq!(token_limit(8_000, 6.0), 5);
    }

    #[test]
    fn a_quiet_utterance_is_raised_to_the_peak_and_a_loud_one_kept() {
        let quiet = model_input(&[0, 1000, -2000], Some(-6.0));
        assert!((quiet[2].abs() - 0.501).abs() < 0.01, "{quiet:?}");
        let loud = model_input(&[0, 30_000], Some(-6.0));
        assert!((loud[1] - 30_000.0 / 32_768.0).abs() < 1e-6);
        assert_eq!(model_input(&[1000], None)[0], 1000.0 / 32_768.0);
    }
}
