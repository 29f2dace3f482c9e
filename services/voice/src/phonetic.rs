//! Reading a free transcript by how it sounds: a transcript model that
//! hears a synthetic or accented "go straight" as "ghost raid", "left
//! please" as "left clean" or "to your left" as "tell your left" has the
//! command's sounds but not its spelling. Each word becomes its phones
//! (CMUdict, as Debian's `pocketsphinx-en-us` ships it; a word it lacks is
//! spelt out by a few letter rules), and the phones are aligned with the
//! phrase table's grammar: one command's phrases, any number, with fillers.
//! The alignment's cost per heard phone says how far the transcript is from
//! the nearest way of saying the command; a command is read only under the
//! config's `max_cost`, and only if no other command is as near.
//!
//! Stop is read as the phrase table reads it: a stop phrase anywhere, so
//! the stop's phones may stand anywhere in the transcript (any words around
//! them), under `stop_max_cost`.
//!
//! Word boundaries are ignored (a boundary is what the model mishears:
//! "ghost raid"), and substitution is cheaper between phones of one kind
//! (two vowels, two stops, L and R) than across kinds.

use crate::vocab::{normalise, Command, Vocabulary};
use std::collections::HashMap;
use std::path::Path;

/// CMUdict's 39 phones, grouped by kind (the order is the kind's).
const PHONES: [&str; 39] = [
    "AA", "AE", "AH", "AO", "AW", "AY", "EH", "ER", "EY", "IH", "IY", "OW", "OY", "UH",
    "UW", // vowels
    "B", "D", "G", "K", "P", "T", // stops
    "CH", "JH", // affricates
    "DH", "F", "HH", "S", "SH", "TH", "V", "Z", "ZH", // fricatives
    "M", "N", "NG", // nasals
    "L", "R", "W", "Y", // approximants
];

type Phone = u8;

fn phone(name: &str) -> Option<Phone> {
    let bare = name.trim_end_matches(|c: char| c.is_ascii_digit()); // stress marks
    PHONES.iter().position(|p| *p == bare).map(|i| i as Phone)
}

fn kind(p: Phone) -> u8 {
    match p {
        0..=14 => 0,
        15..=20 => 1,
        21..=22 => 2,
        23..=31 => 3,
        32..=34 => 4,
        _ => 5,
    }
}

/// Substituting one phone for another: free if equal, half a phone within
/// a kind (affricates count with stops and fricatives), a whole one across.
fn substitution(a: Phone, b: Phone) -> f32 {
    if a == b {
        return 0.0;
    }
    let (ka, kb) = (kind(a), kind(b));
    let near = ka == kb || (ka == 2 && (kb == 1 || kb == 3)) || (kb == 2 && (ka == 1 || ka == 3));
    if near {
        0.5
    } else {
        1.0
    }
}

const GAP: f32 = 1.0;

/// Words → phones: CMUdict's first pronunciation, else letter rules.
pub struct Lexicon {
    words: HashMap<String, Vec<Phone>>,
}

impl Lexicon {
    /// A CMUdict file ("word PH PH ..." per line, "word(2)" for a variant,
    /// which is skipped). A line it cannot read is skipped.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("phonetic dictionary {}: {e}", path.display()))?;
        Ok(Self::parse(&text))
    }

    pub fn parse(text: &str) -> Self {
        let mut words = HashMap::new();
        for line in text.lines() {
            let mut parts = line.split_whitespace();
            let Some(word) = parts.next() else { continue };
            if word.contains('(') {
                continue;
            }
            let phones: Option<Vec<Phone>> = parts.take_while(|p| *p != "#").map(phone).collect();
            if let Some(phones) = phones.filter(|p| !p.is_empty()) {
                words.entry(word.to_lowercase()).or_insert(phones);
            }
        }
        Self { words }
    }

    #[cfg(test)]
    fn len(&self) -> usize {
        self.words.len()
    }

    /// A normalised word's phones.
    fn word(&self, word: &str) -> Vec<Phone> {
        if let Some(p) = self.words.get(word) {
            return p.clone();
        }
        // "it's" and the like, when the dictionary lacks the contraction.
        if let Some(p) = word.split('\'').next().and_then(|w| self.words.get(w)) {
            return p.clone();
        }
        spell(word)
    }

    /// A text's phones, all words in a row.
    pub fn phones(&self, text: &str) -> Vec<Phone> {
        normalise(text)
            .split_whitespace()
            .filter(|w| !w.starts_with('['))
            .flat_map(|w| self.word(w))
            .collect()
    }
}

