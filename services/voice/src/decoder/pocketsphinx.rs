//! PocketSphinx 5-prealpha (Debian's libpocketsphinx3) by a hand-written
//! FFI, checked against /usr/include/pocketsphinx/pocketsphinx.h,
//! ps_search.h and sphinxbase's cmd_ln.h and logmath.h.
//!
//! Each utterance goes to a fresh decoder (its noise estimate carries over
//! between utterances otherwise: measured, a reused one decodes worse); the
//! next one is made right after an utterance, so the load is off the
//! latency path.
//!
//! Searches (`rejection`): `garbage` (the default) is the finite-state
//! grammar of [`super::garbage`]: command phrases, or ordinary English
//! words that the phrase table then drops; `none` is the phrase grammar
//! alone (any speech becomes a command); `free-vocabulary` decodes again
//! with the en-us n-gram model and wants the same command word.

use super::{DecodeError, Decoder, Heard, Utterance};
use crate::config::{PocketsphinxConfig, Rejection};
use crate::highpass::highpassed;
use crate::vocab::Vocabulary;
use std::ffi::{c_char, CStr, CString};
use std::path::Path;

#[allow(non_camel_case_types)]
mod ffi {
    use std::ffi::{c_char, c_int};
    #[repr(C)]
    pub struct ps_decoder_t {
        _p: [u8; 0],
    }
    #[repr(C)]
    pub struct cmd_ln_t {
        _p: [u8; 0],
    }
    #[repr(C)]
    pub struct arg_t {
        _p: [u8; 0],
    }
    #[repr(C)]
    pub struct logmath_t {
        _p: [u8; 0],
    }
    extern "C" {
        pub fn ps_args() -> *const arg_t;
        pub fn cmd_ln_parse_r(
            inout: *mut cmd_ln_t,
            defn: *const arg_t,
            argc: i32,
            argv: *mut *mut c_char,
            strict: i32,
        ) -> *mut cmd_ln_t;
        pub fn cmd_ln_free_r(cmdln: *mut cmd_ln_t) -> c_int;
        pub fn ps_init(config: *mut cmd_ln_t) -> *mut ps_decoder_t;
        pub fn ps_free(ps: *mut ps_decoder_t) -> c_int;
        pub fn ps_set_jsgf_string(
            ps: *mut ps_decoder_t,
            name: *const c_char,
            jsgf: *const c_char,
        ) -> c_int;
        pub fn ps_set_search(ps: *mut ps_decoder_t, name: *const c_char) -> c_int;
        pub fn ps_start_utt(ps: *mut ps_decoder_t) -> c_int;
        pub fn ps_process_raw(
            ps: *mut ps_decoder_t,
            data: *const i16,
            n_samples: usize,
            no_search: c_int,
            full_utt: c_int,
        ) -> c_int;
        pub fn ps_end_utt(ps: *mut ps_decoder_t) -> c_int;
        pub fn ps_get_hyp(ps: *mut ps_decoder_t, out_best_score: *mut i32) -> *const c_char;
        pub fn ps_get_prob(ps: *mut ps_decoder_t) -> i32;
        pub fn ps_get_logmath(ps: *mut ps_decoder_t) -> *mut logmath_t;
        pub fn logmath_exp(lmath: *mut logmath_t, logb_p: c_int) -> f64;
        pub fn ps_seg_iter(ps: *mut ps_decoder_t) -> *mut ps_seg_t;
        pub fn ps_seg_next(seg: *mut ps_seg_t) -> *mut ps_seg_t;
        pub fn ps_seg_word(seg: *mut ps_seg_t) -> *const c_char;
        pub fn ps_seg_frames(seg: *mut ps_seg_t, out_sf: *mut c_int, out_ef: *mut c_int);
    }
    #[repr(C)]
    pub struct ps_seg_t {
        _p: [u8; 0],
    }
}

fn engine_err(why: impl Into<String>) -> DecodeError {
    DecodeError::Engine {
        decoder: "pocketsphinx",
        why: why.into(),
    }
}

struct PsResult {
    text: String,
    posterior: f64,
    /// The best path's words with their first and last 10 ms frame.
    words: Vec<(String, usize, usize)>,
}

/// One ps_decoder_t and the config it owns.
struct Ps {
    ps: *mut ffi::ps_decoder_t,
    config: *mut ffi::cmd_ln_t,
}

