//! PocketSphinx's garbage path: a finite-state grammar of command phrases,
//! fillers and ordinary English words in any order, so speech that is no
//! command decodes as ordinary words, and a command word among them is out
//! of place, both of which the phrase table drops.
//!
//! The ordinary words are the most frequent words of the installed en-us
//! n-gram model, less any whose pronunciation holds a command word's
//! ("stopped", "write", "alright"): the garbage path never gets a command's
//! own sound for free. `garbage_prior` is an ordinary word's share of each
//! step and `stop_share` the stop phrases' share of the rest,
//! both fitted on the corpus's development half (measured: this mixed
//! grammar kept more stops than phrases and garbage as two separate
//! branches).
//! (JSGF weights had no effect in this PocketSphinx, hence the FSG format,
//! whose transitions carry their probabilities.)

use crate::vocab::{normalise, Vocabulary};
use std::collections::{BTreeMap, BTreeSet};
use std::ffi::{c_char, CStr, CString};
use std::path::Path;

#[allow(non_camel_case_types)]
mod ffi {
    use std::ffi::{c_char, c_int};
    #[repr(C)]
    pub struct ngram_model_t {
        _p: [u8; 0],
    }
    #[repr(C)]
    pub struct logmath_t {
        _p: [u8; 0],
    }
    extern "C" {
        pub fn logmath_init(base: f64, shift: c_int, use_table: c_int) -> *mut logmath_t;
        /// Takes ownership of `lmath`.
        pub fn ngram_model_read(
            config: *mut std::ffi::c_void,
            file_name: *const c_char,
            file_type: c_int,
            lmath: *mut logmath_t,
        ) -> *mut ngram_model_t;
        pub fn ngram_model_free(model: *mut ngram_model_t) -> c_int;
        pub fn ngram_model_get_counts(model: *mut ngram_model_t) -> *const u32;
        pub fn ngram_word(model: *mut ngram_model_t, wid: i32) -> *const c_char;
        pub fn ngram_score(model: *mut ngram_model_t, word: *const c_char, ...) -> i32;
        /// NULL: sphinxbase logs nothing (reading the model would print to stderr).
        pub fn err_set_logfp(stream: *mut std::ffi::c_void);
    }
}

/// The pronunciations of a CMU-format dictionary ("word(2)" folded into "word").
pub struct Pronunciations(BTreeMap<String, Vec<String>>);

impl Pronunciations {
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut map: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for line in text.lines() {
            let mut parts = line.split_whitespace();
            let Some(word) = parts.next() else { continue };
            let word = word.split('(').next().unwrap_or(word);
            let phones = parts.collect::<Vec<_>>().join(" ");
            map.entry(word.to_string()).or_default().push(phones);
        }
        Ok(Self(map))
    }

    pub fn has(&self, word: &str) -> bool {
        self.0.contains_key(word)
    }

    /// Whether any pronunciation of `word` holds any of `sounds` as a run of phones.
    fn holds_any(&self, word: &str, sounds: &[String]) -> bool {
        self.0.get(word).is_some_and(|ps| {
            ps.iter().any(|p| {
                let p = format!(" {p} ");
                sounds.iter().any(|s| p.contains(&format!(" {s} ")))
            })
        })
    }
}

/// The `n` most frequent words of the n-gram model at `lm` that the garbage
/// path may use: in the dictionary, not a phrase's word or a filler, no
/// apostrophe, and sounding like no command word.
pub fn ordinary_words(
    lm: &Path,
    dict: &Pronunciations,
    vocabulary: &Vocabulary,
    n: usize,
) -> Result<Vec<String>, String> {
    let path = CString::new(lm.to_string_lossy().as_bytes()).map_err(|e| e.to_string())?;
    let mut scored: Vec<(i32, String)> = Vec::new();
    // SAFETY: the model is read, walked by word id below its unigram count,
    // and freed once; ngram_model_read owns the logmath it is given.
    unsafe {
        ffi::err_set_logfp(std::ptr::null_mut());
        let lmath = ffi::logmath_init(1.0001, 0, 0);
        let model = ffi::ngram_model_read(std::ptr::null_mut(), path.as_ptr(), 0, lmath);
        if model.is_null() {
            return Err(format!("reading the n-gram model {}", lm.display()));
        }
        let unigrams = *ffi::ngram_model_get_counts(model) as i32;
        for wid in 0..unigrams {
            let w = ffi::ngram_word(model, wid);
            if w.is_null() {
                continue;
            }
            let score = ffi::ngram_score(model, w, std::ptr::null::<c_char>());
            scored.push((score, CStr::from_ptr(w).to_string_lossy().into_owned()));
        }
        ffi::ngram_model_free(model);
    }
    scored.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    let taken: BTreeSet<String> = vocabulary
        .phrase_words()
        .into_iter()
        .chain(vocabulary.fillers.iter().map(|f| normalise(f)))
        .collect();
    let sounds: Vec<String> = vocabulary
        .command_words()
        .iter()
        .filter_map(|w| dict.0.get(w))
        .flatten()
        .cloned()
        .collect();
    Ok(scored
        .into_iter()
        .map(|(_, w)| w)
        .filter(|w| {
            !w.starts_with('<')
                && !w.contains('\'')
                && !taken.contains(w)
                && dict.has(w)
                && !dict.holds_any(w, &sounds)
        })
        .take(n)
        .collect())
}

