//! Transcript → command: the per-language phrase table.
//!
//! A command is said in a phrase ("left", "go to the left", "to your
//! left"), and a transcript is a command if it is made of the config's
//! phrases for one command, in any number ("go right, go right"), with
//! filler words around or between them ("left please", "okay stop"). A
//! command word anywhere else is no command: "all right then" and "I left
//! my keys" hold "right" and "left" but not in a phrase's place.
//!
//! "Stop" is a safety word: a stop phrase anywhere in the transcript, among
//! any other words, is a stop ("stop right there" too): a false stop costs
//! a pause, a missed one a collision.
//!
//! In a lab of several blimps the first word may name one: "two, go left"
//! is left for blimp two (the `[vocabulary.blimps]` table, or the roster's
//! names). Without a name the cue is for whichever blimp `hint-attention`
//! says the person is attending to.

use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};

/// What a person can say.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Command {
    Straight,
    Right,
    Left,
    Back,
    /// Halts the blimp: an e-stop through the radio's zero-velocity path.
    Stop,
}

impl Command {
    /// The direction in the command frame ((1,0) forward, (0,1) right);
    /// `None` for stop, which is not a direction.
    pub fn direction(self) -> Option<[f64; 2]> {
        match self {
            Command::Straight => Some([1.0, 0.0]),
            Command::Right => Some([0.0, 1.0]),
            Command::Left => Some([0.0, -1.0]),
            Command::Back => Some([-1.0, 0.0]),
            Command::Stop => None,
        }
    }

    pub const ALL: [Command; 5] = [
        Command::Straight,
        Command::Right,
        Command::Left,
        Command::Back,
        Command::Stop,
    ];

    /// The command [`Command::name`] names.
    pub fn from_name(name: &str) -> Option<Command> {
        Command::ALL.into_iter().find(|c| c.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            Command::Straight => "straight",
            Command::Right => "right",
            Command::Left => "left",
            Command::Back => "back",
            Command::Stop => "stop",
        }
    }
}

/// One language's phrases (the `[vocabulary]` table of a voice config).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vocabulary {
    /// For logs and the decoder label ("en", "ko").
    pub language: String,
    /// Words that may stand before, after or between phrases without
    /// changing them ("please", "okay", "now"). None may be a phrase's word.
    #[serde(default)]
    pub fillers: Vec<String>,
    /// Command → the phrases that mean it ("left", "go left", "to your left").
    pub commands: BTreeMap<Command, Vec<String>>,
    /// Blimp id → the words that name it in this language ("two", "둘").
    /// A name may only come first.
    #[serde(default)]
    pub blimps: BTreeMap<String, Vec<String>>,
}

/// A command, and the blimp it names (its id) if it names one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Utterance {
    pub addressee: Option<String>,
    pub command: Command,
}

/// Why a transcript is not a command (logged, then dropped).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotACommand {
    Empty,
    /// A word of no phrase and no filler, and no command word in the transcript.
    UnknownWord(String),
    /// Only fillers (or a blimp's name).
    NoCommandWord,
    /// A command word, but not in a phrase's place ("all right then").
    OutOfPlace(String),
    Ambiguous(Command, Command),
}

impl std::fmt::Display for NotACommand {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotACommand::Empty => write!(f, "nothing heard"),
            NotACommand::UnknownWord(w) => write!(f, "unknown word {w:?}"),
            NotACommand::NoCommandWord => write!(f, "no command word"),
            NotACommand::OutOfPlace(w) => write!(f, "{w:?} is not in a command phrase"),
            NotACommand::Ambiguous(a, b) => write!(f, "both {} and {}", a.name(), b.name()),
        }
    }
}

