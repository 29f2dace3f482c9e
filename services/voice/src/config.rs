//! The voice config (`deploy/lab/voice-*.toml`): which engine, its model,
//! the vocabulary, the end-pointer and the confidence threshold.

use crate::endpoint::EndpointConfig;
use crate::vocab::Vocabulary;
use serde::Deserialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    Typed,
    Pocketsphinx,
    Vosk,
    Moonshine,
}

/// Where the audio comes from when the command line names no input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputKind {
    /// Lines of text on stdin.
    Typed,
    /// The default microphone (a build with `--features mic`).
    Mic,
    /// Raw mono s16le on stdin at `raw_rate_hz`.
    Stdin,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoiceConfig {
    pub engine: Engine,
    /// The input when no --typed/--wav/--raw-rate/--mic is given.
    #[serde(default)]
    pub input: Option<InputKind>,
    #[serde(default = "default_raw_rate")]
    pub raw_rate_hz: u32,
    /// The label on every hint and transcript ("pocketsphinx-en"); default
    /// `<engine>-<language>`.
    #[serde(default)]
    pub decoder_id: Option<String>,
    /// Directions below this confidence are logged and dropped.
    #[serde(default = "default_min_confidence")]
    pub min_confidence: f32,
    /// A stop below this confidence is logged and dropped (the safety
    /// word: a false stop is preferred to a missed one).
    #[serde(default)]
    pub stop_min_confidence: f32,
    #[serde(default)]
    pub endpoint: EndpointConfig,
    #[serde(default = "Vocabulary::english")]
    pub vocabulary: Vocabulary,
    // Read only by the engines this build has.
    #[allow(dead_code)]
    #[serde(default)]
    pub pocketsphinx: PocketsphinxConfig,
    #[allow(dead_code)]
    #[serde(default)]
    pub vosk: VoskConfig,
    #[allow(dead_code)]
    #[serde(default)]
    pub moonshine: MoonshineConfig,
}

fn default_raw_rate() -> u32 {
    16_000
}

fn default_min_confidence() -> f32 {
    0.5
}

impl VoiceConfig {
    /// The confidences a command needs.
    pub fn acceptance(&self) -> crate::acceptance::Acceptance {
        crate::acceptance::Acceptance {
            min_confidence: self.min_confidence,
            stop_min_confidence: self.stop_min_confidence,
        }
    }

    pub fn typed() -> Self {
        Self {
            engine: Engine::Typed,
            input: None,
            raw_rate_hz: default_raw_rate(),
            decoder_id: None,
            min_confidence: default_min_confidence(),
            stop_min_confidence: 0.0,
            endpoint: EndpointConfig::default(),
            vocabulary: Vocabulary::english(),
            pocketsphinx: PocketsphinxConfig::default(),
            vosk: VoskConfig::default(),
            moonshine: MoonshineConfig::default(),
        }
    }

    pub fn decoder_id(&self) -> String {
        self.decoder_id.clone().unwrap_or_else(|| {
            let engine = match self.engine {
                Engine::Typed => "typed",
                Engine::Pocketsphinx => "pocketsphinx",
                Engine::Vosk => "vosk",
                Engine::Moonshine => "moonshine",
            };
            format!("{engine}-{}", self.vocabulary.language)
        })
    }