impl Ps {
    fn new(args: &[(&str, &str)]) -> Result<Self, DecodeError> {
        let owned: Vec<CString> = args
            .iter()
            .flat_map(|(k, v)| [CString::new(*k).unwrap(), CString::new(*v).unwrap()])
            .collect();
        let mut argv: Vec<*mut c_char> = owned.iter().map(|s| s.as_ptr() as *mut c_char).collect();
        // SAFETY: argv holds argc valid C strings that outlive the call
        // (cmd_ln_parse_r copies them); ps_args() is a static table.
        let config = unsafe {
            ffi::cmd_ln_parse_r(
                std::ptr::null_mut(),
                ffi::ps_args(),
                argv.len() as i32,
                argv.as_mut_ptr(),
                1,
            )
        };
        if config.is_null() {
            return Err(engine_err(format!("bad arguments {args:?}")));
        }
        // SAFETY: config is a valid cmd_ln_t; ps_init retains it.
        let ps = unsafe { ffi::ps_init(config) };
        if ps.is_null() {
            unsafe { ffi::cmd_ln_free_r(config) };
            return Err(engine_err(format!(
                "ps_init failed for {args:?} (model files missing?)"
            )));
        }
        Ok(Self { ps, config })
    }

    fn set_grammar(&mut self, jsgf: &str) -> Result<(), DecodeError> {
        let name = CString::new("grammar").unwrap();
        let g = CString::new(jsgf).map_err(|e| engine_err(e.to_string()))?;
        // SAFETY: self.ps is live; both strings are NUL-terminated.
        unsafe {
            if ffi::ps_set_jsgf_string(self.ps, name.as_ptr(), g.as_ptr()) < 0 {
                return Err(engine_err(format!(
                    "the grammar was refused (a word not in the dictionary?):\n{jsgf}"
                )));
            }
            if ffi::ps_set_search(self.ps, name.as_ptr()) < 0 {
                return Err(engine_err("ps_set_search(grammar) failed"));
            }
        }
        Ok(())
    }

    /// The whole utterance at once.
    fn decode(&mut self, samples: &[i16]) -> Result<PsResult, DecodeError> {
        // SAFETY: self.ps is live; samples is a valid slice for the call.
        unsafe {
            if ffi::ps_start_utt(self.ps) < 0 {
                return Err(engine_err("ps_start_utt failed"));
            }
            if ffi::ps_process_raw(self.ps, samples.as_ptr(), samples.len(), 0, 1) < 0 {
                return Err(engine_err("ps_process_raw failed"));
            }
            if ffi::ps_end_utt(self.ps) < 0 {
                return Err(engine_err("ps_end_utt failed"));
            }
            let mut score = 0i32;
            let hyp = ffi::ps_get_hyp(self.ps, &mut score);
            let text = if hyp.is_null() {
                String::new()
            } else {
                CStr::from_ptr(hyp).to_string_lossy().into_owned()
            };
            let prob = ffi::ps_get_prob(self.ps);
            let posterior = ffi::logmath_exp(ffi::ps_get_logmath(self.ps), prob);
            let mut words = Vec::new();
            // ps_seg_next frees the iterator after the last segment.
            let mut seg = if hyp.is_null() {
                std::ptr::null_mut()
            } else {
                ffi::ps_seg_iter(self.ps)
            };
            while !seg.is_null() {
                let (mut sf, mut ef) = (0, 0);
                ffi::ps_seg_frames(seg, &mut sf, &mut ef);
                let w = ffi::ps_seg_word(seg);
                if !w.is_null() {
                    let w = CStr::from_ptr(w).to_string_lossy().into_owned();
                    words.push((w, sf.max(0) as usize, ef.max(sf).max(0) as usize));
                }
                seg = ffi::ps_seg_next(seg);
            }
            Ok(PsResult {
                text,
                posterior,
                words,
            })
        }
    }
}

impl Drop for Ps {
    fn drop(&mut self) {
        // SAFETY: both were made by Ps::new and are freed once.
        unsafe {
            ffi::ps_free(self.ps);
            ffi::cmd_ln_free_r(self.config);
        }
    }
}

// The decoder is only ever used from one thread at a time.
unsafe impl Send for Ps {}

/// The search each fresh decoder gets.
enum Search {
    Jsgf(String),
    /// An FSG file (written once, removed with the decoder).
    Fsg(std::path::PathBuf),
}

pub struct PocketsphinxDecoder {
    hmm: String,
    dict: String,
    search: Search,
    vocabulary: Vocabulary,
    next: Option<Ps>,
    free: Option<Ps>,
    rejection: Rejection,
    extra_args: Vec<String>,
    quiet_word_db: f64,
    highpass_hz: f64,
}

