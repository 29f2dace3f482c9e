//! Transcript → command: the per-language keyword vocabulary.
//!
//! A transcript is a command only if every word in it is known (a command
//! word or a filler such as "go") and exactly one command word is in it:
//! "go right" is right, "go banana" and "left right" are nothing.
//!
//! In a lab of several blimps the first word may name one: "two, go left"
//! is left for blimp two (the `[vocabulary.blimps]` table, or the roster's
//! names). Without a name the cue is for whichever blimp `hint-attention`
//! says the person is attending to.

use serde::Deserialize;
use std::collections::BTreeMap;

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

/// One language's words (the `[vocabulary]` table of a voice config).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vocabulary {
    /// For logs and the decoder label ("en", "ko").
    pub language: String,
    /// Words allowed around a command ("go", "please").
    #[serde(default)]
    pub fillers: Vec<String>,
    /// Command → the words that mean it.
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
    UnknownWord(String),
    NoCommandWord,
    Ambiguous(Command, Command),
}

impl std::fmt::Display for NotACommand {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotACommand::Empty => write!(f, "nothing heard"),
            NotACommand::UnknownWord(w) => write!(f, "unknown word {w:?}"),
            NotACommand::NoCommandWord => write!(f, "no command word"),
            NotACommand::Ambiguous(a, b) => write!(f, "both {} and {}", a.name(), b.name()),
        }
    }
}