/// Letter rules for a word the dictionary lacks (a model's invented
/// spelling such as "goleings"): rough, but its consonants are right.
fn spell(word: &str) -> Vec<Phone> {
    const RULES: &[(&str, &[&str])] = &[
        ("tch", &["CH"]),
        ("igh", &["AY"]),
        ("sh", &["SH"]),
        ("ch", &["CH"]),
        ("th", &["TH"]),
        ("ph", &["F"]),
        ("ck", &["K"]),
        ("ng", &["NG"]),
        ("qu", &["K", "W"]),
        ("wh", &["W"]),
        ("ee", &["IY"]),
        ("ea", &["IY"]),
        ("oo", &["UW"]),
        ("ou", &["AW"]),
        ("ow", &["OW"]),
        ("ai", &["EY"]),
        ("ay", &["EY"]),
        ("oi", &["OY"]),
        ("oy", &["OY"]),
        ("au", &["AO"]),
        ("aw", &["AO"]),
        ("a", &["AE"]),
        ("b", &["B"]),
        ("c", &["K"]),
        ("d", &["D"]),
        ("e", &["EH"]),
        ("f", &["F"]),
        ("g", &["G"]),
        ("h", &["HH"]),
        ("i", &["IH"]),
        ("j", &["JH"]),
        ("k", &["K"]),
        ("l", &["L"]),
        ("m", &["M"]),
        ("n", &["N"]),
        ("o", &["AA"]),
        ("p", &["P"]),
        ("q", &["K"]),
        ("r", &["R"]),
        ("s", &["S"]),
        ("t", &["T"]),
        ("u", &["AH"]),
        ("v", &["V"]),
        ("w", &["W"]),
        ("x", &["K", "S"]),
        ("y", &["IY"]),
        ("z", &["Z"]),
    ];
    let letters: String = word.chars().filter(|c| c.is_ascii_alphabetic()).collect();
    // A silent final e ("raide").
    let letters = match letters.strip_suffix('e') {
        Some(s) if s.len() >= 2 => s.to_string(),
        _ => letters,
    };
    let mut out: Vec<Phone> = Vec::new();
    let mut rest = letters.as_str();
    while !rest.is_empty() {
        let Some((g, ps)) = RULES.iter().find(|(g, _)| rest.starts_with(g)) else {
            rest = &rest[1..];
            continue;
        };
        for p in ps.iter().filter_map(|p| phone(p)) {
            if out.last() != Some(&p) || kind(p) == 0 {
                out.push(p); // a doubled consonant is one phone
            }
        }
        rest = &rest[g.len()..];
    }
    out
}

/// How far a transcript is from each way of saying a command.
#[derive(Debug, Clone, PartialEq)]
pub struct Costs {
    /// The nearest stop phrase, spotted anywhere: cost per phone of the phrase.
    pub stop: f32,
    /// The nearest direction, and its cost per phone of the transcript.
    pub nearest: Command,
    pub cost: f32,
    /// The next nearest direction's cost.
    pub runner_up: f32,
}

impl std::fmt::Display for Costs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "stop {:.3}, {} {:.3}, next {:.3}",
            self.stop,
            self.nearest.name(),
            self.cost,
            self.runner_up
        )
    }
}

/// The phrase table, as phones, and the thresholds.
pub struct PhoneticReader {
    lexicon: Lexicon,
    /// Command → its phrases' phones.
    phrases: Vec<(Command, Vec<Vec<Phone>>)>,
    fillers: Vec<Vec<Phone>>,
    max_cost: f32,
    stop_max_cost: f32,
}