    pub fn validate(&self) -> Result<(), String> {
        if self.vosk.garbage_weight > 1000 {
            return Err(format!(
                "vosk.garbage_weight {} is over 1000 (each is a grammar entry)",
                self.vosk.garbage_weight
            ));
        }
        if let Some(w) = &self.vosk.garbage_word {
            if w.is_empty() || w.contains(char::is_whitespace) {
                return Err(format!("vosk.garbage_word {w:?} is not one word"));
            }
        }
        if !(0.0..1.0).contains(&self.pocketsphinx.garbage_prior) {
            return Err(format!(
                "pocketsphinx.garbage_prior {} is not in [0, 1)",
                self.pocketsphinx.garbage_prior
            ));
        }
        let share = self.pocketsphinx.stop_share;
        if !(share > 0.0 && share < 1.0) {
            return Err(format!("pocketsphinx.stop_share {share} is not in (0, 1)"));
        }
        for (name, v) in [
            ("min_confidence", self.min_confidence),
            ("stop_min_confidence", self.stop_min_confidence),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{name} {v} is not in [0, 1]"));
            }
        }
        for &speed in &self.moonshine.again_at_speeds {
            if !(0.5..=2.0).contains(&speed) || speed == 1.0 {
                return Err(format!(
                    "moonshine.again_at_speeds: {speed} is not a speed in [0.5, 2] other than 1"
                ));
            }
        }
        if let Some(s) = &self.moonshine.sounds_like {
            for (name, v) in [("max_cost", s.max_cost), ("stop_max_cost", s.stop_max_cost)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!(
                        "moonshine.sounds_like.{name} {v} is not a cost (finite, 0 or more)"
                    ));
                }
            }
        }
        if let Some(c) = &self.moonshine.constrained {
            for (name, v) in [
                ("min_confidence", c.min_confidence),
                ("stop_min_confidence", c.stop_min_confidence),
            ] {
                if !(0.0..=1.0).contains(&v) {
                    return Err(format!("moonshine.constrained.{name} {v} is not in [0, 1]"));
                }
            }
        }
        if let Some(v) = &self.moonshine.veto {
            if !(0.0..=1.0).contains(&v.confidence) {
                return Err(format!(
                    "moonshine.veto.confidence {} is not in [0, 1]",
                    v.confidence
                ));
            }
            if v.stop_amid_words == Some(0) {
                return Err(
                    "moonshine.veto.stop_amid_words 0 would drop every stop: 1 or more, or unset"
                        .into(),
                );
            }
            if !(v.stop_cost.is_finite() && v.stop_cost >= 0.0) {
                return Err(format!(
                    "moonshine.veto.stop_cost {} is not a cost (finite, 0 or more)",
                    v.stop_cost
                ));
            }
        }
        self.vocabulary.validate()
    }
}

/// No file: typed, English.
impl Default for VoiceConfig {
    fn default() -> Self {
        Self::typed()
    }
}

impl hint_service::ServiceConfig for VoiceConfig {
    fn validate(&self) -> anyhow::Result<()> {
        VoiceConfig::validate(self).map_err(anyhow::Error::msg)
    }
}

/// Out-of-grammar rejection: how the grammar's answer is checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rejection {
    /// Trust the grammar (the engines force any speech onto a command).
    None,
    /// Decode again with the free vocabulary (PocketSphinx's n-gram model,
    /// Vosk's full graph); the two must agree on the command.
    FreeVocabulary,
    /// PocketSphinx: a garbage path beside the phrases in the grammar
    /// (ordinary English words, `decoder/garbage.rs`); what it wins is not
    /// a command.
    Garbage,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PocketsphinxConfig {
    /// Acoustic model folder (pocketsphinx-en-us).
    pub hmm: PathBuf,
    pub dict: PathBuf,
    /// The en-us n-gram model: the garbage path's words come from it, and
    /// [`Rejection::FreeVocabulary`] decodes with it.
    pub lm: PathBuf,
    pub rejection: Rejection,
    /// [`Rejection::Garbage`]: how many of `lm`'s most frequent words the
    /// garbage path holds (less those that sound like a command word).
    pub garbage_words: usize,
    /// [`Rejection::Garbage`]: the probability of the garbage path against
    /// the phrases' (fitted on the corpus's development half).
    pub garbage_prior: f64,
    /// [`Rejection::Garbage`]: the stop phrases' share of each step's
    /// phrase mass, the rest split evenly among the other phrases and the
    /// fillers (the safety word: a false stop is better than a missed one).
    /// A share, not a weight per phrase, so phrases added to the vocabulary
    /// (goal names, more ways to say a direction) leave the stop its place.
    pub stop_share: f64,
    /// Words of the transcript quieter than the loudest by more than this
    /// (dB) are dropped before the phrase table sees it: background speech
    /// and noise decoded as words. 0: keep every word; above 0 the
    /// decoder's own silence removal is off (`-remove_silence no`).
    pub quiet_word_db: f64,
    /// A high-pass filter's corner (Hz) before decoding: a fan's hum and
    /// rumble out. 0: none.
    pub highpass_hz: f64,
    /// More decoder options, e.g. `{ "-wip" = "1e-4" }`.
    pub args: std::collections::BTreeMap<String, String>,
}