/// The built-in English phrases: carrier phrases and short forms people use.
const ENGLISH: &[(Command, &[&str])] = &[
    (
        Command::Left,
        &[
            "left",
            "go left",
            "go to the left",
            "to the left",
            "to your left",
            "turn left",
            "move left",
            "a bit left",
            "a bit to the left",
            "a little left",
            "a little to the left",
            "left a bit",
            "slightly left",
            "move to the left",
            "turn to the left",
            "move to your left",
            "turn to your left",
            "go left a bit",
            "go left a little",
            "left a little",
            "a little bit left",
            "a little bit to the left",
            "go a bit left",
            "go a little left",
        ],
    ),
    (
        Command::Right,
        &[
            "right",
            "go right",
            "go to the right",
            "to the right",
            "to your right",
            "turn right",
            "move right",
            "a bit right",
            "a bit to the right",
            "a little right",
            "a little to the right",
            "right a bit",
            "slightly right",
            "move to the right",
            "turn to the right",
            "move to your right",
            "turn to your right",
            "go right a bit",
            "go right a little",
            "right a little",
            "a little bit right",
            "a little bit to the right",
            "go a bit right",
            "go a little right",
        ],
    ),
    (
        Command::Straight,
        &[
            "straight",
            "go straight",
            "straight ahead",
            "straight on",
            "keep going straight",
            "forward",
            "go forward",
            "move forward",
            "forwards",
            "go forwards",
            "go straight ahead",
            "go straight on",
            "move ahead",
            "keep going forward",
        ],
    ),
    (
        Command::Back,
        &[
            "back",
            "go back",
            "move back",
            "come back",
            "a bit back",
            "backward",
            "backwards",
            "go backwards",
            "go backward",
            "move backward",
            "back up",
            // The hint is a direction in the heading frame: the way back.
            "turn around",
            "move backwards",
            "go back a bit",
            "back a bit",
            "a little back",
            "reverse",
        ],
    ),
    (Command::Stop, &["stop", "stop it"]),
];

impl Vocabulary {
    /// The built-in English vocabulary.
    pub fn english() -> Self {
        Self {
            language: "en".into(),
            fillers: [
                "please", "okay", "now", "can", "could", "would", "you", "just", "hey", "no",
            ]
            .iter()
            .map(|w| w.to_string())
            .collect(),
            commands: ENGLISH
                .iter()
                .map(|(c, ps)| (*c, ps.iter().map(|p| p.to_string()).collect()))
                .collect(),
            blimps: BTreeMap::new(),
        }
    }