impl PhoneticReader {
    pub fn new(
        lexicon: Lexicon,
        vocabulary: &Vocabulary,
        max_cost: f32,
        stop_max_cost: f32,
    ) -> Self {
        let phrases = vocabulary
            .commands
            .iter()
            .map(|(c, ps)| (*c, ps.iter().map(|p| lexicon.phones(p)).collect()))
            .collect();
        let fillers = vocabulary
            .fillers
            .iter()
            .map(|f| lexicon.phones(f))
            .collect();
        Self {
            lexicon,
            phrases,
            fillers,
            max_cost,
            stop_max_cost,
        }
    }

    /// How near the transcript comes to a stop phrase anywhere in it (cost
    /// per phone of the phrase; `None`: no phones).
    #[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
    pub fn stop_cost(&self, transcript: &str) -> Option<f32> {
        let heard = self.lexicon.phones(transcript);
        (!heard.is_empty()).then(|| self.stop_in(&heard))
    }

    fn stop_in(&self, heard: &[Phone]) -> f32 {
        self.phrases
            .iter()
            .filter(|(c, _)| *c == Command::Stop)
            .flat_map(|(_, ps)| ps)
            .map(|p| spotted(heard, p) / p.len().max(1) as f32)
            .fold(f32::INFINITY, f32::min)
    }

    /// How far the transcript is from each command (`None`: no phones).
    pub fn costs(&self, transcript: &str) -> Option<Costs> {
        let heard = self.lexicon.phones(transcript);
        if heard.is_empty() {
            return None;
        }
        let n = heard.len() as f32;
        let stop = self.stop_in(&heard);
        let mut directions: Vec<(Command, f32)> = self
            .phrases
            .iter()
            .filter(|(c, _)| *c != Command::Stop)
            .map(|(c, ps)| (*c, aligned(&heard, ps, &self.fillers) / n))
            .collect();
        directions.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (nearest, cost) = *directions.first()?;
        Some(Costs {
            stop,
            nearest,
            cost,
            runner_up: directions.get(1).map_or(f32::INFINITY, |c| c.1),
        })
    }

    /// The command the costs read: a stop first (as the phrase table reads
    /// one anywhere), else the nearest direction if near enough and nearer
    /// than any other.
    pub fn read(&self, costs: &Costs) -> Option<Command> {
        if costs.stop <= self.stop_max_cost {
            return Some(Command::Stop);
        }
        (costs.cost <= self.max_cost && costs.runner_up > costs.cost).then_some(costs.nearest)
    }
}

/// The cheapest alignment of `heard` with a stop phrase anywhere in it
/// (the phones around it free).
fn spotted(heard: &[Phone], phrase: &[Phone]) -> f32 {
    // d[j]: the cost of the phrase's first j phones ending at this phone.
    let mut d: Vec<f32> = (0..=phrase.len()).map(|j| j as f32 * GAP).collect();
    let mut best = d[phrase.len()];
    for &h in heard {
        let mut next = vec![0.0; phrase.len() + 1]; // the phrase may start here
        for j in 1..=phrase.len() {
            next[j] = (d[j - 1] + substitution(h, phrase[j - 1]))
                .min(d[j] + GAP)
                .min(next[j - 1] + GAP);
        }
        d = next;
        best = best.min(d[phrase.len()]);
    }
    best
}