impl Default for PocketsphinxConfig {
    fn default() -> Self {
        let m = PathBuf::from("/usr/share/pocketsphinx/model/en-us");
        Self {
            hmm: m.join("en-us"),
            dict: m.join("cmudict-en-us.dict"),
            lm: m.join("en-us.lm.bin"),
            rejection: Rejection::Garbage,
            garbage_words: 300,
            garbage_prior: 3e-3,
            stop_share: 0.52,
            quiet_word_db: 10.0,
            highpass_hz: 250.0,
            args: Default::default(),
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VoskConfig {
    /// The model folder (has am/, graph/, conf/).
    pub model: Option<PathBuf>,
    /// `none` by default: the grammar and its garbage word (measured better
    /// than `free-vocabulary` on the corpus's dev half: services/voice/README.md).
    pub rejection: Rejection,
    /// The model's word for speech outside the grammar. None: the first of
    /// `[unk]`, `<UNK>`, `<unk>` the model knows (models spell it
    /// differently, and Vosk drops a grammar word it does not know with a
    /// warning only).
    pub garbage_word: Option<String>,
    /// How many times the garbage word enters the grammar. Vosk makes a
    /// bigram model of the grammar's phrases, so this is the garbage word's
    /// count beside each phrase's one: its prior.
    pub garbage_weight: u32,
}

impl Default for VoskConfig {
    fn default() -> Self {
        Self {
            model: None,
            rejection: Rejection::None,
            garbage_word: None,
            garbage_weight: 1,
        }
    }
}

/// What decodes beside Moonshine's transcript.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Beside {
    None,
    /// PocketSphinx with the config's `[pocketsphinx]` table.
    Pocketsphinx,
}

/// Moonshine: a transcript model run by ONNX Runtime; the phrase table
/// reads its transcript.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MoonshineConfig {
    /// The folder with encoder_model and decoder_model_merged (`.onnx`,
    /// dequantized by tools/voice/dequantize.sh, else the wheel's `.ort`)
    /// and tokenizer.bin (relative: under the voice cache).
    pub model: PathBuf,
    /// ONNX Runtime's shared library, loaded at start (relative: under the
    /// voice cache).
    pub library: PathBuf,
    /// ONNX Runtime's intra-op threads per session.
    pub threads: usize,
    /// At most this many tokens per second of audio (and 2 more).
    pub tokens_per_second: f64,
    /// The first this many tokens may not end the transcript (noise over
    /// speech often ends it at once). 0: greedy throughout.
    pub min_tokens: usize,
    /// A quieter utterance is raised so its peak is here (dBFS); none: as it is.
    pub peak_dbfs: Option<f64>,
    /// A second decoder beside the transcript (`decoder/paired.rs`): its
    /// stop is a stop, its command stands when the transcript is none.
    pub beside: Beside,
    /// The decoder's attention heads and their size (base: 8 × 52).
    pub heads: usize,
    pub head_dim: usize,
    /// Reading a transcript that is no command by how it sounds
    /// (`src/phonetic.rs`); without the table, by its words only.
    pub sounds_like: Option<SoundsLike>,
    /// Reading a transcript that is no command as the likeliest command the
    /// model would write for the audio (`decoder/moonshine.rs`); without
    /// the table, never.
    pub constrained: Option<Constrained>,
    /// With `beside`: when the transcript's own answer overrules the other
    /// decoder's (`decoder/paired.rs`); without the table, never.
    pub veto: Option<Veto>,
    /// A transcript that is a command's carrier phrase and then words of no
    /// command ("Go forward ten meters.") is that command
    /// (`Vocabulary::leading_command`).
    pub leading_phrase: bool,
    /// With `beside`: an utterance the pair hears as no command is decoded
    /// again at each of these speeds (tempo and pitch together, as sox's
    /// `speed`); if every copy is the same command, that command stands
    /// (`decoder/paired.rs`). Empty: never.
    pub again_at_speeds: Vec<f64>,
}

/// The constrained reading (`decoder/moonshine.rs`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constrained {
    /// The command stands if the geometric mean of its tokens'
    /// probabilities (the end included) is at least this.
    pub min_confidence: f32,
    /// A stop stands from this (the safety word: lower).
    pub stop_min_confidence: f32,
}

/// The pair's veto (`decoder/paired.rs`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Veto {
    /// A transcript that is no command, at least this confident (the
    /// geometric mean of its token probabilities), drops the other
    /// decoder's direction.
    pub confidence: f32,
    /// ... and its stop too, if the transcript's phonetic stop cost is at
    /// least this (`[moonshine.sounds_like]`).
    pub stop_cost: f32,
    /// The other decoder's stop amid at least this many words of no phrase
    /// (its garbage path: "where very stop like stop very") is dropped, at
    /// any confidence of the transcript, when the transcript is no stop and
    /// sounds like none (`stop_cost`). Unset: such a stop stands.
    #[serde(default)]
    pub stop_amid_words: Option<usize>,
}