fn path_str(p: &Path) -> Result<String, DecodeError> {
    if !p.exists() {
        return Err(engine_err(format!(
            "{} does not exist (apt-get install pocketsphinx-en-us)",
            p.display()
        )));
    }
    Ok(p.to_string_lossy().into_owned())
}

impl PocketsphinxDecoder {
    pub fn new(cfg: &PocketsphinxConfig, vocabulary: &Vocabulary) -> Result<Self, DecodeError> {
        let hmm = path_str(&cfg.hmm)?;
        let dict = path_str(&cfg.dict)?;
        let free = match cfg.rejection {
            Rejection::FreeVocabulary => Some(Ps::new(&[
                ("-hmm", &hmm),
                ("-dict", &dict),
                ("-lm", &path_str(&cfg.lm)?),
                ("-logfn", "/dev/null"),
            ])?),
            Rejection::Garbage | Rejection::None => None,
        };
        let search = match cfg.rejection {
            Rejection::Garbage => {
                let prons = super::garbage::Pronunciations::read(&cfg.dict).map_err(engine_err)?;
                let words =
                    super::garbage::ordinary_words(&cfg.lm, &prons, vocabulary, cfg.garbage_words)
                        .map_err(engine_err)?;
                let path = std::env::temp_dir().join(format!(
                    "hint-voice-{}-{}.fsg",
                    std::process::id(),
                    FSG_FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
                ));
                std::fs::write(
                    &path,
                    super::garbage::fsg(vocabulary, &words, cfg.garbage_prior, cfg.stop_share),
                )
                .map_err(|e| engine_err(format!("writing {}: {e}", path.display())))?;
                Search::Fsg(path)
            }
            _ => Search::Jsgf(vocabulary.jsgf()),
        };
        let mut d = Self {
            hmm,
            dict,
            search,
            vocabulary: vocabulary.clone(),
            next: None,
            free,
            rejection: cfg.rejection,
            quiet_word_db: cfg.quiet_word_db,
            highpass_hz: cfg.highpass_hz,
            extra_args: cfg
                .args
                .iter()
                .flat_map(|(k, v)| [k.clone(), v.clone()])
                .collect(),
        };
        d.next = Some(d.fresh()?);
        Ok(d)
    }

    fn fresh(&self) -> Result<Ps, DecodeError> {
        let fsg = match &self.search {
            Search::Fsg(p) => p.to_string_lossy().into_owned(),
            Search::Jsgf(_) => String::new(),
        };
        let mut args = vec![
            ("-hmm", self.hmm.as_str()),
            ("-dict", self.dict.as_str()),
            ("-bestpath", "yes"),
            ("-logfn", "/dev/null"),
        ];
        if !fsg.is_empty() {
            args.push(("-fsg", fsg.as_str()));
        }
        // The quiet-word levels need the best path's frames to be the
        // audio's: the decoder's own silence removal drops frames (the
        // end-pointer has cut the utterance already).
        if self.quiet_word_db > 0.0 {
            args.push(("-remove_silence", "no"));
        }
        for pair in self.extra_args.chunks(2) {
            args.push((pair[0].as_str(), pair[1].as_str()));
        }
        let mut ps = Ps::new(&args)?;
        if let Search::Jsgf(g) = &self.search {
            ps.set_grammar(g)?;
        }
        Ok(ps)
    }
}

/// Numbers the FSG files of the decoders of one process.
static FSG_FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