/// The cheapest alignment of all of `heard` with a row of units, each one
/// of `phrases` or a filler, at least one a phrase (an edit distance over
/// the grammar's automaton).
fn aligned(heard: &[Phone], phrases: &[Vec<Phone>], fillers: &[Vec<Phone>]) -> f32 {
    let units: Vec<(&[Phone], bool)> = phrases
        .iter()
        .map(|p| (p.as_slice(), true))
        .chain(fillers.iter().map(|f| (f.as_slice(), false)))
        .collect();
    // State: (unit, position in it, a phrase seen yet), and the boundary
    // between units (index `boundary(h)`).
    let offsets: Vec<usize> = units
        .iter()
        .scan(0, |o, (u, _)| {
            let at = *o;
            *o += u.len() + 1;
            Some(at)
        })
        .collect();
    let width: usize = units.iter().map(|(u, _)| u.len() + 1).sum();
    let at = |k: usize, j: usize, h: usize| h * width + offsets[k] + j;
    let boundary = |h: usize| 2 * width + h;
    let size = 2 * width + 2;
    let mut d = vec![f32::INFINITY; size];
    d[boundary(0)] = 0.0;
    let close = |d: &mut Vec<f32>| {
        for _ in 0..2 {
            for h in 0..2 {
                for (k, (u, is_phrase)) in units.iter().enumerate() {
                    d[at(k, 0, h)] = d[at(k, 0, h)].min(d[boundary(h)]);
                    for j in 0..u.len() {
                        d[at(k, j + 1, h)] = d[at(k, j + 1, h)].min(d[at(k, j, h)] + GAP);
                    }
                    let end = d[at(k, u.len(), h)];
                    let h2 = if *is_phrase { 1 } else { h };
                    d[boundary(h2)] = d[boundary(h2)].min(end);
                }
            }
        }
    };
    close(&mut d);
    for &p in heard {
        let mut next = vec![f32::INFINITY; size];
        for h in 0..2 {
            next[boundary(h)] = d[boundary(h)] + GAP;
            for (k, (u, _)) in units.iter().enumerate() {
                for j in 0..=u.len() {
                    let mut c = d[at(k, j, h)] + GAP; // a phone heard that is not said
                    if j > 0 {
                        c = c.min(d[at(k, j - 1, h)] + substitution(p, u[j - 1]));
                    }
                    next[at(k, j, h)] = c;
                }
            }
        }
        close(&mut next);
        d = next;
    }
    d[boundary(1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    const DICT: &str = "go G OW\nto T UW\nthe DH AH\nleft L EH F T\nright R AY T\n\
        straight S T R EY T\nstop S T AA P\nplease P L IY Z\nghost G OW S T\nraid R EY D\n\
        clean K L IY N\ntell T EH L\nyour Y AO R\nall AO L\nthen DH EH N\ni AY\nmy M AY\n\
        keys K IY Z\nback B AE K\nit IH T\nokay OW K EY\nnow N AW\nhello HH AH L OW\n\
        robot R OW B AA T\nlaughed L AE F T\nbrown B R AW N\n";

    fn reader() -> PhoneticReader {
        let mut v = Vocabulary::english();
        v.commands.retain(|c, _| *c != Command::Straight);
        v.commands.insert(
            Command::Straight,
            vec!["straight".into(), "go straight".into()],
        );
        PhoneticReader::new(Lexicon::parse(DICT), &v, 0.25, 0.25)
    }

    fn read(text: &str) -> Option<Command> {
        let r = reader();
        r.read(&r.costs(text)?)
    }

    #[test]
    fn a_command_misheard_as_other_words_is_read_by_its_sounds() {
        assert_eq!(read("Ghost raid."), Some(Command::Straight));
        assert_eq!(read("Laughed."), Some(Command::Left));
        assert_eq!(read("Tell your left"), Some(Command::Left));
        assert_eq!(read("Right clean"), Some(Command::Right));
        assert_eq!(read("Ghost raid, ghost raid."), Some(Command::Straight));
    }

    #[test]
    fn command_words_among_other_words_are_no_command() {
        assert_eq!(read("All right then."), None);
        assert_eq!(read("I left my keys"), None);
        assert_eq!(read("Hello robot"), None);
        assert_eq!(read("Okay"), None);
    }

    #[test]
    fn a_stop_anywhere_is_a_stop() {
        assert_eq!(read("okay stop it now"), Some(Command::Stop));
        assert_eq!(read("go left stop"), Some(Command::Stop));
    }

    #[test]
    fn a_word_the_dictionary_lacks_is_spelt_out() {
        let lex = Lexicon::parse(DICT);
        assert_eq!(lex.phones("raide"), lex.phones("raid"));
        assert_eq!(lex.phones("ghost-raid"), lex.phones("ghost raid"));
        assert_eq!(spell("lleft"), lex.phones("left"));
    }

    #[test]
    fn stress_marks_and_variants_are_read() {
        let lex = Lexicon::parse("read R IY1 D\nread(2) R EH1 D\n");
        assert_eq!(lex.len(), 1);
        assert_eq!(
            lex.phones("read"),
            vec![
                phone("R").unwrap(),
                phone("IY").unwrap(),
                phone("D").unwrap()
            ]
        );
    }
}