/// The phonetic reading of a transcript (`src/phonetic.rs`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SoundsLike {
    /// A CMUdict pronouncing dictionary (Debian's pocketsphinx-en-us ships one).
    #[cfg_attr(not(feature = "moonshine"), allow(dead_code))]
    pub dict: PathBuf,
    /// A direction is read under this alignment cost per heard phone
    /// (0: a phone-for-phone match; a phone wrong costs 1, half within a kind).
    pub max_cost: f32,
    /// A stop phrase is spotted anywhere under this cost per phone of the phrase.
    pub stop_max_cost: f32,
}

impl Default for MoonshineConfig {
    fn default() -> Self {
        let dir = PathBuf::from("moonshine-cpp-0.1.4");
        Self {
            model: dir.join("base-en-float"),
            library: dir.join("libonnxruntime.so.1.22.1"),
            threads: 1,
            tokens_per_second: 6.0,
            min_tokens: 0,
            peak_dbfs: None,
            beside: Beside::None,
            heads: 8,
            head_dim: 52,
            sounds_like: None,
            constrained: None,
            veto: None,
            leading_phrase: true,
            again_at_speeds: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_voice_config_in_deploy_parses() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/lab");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with("voice") && name.ends_with(".toml") {
                let c: VoiceConfig = hint_runtime::load_toml(&p).unwrap();
                c.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
                n += 1;
            }
        }
        assert!(n >= 3, "voice configs found: {n}");
    }

    #[test]
    fn a_misspelt_key_is_named() {
        let e = hint_runtime::parse_toml::<VoiceConfig>("engine = \"typed\"\nmin_confidense = 0.3")
            .unwrap_err();
        assert!(e.contains("min_confidense"), "{e}");
    }

    #[test]
    fn a_reading_bound_out_of_range_is_named() {
        for (table, key) in [
            (
                "[moonshine.veto]\nconfidence = 1.5\nstop_cost = 0.3",
                "veto.confidence",
            ),
            (
                "[moonshine.veto]\nconfidence = 0.8\nstop_cost = 0.3\nstop_amid_words = 0",
                "veto.stop_amid_words",
            ),
            (
                "[moonshine.constrained]\nmin_confidence = 0.1\nstop_min_confidence = -1",
                "constrained.stop_min_confidence",
            ),
            (
                "[moonshine.sounds_like]\ndict = \"d\"\nmax_cost = nan\nstop_max_cost = 0.1",
                "sounds_like.max_cost",
            ),
        ] {
            let c: VoiceConfig =
                hint_runtime::parse_toml(&format!("engine = \"moonshine\"\n{table}")).unwrap();
            let e = c.validate().unwrap_err();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn a_bad_vosk_garbage_entry_is_named() {
        for (table, key) in [
            ("garbage_weight = 5000", "vosk.garbage_weight"),
            ("garbage_word = \"two words\"", "vosk.garbage_word"),
            ("garbage_word = \"\"", "vosk.garbage_word"),
        ] {
            let c: VoiceConfig =
                hint_runtime::parse_toml(&format!("engine = \"vosk\"\n[vosk]\n{table}")).unwrap();
            let e = c.validate().unwrap_err();
            assert!(e.contains(key), "{e}");
        }
    }

    #[test]
    fn a_speed_out_of_range_is_named() {
        for speeds in ["[0.92, 3.0]", "[1.0]", "[nan]", "[0.1]"] {
            let c: VoiceConfig = hint_runtime::parse_toml(&format!(
                "engine = \"moonshine\"\n[moonshine]\nagain_at_speeds = {speeds}"
            ))
            .unwrap();
            let e = c.validate().unwrap_err();
            assert!(e.starts_with("moonshine.again_at_speeds"), "{speeds}: {e}");
        }
    }

    #[test]
    fn a_stop_share_out_of_range_is_named() {
        for share in ["0.0", "1.0", "-0.5", "nan"] {
            let c: VoiceConfig = hint_runtime::parse_toml(&format!(
                "engine = \"pocketsphinx\"\n[pocketsphinx]\nstop_share = {share}"
            ))
            .unwrap();
            let e = c.validate().unwrap_err();
            assert!(e.starts_with("pocketsphinx.stop_share"), "{share}: {e}");
        }
    }

    #[test]
    fn a_confidence_out_of_range_is_named() {
        for (line, key) in [
            ("min_confidence = 1.5", "min_confidence"),
            ("stop_min_confidence = -0.1", "stop_min_confidence"),
        ] {
            let c: VoiceConfig =
                hint_runtime::parse_toml(&format!("engine = \"typed\"\n{line}")).unwrap();
            let e = c.validate().unwrap_err();
            assert!(e.starts_with(key), "{e}");
        }
    }

    #[test]
    fn the_default_label_is_engine_and_language() {
        assert_eq!(VoiceConfig::typed().decoder_id(), "typed-en");
    }
}