impl Vocabulary {
    /// The built-in English vocabulary.
    pub fn english() -> Self {
        let words = |ws: &[&str]| ws.iter().map(|w| w.to_string()).collect::<Vec<_>>();
        Self {
            language: "en".into(),
            fillers: words(&["go"]),
            commands: BTreeMap::from([
                (Command::Straight, words(&["straight", "forward"])),
                (Command::Right, words(&["right"])),
                (Command::Left, words(&["left"])),
                (Command::Back, words(&["back"])),
                (Command::Stop, words(&["stop"])),
            ]),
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

    fn name_words(&self) -> Vec<String> {
        self.blimps
            .values()
            .flatten()
            .map(|w| normalise(w))
            .collect()
    }

    /// Checks that no word means two things and none is empty.
    pub fn validate(&self) -> Result<(), String> {
        let mut seen: BTreeMap<String, Command> = BTreeMap::new();
        for (cmd, words) in &self.commands {
            for w in words {
                let w = normalise(w);
                if w.is_empty() || w.contains(' ') {
                    return Err(format!("command {}: {w:?} is not one word", cmd.name()));
                }
                if let Some(other) = seen.insert(w.clone(), *cmd) {
                    return Err(format!(
                        "{w:?} means both {} and {}",
                        other.name(),
                        cmd.name()
                    ));
                }
            }
        }
        if seen.is_empty() {
            return Err("the vocabulary has no command words".into());
        }
        let mut names: BTreeMap<String, &str> = BTreeMap::new();
        for (id, words) in &self.blimps {
            if hint_msgs::BlimpId::new(id).is_err() {
                return Err(format!("blimps: {id:?} is not a blimp id"));
            }
            for w in words {
                let w = normalise(w);
                if w.is_empty() || w.contains(' ') {
                    return Err(format!("blimp {id}: {w:?} is not one word"));
                }
                if seen.contains_key(&w) || self.fillers.iter().any(|f| normalise(f) == w) {
                    return Err(format!(
                        "blimp {id}: {w:?} is also a command word or filler"
                    ));
                }
                if let Some(other) = names.insert(w.clone(), id) {
                    return Err(format!("{w:?} names both blimp {other} and blimp {id}"));
                }
            }
        }
        for f in &self.fillers {
            if seen.contains_key(&normalise(f)) {
                return Err(format!("filler {f:?} is also a command word"));
            }
        }
        Ok(())
    }

    fn command_of(&self, word: &str) -> Option<Command> {
        self.commands
            .iter()
            .find(|(_, ws)| ws.iter().any(|w| normalise(w) == word))
            .map(|(c, _)| *c)
    }

    /// The command alone (a leading blimp name is allowed and ignored).
    pub fn classify(&self, transcript: &str) -> Result<Command, NotACommand> {
        self.parse(transcript).map(|u| u.command)
    }

    /// The command and the blimp it names.
    pub fn parse(&self, transcript: &str) -> Result<Utterance, NotACommand> {
        let text = normalise(transcript);
        let mut words = text.split_whitespace().peekable();
        let addressee = words
            .peek()
            .and_then(|w| self.blimp_named(w))
            .map(str::to_string);
        if addressee.is_some() {
            words.next();
        }
        let mut found: Option<Command> = None;
        let mut any = false;
        for word in words {
            any = true;
            if let Some(c) = self.command_of(word) {
                match found {
                    Some(f) if f != c => return Err(NotACommand::Ambiguous(f, c)),
                    _ => found = Some(c),
                }
            } else if !self.fillers.iter().any(|f| normalise(f) == word) {
                return Err(NotACommand::UnknownWord(word.to_string()));
            }
        }
        match (any, found) {
            (false, None) if addressee.is_some() => Err(NotACommand::NoCommandWord),
            (false, _) => Err(NotACommand::Empty),
            (true, None) => Err(NotACommand::NoCommandWord),
            (true, Some(command)) => Ok(Utterance { addressee, command }),
        }
    }

    /// Every phrase the grammar allows: each command word alone and after
    /// each filler ("right", "go right"), each also after each blimp name
    /// ("two go right").
    pub fn phrases(&self) -> Vec<String> {
        let mut out = Vec::new();
        for words in self.commands.values() {
            for w in words {
                out.push(normalise(w));
                for f in &self.fillers {
                    out.push(format!("{} {}", normalise(f), normalise(w)));
                }
            }
        }
        let bare = out.clone();
        for name in self.name_words() {
            out.extend(bare.iter().map(|p| format!("{name} {p}")));
        }
        out
    }

    /// The same phrases as a JSGF grammar (for PocketSphinx).
    pub fn jsgf(&self) -> String {
        let words: Vec<String> = self
            .commands
            .values()
            .flatten()
            .map(|w| normalise(w))
            .collect();
        let fillers: Vec<String> = self.fillers.iter().map(|f| normalise(f)).collect();
        let filler = if fillers.is_empty() {
            String::new()
        } else {
            format!("[{}] ", fillers.join(" | "))
        };
        let names = self.name_words();
        let name = if names.is_empty() {
            String::new()
        } else {
            format!("[{}] ", names.join(" | "))
        };
        format!(
            "#JSGF V1.0;\ngrammar hint;\npublic <command> = {name}{filler}( {} );\n",
            words.join(" | ")
        )
    }
}

impl Vocabulary {
    /// The command grammar with a garbage path beside it: one or more of
    /// `garbage`'s words, in any order. What that path wins is not a command.
    pub fn jsgf_with_garbage(&self, garbage: &[String], weight: f64) -> String {
        let commands = self.jsgf().replace("public <command>", "<command>");
        let words: Vec<String> = garbage
            .iter()
            .map(|w| normalise(w))
            .filter(|w| self.command_of(w).is_none())
            .collect();
        if words.is_empty() {
            return self.jsgf();
        }
        format!(
            "{commands}<garbage> = ( {} )+;\npublic <utterance> = /{}/ <command> | /1/ <garbage>;\n",
            words.join(" | "),
            1.0 / weight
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
mod tests {
    use super::*;

    fn korean() -> Vocabulary {
        hint_runtime::parse_toml(
            r#"
            language = "ko"
            [commands]
            left = ["왼쪽"]
            right = ["오른쪽"]
            straight = ["앞으로"]
            back = ["뒤로"]
            stop = ["정지"]
            "#,
        )
        .unwrap()
    }

    #[test]
    fn right_gives_the_command_frame_right() {
        let v = Vocabulary::english();
        assert_eq!(v.classify("go right"), Ok(Command::Right));
        assert_eq!(Command::Right.direction(), Some([0.0, 1.0]));
        assert_eq!(v.classify("Left!").unwrap().direction(), Some([0.0, -1.0]));
        assert_eq!(
            v.classify("go forward").unwrap().direction(),
            Some([1.0, 0.0])
        );
        assert_eq!(v.classify("back").unwrap().direction(), Some([-1.0, 0.0]));
    }

    #[test]
    fn unknown_words_are_dropped() {
        let v = Vocabulary::english();
        assert_eq!(
            v.classify("go banana"),
            Err(NotACommand::UnknownWord("banana".into()))
        );
        assert_eq!(
            v.classify("turn right please"),
            Err(NotACommand::UnknownWord("turn".into()))
        );
        assert_eq!(v.classify("go"), Err(NotACommand::NoCommandWord));
        assert_eq!(v.classify("  "), Err(NotACommand::Empty));
        assert_eq!(
            v.classify("left right"),
            Err(NotACommand::Ambiguous(Command::Left, Command::Right))
        );
        assert_eq!(
            v.classify("[unk]"),
            Err(NotACommand::UnknownWord("[unk]".into()))
        );
    }

    #[test]
    fn stop_is_a_command_without_a_direction() {
        let v = Vocabulary::english();
        assert_eq!(v.classify("stop"), Ok(Command::Stop));
        assert_eq!(Command::Stop.direction(), None);
    }

    #[test]
    fn korean_vocabulary_from_toml() {
        let v = korean();
        v.validate().unwrap();
        assert_eq!(v.classify("오른쪽"), Ok(Command::Right));
        assert_eq!(v.classify("정지"), Ok(Command::Stop));
        assert!(v.classify("안녕하세요").is_err());
    }

    #[test]
    fn an_unknown_vocabulary_key_is_refused() {
        let e = hint_runtime::parse_toml::<Vocabulary>(
            "language = \"en\"\nfilers = []\n[commands]\nleft = [\"left\"]",
        )
        .unwrap_err();
        assert!(e.contains("filers"), "{e}");
        let e = hint_runtime::parse_toml::<Vocabulary>(
            "language = \"en\"\n[commands]\nupward = [\"up\"]",
        )
        .unwrap_err();
        assert!(e.contains("upward"), "{e}");
    }

    #[test]
    fn a_word_with_two_meanings_is_refused() {
        let mut v = Vocabulary::english();
        v.commands.insert(Command::Back, vec!["right".into()]);
        assert!(v.validate().unwrap_err().contains("right"));
    }

    fn three_blimps() -> Vocabulary {
        let mut v = Vocabulary::english();
        let names = [
            ("one", vec!["one".to_string()]),
            ("two", vec!["two".into(), "blue".into()]),
            ("three", vec!["three".into()]),
        ];
        v.name_blimps(names.iter().map(|(id, w)| (*id, w.as_slice())));
        v.validate().unwrap();
        v
    }

    #[test]
    fn a_leading_name_addresses_a_blimp() {
        let v = three_blimps();
        let u = v.parse("Two, go left").unwrap();
        assert_eq!(
            (u.addressee.as_deref(), u.command),
            (Some("two"), Command::Left)
        );
        assert_eq!(
            v.parse("blue right").unwrap().addressee.as_deref(),
            Some("two")
        );
        assert_eq!(v.parse("go left").unwrap().addressee, None);
        assert_eq!(v.classify("three stop"), Ok(Command::Stop));
        // A name elsewhere, or a name alone, is not a command.
        assert_eq!(
            v.parse("go left two"),
            Err(NotACommand::UnknownWord("two".into()))
        );
        assert_eq!(v.parse("two"), Err(NotACommand::NoCommandWord));
        assert!(v.phrases().contains(&"two go right".to_string()));
        assert!(
            v.jsgf().contains("[one | three | two | blue] [go] ("),
            "{}",
            v.jsgf()
        );
    }

    #[test]
    fn a_blimp_name_that_is_a_command_word_or_names_two_blimps_is_refused() {
        let mut v = Vocabulary::english();
        v.blimps.insert("one".into(), vec!["left".into()]);
        assert!(v.validate().unwrap_err().contains("left"));
        let mut v = Vocabulary::english();
        v.blimps.insert("one".into(), vec!["uno".into()]);
        v.blimps.insert("two".into(), vec!["uno".into()]);
        assert!(v.validate().unwrap_err().contains("both"));
        let mut v = Vocabulary::english();
        v.blimps.insert("Not An Id".into(), vec!["x".into()]);
        assert!(v.validate().is_err());
    }

    #[test]
    fn the_grammar_holds_every_phrase() {
        let v = Vocabulary::english();
        assert!(v.phrases().contains(&"go straight".to_string()));
        assert!(v.phrases().contains(&"stop".to_string()));
        let g = v.jsgf();
        assert!(g.contains("public <command> = [go] ("), "{g}");
        assert!(g.contains("forward"));
    }
}