    /// Adds names for blimps this vocabulary does not name yet (the lab
    /// roster's spoken names).
    pub fn name_blimps<'a>(&mut self, names: impl IntoIterator<Item = (&'a str, &'a [String])>) {
        for (id, words) in names {
            self.blimps
                .entry(id.to_string())
                .or_insert_with(|| words.to_vec());
        }
    }

    fn blimp_named(&self, word: &str) -> Option<&str> {
        self.blimps
            .iter()
            .find(|(_, ws)| ws.iter().any(|w| normalise(w) == word))
            .map(|(id, _)| id.as_str())
    }

    #[cfg_attr(
        not(any(feature = "pocketsphinx", feature = "vosk", feature = "moonshine")),
        allow(dead_code)
    )]
    fn name_words(&self) -> Vec<String> {
        self.blimps
            .values()
            .flatten()
            .map(|w| normalise(w))
            .collect()
    }

    /// Every phrase, normalised and split into words, with its command.
    fn table(&self) -> Vec<(Vec<String>, Command)> {
        self.commands
            .iter()
            .flat_map(|(c, ps)| {
                ps.iter().map(move |p| {
                    (
                        normalise(p)
                            .split_whitespace()
                            .map(str::to_string)
                            .collect(),
                        *c,
                    )
                })
            })
            .collect()
    }

    fn fillers_normalised(&self) -> BTreeSet<String> {
        self.fillers.iter().map(|f| normalise(f)).collect()
    }

    /// Every word of every phrase.
    pub fn phrase_words(&self) -> BTreeSet<String> {
        self.table().into_iter().flat_map(|(ws, _)| ws).collect()
    }

    /// How many words of the transcript are in no phrase and no filler
    /// (in a grammar decoder's answer: its garbage words).
    #[cfg_attr(
        not(all(feature = "moonshine", feature = "pocketsphinx")),
        allow(dead_code)
    )]
    pub fn words_outside(&self, transcript: &str) -> usize {
        let (words, fillers) = (self.phrase_words(), self.fillers_normalised());
        normalise(transcript)
            .split_whitespace()
            .filter(|w| !words.contains(*w) && !fillers.contains(*w))
            .count()
    }

    /// The words that carry a command: in some phrase of one command and in
    /// no phrase of another ("left", "stop"; not "go", "to", "the").
    pub fn command_words(&self) -> BTreeSet<String> {
        let mut meaning: BTreeMap<String, BTreeSet<Command>> = BTreeMap::new();
        for (ws, c) in self.table() {
            for w in ws {
                meaning.entry(w).or_default().insert(c);
            }
        }
        let shared: BTreeSet<String> = meaning
            .iter()
            .filter(|(_, cs)| cs.len() > 1)
            .map(|(w, _)| w.clone())
            .collect();
        self.table()
            .into_iter()
            .flat_map(|(ws, _)| ws)
            .filter(|w| !shared.contains(w))
            .collect()
    }

    /// Checks that no phrase means two things, none is empty, and each
    /// command has a word of its own.
    pub fn validate(&self) -> Result<(), String> {
        let mut seen: BTreeMap<Vec<String>, Command> = BTreeMap::new();
        for (ws, cmd) in self.table() {
            if ws.is_empty() {
                return Err(format!("command {}: an empty phrase", cmd.name()));
            }
            if let Some(other) = seen.insert(ws.clone(), cmd) {
                if other != cmd {
                    return Err(format!(
                        "{:?} means both {} and {}",
                        ws.join(" "),
                        other.name(),
                        cmd.name()
                    ));
                }
            }
        }
        if seen.is_empty() {
            return Err("the vocabulary has no command phrases".into());
        }
        let own = self.command_words();
        for (ws, cmd) in self.table() {
            if !ws.iter().any(|w| own.contains(w)) {
                return Err(format!(
                    "command {}: {:?} has no word of its own (every word is in another command's phrase)",
                    cmd.name(),
                    ws.join(" ")
                ));
            }
        }
        let words = self.phrase_words();
        let fillers = self.fillers_normalised();
        for f in &fillers {
            if f.is_empty() || f.contains(' ') {
                return Err(format!("filler {f:?} is not one word"));
            }
            if words.contains(f) {
                return Err(format!("filler {f:?} is also a phrase's word"));
            }
        }
        let mut names: BTreeMap<String, &str> = BTreeMap::new();
        for (id, ws) in &self.blimps {
            if hint_msgs::BlimpId::new(id).is_err() {
                return Err(format!("blimps: {id:?} is not a blimp id"));
            }
            for w in ws {
                let w = normalise(w);
                if w.is_empty() || w.contains(' ') {
                    return Err(format!("blimp {id}: {w:?} is not one word"));
                }
                if words.contains(&w) || fillers.contains(&w) {
                    return Err(format!(
                        "blimp {id}: {w:?} is also a phrase's word or a filler"
                    ));
                }
                if let Some(other) = names.insert(w.clone(), id) {
                    return Err(format!("{w:?} names both blimp {other} and blimp {id}"));
                }
            }
        }
        Ok(())
    }

    /// A leading blimp name (the word as said) and the rest, normalised.
    #[cfg_attr(not(feature = "moonshine"), allow(dead_code))]
    pub fn split_addressee(&self, transcript: &str) -> (Option<String>, String) {
        let text = normalise(transcript);
        match text.split_once(' ') {
            Some((first, rest)) if self.blimp_named(first).is_some() => {
                (Some(first.to_string()), rest.to_string())
            }
            _ => (None, text),
        }
    }

    /// The command alone (a leading blimp name is allowed and ignored).
    pub fn classify(&self, transcript: &str) -> Result<Command, NotACommand> {
        self.parse(transcript).map(|u| u.command)
    }

    /// The command and the blimp it names.
    pub fn parse(&self, transcript: &str) -> Result<Utterance, NotACommand> {
        let text = normalise(transcript);
        let mut words: Vec<&str> = text.split_whitespace().collect();
        let addressee = words
            .first()
            .and_then(|w| self.blimp_named(w))
            .map(str::to_string);
        if addressee.is_some() {
            words.remove(0);
        }
        if words.is_empty() {
            return Err(if addressee.is_some() {
                NotACommand::NoCommandWord
            } else {
                NotACommand::Empty
            });
        }
        let table = self.table();
        let at = |i: usize, ws: &[String]| {
            words.len() >= i + ws.len() && ws.iter().zip(&words[i..]).all(|(a, b)| a == b)
        };
        // The safety word first: a stop phrase anywhere is a stop.
        for i in 0..words.len() {
            if table.iter().any(|(ws, c)| *c == Command::Stop && at(i, ws)) {
                return Ok(Utterance {
                    addressee,
                    command: Command::Stop,
                });
            }
        }
        // reach[i]: the commands of the ways to read words[..i] as phrases
        // and fillers (None: no way).
        let fillers = self.fillers_normalised();
        let mut reach: Vec<Option<BTreeSet<Command>>> = vec![None; words.len() + 1];
        reach[0] = Some(BTreeSet::new());
        for i in 0..words.len() {
            let Some(before) = reach[i].clone() else {
                continue;
            };
            if fillers.contains(words[i]) {
                reach[i + 1]
                    .get_or_insert_with(BTreeSet::new)
                    .extend(&before);
            }
            for (ws, c) in &table {
                if at(i, ws) {
                    let r = reach[i + ws.len()].get_or_insert_with(BTreeSet::new);
                    r.extend(&before);
                    r.insert(*c);
                }
            }
        }
        match reach[words.len()]
            .as_ref()
            .map(|cs| cs.iter().copied().collect::<Vec<_>>())
        {
            Some(cs) if cs.len() == 1 => Ok(Utterance {
                addressee,
                command: cs[0],
            }),
            Some(cs) if cs.len() > 1 => Err(NotACommand::Ambiguous(cs[0], cs[1])),
            Some(_) => Err(NotACommand::NoCommandWord),
            None => {
                // A word that is a command on its own ("left"), here out of place.
                let alone: BTreeSet<String> = table
                    .iter()
                    .filter(|(ws, _)| ws.len() == 1)
                    .map(|(ws, _)| ws[0].clone())
                    .collect();
                Err(match words.iter().find(|w| alone.contains(**w)) {
                    Some(w) => NotACommand::OutOfPlace(w.to_string()),
                    None => {
                        let known = self.phrase_words();
                        match words
                            .iter()
                            .find(|w| !known.contains(**w) && !fillers.contains(**w))
                        {
                            Some(w) => NotACommand::UnknownWord(w.to_string()),
                            None => NotACommand::NoCommandWord,
                        }
                    }
                })
            }
        }
    }

    /// The command a transcript begins with, as the text that says it: a
    /// command's words of at least two (a carrier phrase, "go forward",
    /// "turn left at"), then words of no command ("ten meters", "at the
    /// door"). People add where and how far; the robot takes the direction.
    /// One word does not lead ("right now I am busy"), a command word after
    /// the lead makes it no command ("go right, no, left"), and a stop
    /// anywhere is a stop already (`parse`).
    pub fn leading_command(&self, transcript: &str) -> Option<(Command, String)> {
        let text = normalise(transcript);
        let words: Vec<&str> = text.split_whitespace().collect();
        let command_words = self.command_words();
        let fillers = self.fillers_normalised();
        (1..words.len()).rev().find_map(|i| {
            let (lead, tail) = words.split_at(i);
            let said = lead.iter().filter(|w| !fillers.contains(**w)).count();
            if said < 2 || tail.iter().any(|w| command_words.contains(*w)) {
                return None;
            }
            let lead = lead.join(" ");
            match self.classify(&lead) {
                Ok(c) if c != Command::Stop => Some((c, lead)),
                _ => None,
            }
        })
    }

    /// Every phrase alone, each also after each blimp name ("two go right").
    #[cfg_attr(not(any(feature = "pocketsphinx", feature = "vosk")), allow(dead_code))]
    pub fn phrases(&self) -> Vec<String> {
        let bare: Vec<String> = self
            .table()
            .into_iter()
            .map(|(ws, _)| ws.join(" "))
            .collect();
        let mut out = bare.clone();
        for name in self.name_words() {
            out.extend(bare.iter().map(|p| format!("{name} {p}")));
        }
        out
    }

    /// A JSGF grammar of the phrases, any number of them with fillers
    /// between (for PocketSphinx without a garbage path).
    #[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
    pub fn jsgf(&self) -> String {
        let mut alts: Vec<String> = self
            .table()
            .into_iter()
            .map(|(ws, _)| ws.join(" "))
            .collect();
        alts.extend(self.fillers_normalised());
        let names = self.name_words();
        let name = if names.is_empty() {
            String::new()
        } else {
            format!("[{}] ", names.join(" | "))
        };
        format!(
            "#JSGF V1.0;\ngrammar hint;\npublic <command> = {name}( {} )+;\n",
            alts.join(" | ")
        )
    }
}

/// Lower case, punctuation to spaces: what both engines and a keyboard give.
pub fn normalise(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_alphanumeric() || c.is_whitespace() || c == '\'' || c == '[' || c == ']' {
                c.to_lowercase().next().unwrap_or(c)
            } else {
                ' '
            }
        })
        .collect::<String>()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests;