impl Drop for PocketsphinxDecoder {
    fn drop(&mut self) {
        if let Search::Fsg(p) = &self.search {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn normalise_spaces(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The words of the best path whose level is within `within_db` of the
/// loudest word's: speech behind the speaker (babble, another person, a
/// fan's hum decoded as a word) is quieter than the command said to the
/// blimp. Silence and filler entries (`<sil>`, `[NOISE]`) are skipped and
/// alternative pronunciations ("right(2)") folded.
fn loud_words(words: &[(String, usize, usize)], samples: &[i16], within_db: f64) -> String {
    const FRAME: usize = 160;
    let level = |sf: usize, ef: usize| {
        let a = (sf * FRAME).min(samples.len());
        let b = ((ef + 1) * FRAME).min(samples.len());
        let n = (b - a).max(1) as f64;
        let power = samples[a..b]
            .iter()
            .map(|&x| f64::from(x).powi(2))
            .sum::<f64>()
            / n;
        10.0 * (power + 1.0).log10()
    };
    let spoken: Vec<(&str, f64)> = words
        .iter()
        .filter(|(w, _, _)| !w.is_empty() && !w.starts_with('<') && !w.starts_with('['))
        .map(|(w, sf, ef)| (w.split('(').next().unwrap_or(w), level(*sf, *ef)))
        .collect();
    let loudest = spoken.iter().map(|w| w.1).fold(f64::MIN, f64::max);
    spoken
        .iter()
        .filter(|w| w.1 >= loudest - within_db)
        .map(|w| w.0)
        .collect::<Vec<_>>()
        .join(" ")
}

/// A WAV's exact digital silence (a synthesizer's padding) makes the
/// search fail ("final result does not match the grammar"), which no
/// microphone gives: a seeded dither of ±2 LSB, as a microphone's floor.
fn dithered(samples: &[i16]) -> Vec<i16> {
    let mut x: u32 = 0x9e37_79b9;
    samples
        .iter()
        .map(|&s| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            s.saturating_add((x % 5) as i16 - 2)
        })
        .collect()
}

impl PocketsphinxDecoder {
    /// The garbage grammar found no path through the speech (its search
    /// failed): the phrase grammar alone decodes it again, and only a stop
    /// is taken from it, since a false stop is better than a missed one.
    fn stop_or_nothing(&self, mut ps: Ps, samples: &[i16]) -> Result<Option<Heard>, DecodeError> {
        ps.set_grammar(&self.vocabulary.jsgf())?;
        let forced = ps.decode(samples)?;
        if self.vocabulary.classify(&forced.text) == Ok(crate::vocab::Command::Stop) {
            return Ok(Some(Heard {
                text: forced.text,
                confidence: 1.0,
                rejected: None,
                note: Some("the garbage grammar failed; the phrase grammar heard a stop".into()),
            }));
        }
        Ok(None)
    }
}

impl Decoder for PocketsphinxDecoder {
    fn engine(&self) -> &'static str {
        "pocketsphinx"
    }

    /// The next utterance's fresh decoder, made once this one's hint is out.
    fn prepare(&mut self) -> Result<(), DecodeError> {
        if self.next.is_none() {
            self.next = Some(self.fresh()?);
        }
        Ok(())
    }

    fn decode(&mut self, utterance: &Utterance) -> Result<Option<Heard>, DecodeError> {
        let Utterance::Audio(samples) = utterance else {
            return Err(DecodeError::WrongInput {
                decoder: "pocketsphinx",
                what: "text",
            });
        };
        let mut ps = match self.next.take() {
            Some(ps) => ps,
            None => self.fresh()?,
        };
        let filtered;
        let samples = if self.highpass_hz > 0.0 {
            filtered = highpassed(samples, self.highpass_hz);
            &filtered
        } else {
            samples
        };
        let samples = &dithered(samples);
        let mut g = ps.decode(samples)?;
        let mut note = None;
        if self.quiet_word_db > 0.0 {
            let kept = loud_words(&g.words, samples, self.quiet_word_db);
            if kept != normalise_spaces(&g.text) {
                note = Some(format!("heard {:?}, quiet words dropped", g.text));
                g.text = kept;
            }
        }
        if g.text.trim().is_empty() && matches!(self.search, Search::Fsg(_)) {
            return self.stop_or_nothing(ps, samples);
        }
        drop(ps);
        let result = if g.text.trim().is_empty() {
            None
        } else {
            let rejected = match (self.rejection, self.free.as_mut()) {
                (Rejection::FreeVocabulary, Some(free)) => {
                    let f = free.decode(samples)?;
                    note = Some(format!("free vocabulary: {:?}", f.text));
                    super::free_vocabulary_disagrees(&self.vocabulary, &g.text, &f.text)
                }
                _ => None,
            };
            Some(Heard {
                text: g.text,
                confidence: g.posterior.clamp(0.0, 1.0) as f32,
                rejected,
                note,
            })
        };
        Ok(result)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::highpass::tests::tone;

    #[test]
    fn words_far_quieter_than_the_loudest_are_dropped() {
        // "go left" said to the blimp, then "stop" in the background 20 dB down.
        let mut samples = tone(300.0, 8000.0, 600);
        samples.extend(tone(300.0, 800.0, 400));
        let words = vec![
            ("<sil>".to_string(), 0, 9),
            ("go".to_string(), 10, 29),
            ("left(2)".to_string(), 30, 59),
            ("stop".to_string(), 60, 99),
            ("".to_string(), 100, 100),
        ];
        assert_eq!(loud_words(&words, &samples, 10.0), "go left");
        assert_eq!(loud_words(&words, &samples, 25.0), "go left stop");
    }
}