/// The grammar as PocketSphinx's FSG text: any sequence of phrases,
/// fillers and ordinary words, an ordinary word taking `garbage_prior` of
/// each step, so a transcript says what was heard around a command word and
/// the phrase table judges its place. States: 0 start, 1 final, 2 after a
/// word, then one per word inside a phrase. Every path holds a word (an
/// empty path lets silence win).
pub fn fsg(
    vocabulary: &Vocabulary,
    garbage: &[String],
    garbage_prior: f64,
    stop_share: f64,
) -> String {
    // After a word: end, or go on.
    const END: f64 = 0.3;
    // Each alternative: its words, and whether it is a stop phrase.
    let mut alts: Vec<(Vec<String>, bool)> = vocabulary
        .phrases()
        .iter()
        .map(|p| {
            let stop = vocabulary.classify(p) == Ok(crate::vocab::Command::Stop);
            (p.split_whitespace().map(str::to_string).collect(), stop)
        })
        .collect();
    alts.extend(
        vocabulary
            .fillers
            .iter()
            .map(|f| (vec![normalise(f)], false)),
    );
    // Each alternative's weight: 1 for the others, and the stop phrases
    // together `stop_share` of the whole.
    let stops = alts.iter().filter(|a| a.1).count() as f64;
    let others = alts.len() as f64 - stops;
    let stop_weight = if stops == 0.0 || others == 0.0 {
        1.0
    } else {
        stop_share / (1.0 - stop_share) * others / stops
    };
    let alts: Vec<(Vec<String>, f64)> = alts
        .into_iter()
        .map(|(ws, stop)| (ws, if stop { stop_weight } else { 1.0 }))
        .collect();
    let total: f64 = alts.iter().map(|a| a.1).sum();
    let prior = if garbage.is_empty() {
        0.0
    } else {
        garbage_prior
    };
    let mut states = 3usize;
    let mut lines = Vec::new();
    for (from, mass) in [(0usize, 1.0), (2, 1.0 - END)] {
        for (words, weight) in &alts {
            let mut at = from;
            for (i, w) in words.iter().enumerate() {
                let to = if i + 1 == words.len() {
                    2
                } else {
                    states += 1;
                    states - 1
                };
                let p = if i == 0 {
                    (1.0 - prior) * mass * weight / total
                } else {
                    1.0
                };
                lines.push(format!("TRANSITION {at} {to} {p:e} {w}"));
                at = to;
            }
        }
        for w in garbage {
            let p = prior * mass / garbage.len() as f64;
            lines.push(format!("TRANSITION {from} 2 {p:e} {w}"));
        }
    }
    lines.push(format!("TRANSITION 2 1 {END}"));
    format!(
        "FSG_BEGIN hint\nNUM_STATES {states}\nSTART_STATE 0\nFINAL_STATE 1\n{}\nFSG_END\n",
        lines.join("\n")
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::Command;

    #[test]
    fn every_phrase_is_a_path_and_ordinary_words_share_the_prior() {
        let v = Vocabulary::english();
        let g = fsg(&v, &["hello".into(), "water".into()], 1e-3, 1.0);
        assert!(g.starts_with("FSG_BEGIN hint\nNUM_STATES "), "{g}");
        // A one-word phrase goes straight to the after-a-word state.
        assert!(
            g.contains("TRANSITION 0 2 ") && g.contains(" left\n"),
            "{g}"
        );
        assert!(g.contains("TRANSITION 0 2 5e-4 hello"), "{g}");
        let water: f64 = g
            .lines()
            .find_map(|l| l.strip_prefix("TRANSITION 2 2 ")?.strip_suffix(" water"))
            .unwrap()
            .parse()
            .unwrap();
        assert!((water - 1e-3 * 0.7 / 2.0).abs() < 1e-12, "{g}");
        assert!(g.contains("TRANSITION 2 1 0.3"), "{g}");
        let states: usize = g.lines().nth(1).unwrap()[11..].parse().unwrap();
        let highest = g
            .lines()
            .filter_map(|l| l.strip_prefix("TRANSITION "))
            .flat_map(|l| l.split(' ').take(2).map(|s| s.parse::<usize>().unwrap()))
            .max()
            .unwrap();
        assert_eq!(highest + 1, states);
    }

    #[test]
    fn the_stop_phrases_hold_their_share_whatever_else_is_added() {
        // The first step's probabilities of the stop phrases, and of all.
        let shares = |v: &Vocabulary| -> (f64, f64) {
            let g = fsg(v, &["hello".into()], 1e-3, 0.52);
            let mut stop = 0.0;
            let mut all = 0.0;
            for l in g.lines().filter_map(|l| l.strip_prefix("TRANSITION 0 ")) {
                let f: Vec<&str> = l.split(' ').collect();
                let p: f64 = f[1].parse().unwrap();
                if f[2] == "hello" {
                    continue;
                }
                all += p;
                if f[2] == "stop" {
                    stop += p;
                }
            }
            (stop, all)
        };
        let mut v = Vocabulary::english();
        let (stop, all) = shares(&v);
        assert!((stop / all - 0.52).abs() < 1e-9, "{stop} of {all}");
        assert!((all - (1.0 - 1e-3)).abs() < 1e-9, "{all}");
        // Ten more ways to say left: the stop keeps its share.
        let left = v.commands.get_mut(&Command::Left).unwrap();
        left.extend((0..10).map(|i| format!("left number{i}")));
        let (stop, all) = shares(&v);
        assert!((stop / all - 0.52).abs() < 1e-9, "{stop} of {all}");
    }

    #[test]
    fn no_ordinary_word_sounds_like_a_command() {
        let dict = Pronunciations(BTreeMap::from([
            ("stop".to_string(), vec!["S T AA P".to_string()]),
            ("stopped".to_string(), vec!["S T AA P T".to_string()]),
            ("top".to_string(), vec!["T AA P".to_string()]),
        ]));
        let sounds = vec!["S T AA P".to_string()];
        assert!(dict.holds_any("stopped", &sounds));
        assert!(!dict.holds_any("top", &sounds));
    }
}
