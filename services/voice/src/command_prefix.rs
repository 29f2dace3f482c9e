//! Which texts can still become a command: the phrase table's grammar (one
//! command's phrases, any number, with fillers) read as a set of prefixes,
//! so a transcript model can be made to write only commands, one token at a
//! time (`decoder/moonshine.rs`'s constrained reading).

use crate::vocab::{Command, Vocabulary};
use std::collections::BTreeSet;

pub struct CommandPrefix {
    /// The grammar's units: a phrase's words and its command (`None`: a filler).
    units: Vec<(Vec<String>, Option<Command>)>,
    vocabulary: Vocabulary,
}

/// Where a reading of the words so far stands: inside a unit (at its next
/// word) or between units, and the command read so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct At {
    unit: Option<(usize, usize)>,
    command: Option<Command>,
}

impl CommandPrefix {
    pub fn new(vocabulary: &Vocabulary) -> Self {
        let words = |p: &str| -> Vec<String> {
            crate::vocab::normalise(p)
                .split_whitespace()
                .map(str::to_string)
                .collect()
        };
        let mut units: Vec<(Vec<String>, Option<Command>)> = vocabulary
            .commands
            .iter()
            .flat_map(|(c, ps)| ps.iter().map(move |p| (words(p), Some(*c))))
            .collect();
        units.extend(vocabulary.fillers.iter().map(|f| (words(f), None)));
        units.retain(|(w, _)| !w.is_empty());
        Self {
            units,
            vocabulary: vocabulary.clone(),
        }
    }

    /// Whether `text` (as a model writes it: any case, punctuation) can
    /// still be continued into a command.
    pub fn allows(&self, text: &str) -> bool {
        let lower = text.to_lowercase();
        if lower
            .chars()
            .any(|c| !(c.is_alphabetic() || c.is_whitespace() || ".,!?'-".contains(c)))
        {
            return false;
        }
        let spaced: String = lower
            .chars()
            .map(|c| {
                if c == '\'' || c.is_alphabetic() {
                    c
                } else {
                    ' '
                }
            })
            .collect();
        let ends_word = spaced.ends_with(' ') || spaced.is_empty();
        let mut words: Vec<&str> = spaced.split_whitespace().collect();
        let partial = if ends_word {
            ""
        } else {
            words.pop().unwrap_or("")
        };
        let mut states: BTreeSet<At> = BTreeSet::from([At {
            unit: None,
            command: None,
        }]);
        for w in words {
            states = states.iter().flat_map(|s| self.after(*s, w)).collect();
            if states.is_empty() {
                return false;
            }
        }
        partial.is_empty()
            || states
                .iter()
                .any(|s| self.next_words(*s).any(|n| n.starts_with(partial)))
    }

    /// Whether `text` is a whole command.
    pub fn complete(&self, text: &str) -> Option<Command> {
        self.vocabulary.classify(text).ok()
    }

    /// The readings after one more word.
    fn after(&self, s: At, word: &str) -> Vec<At> {
        let step = |u: usize, j: usize, command: Option<Command>| {
            let (ws, c) = &self.units[u];
            if ws.get(j).map(String::as_str) != Some(word) {
                return None;
            }
            let command = match (command, c) {
                (Some(a), Some(b)) if a != *b => return None,
                (a, b) => a.or(*b),
            };
            let unit = (j + 1 < ws.len()).then_some((u, j + 1));
            Some(At { unit, command })
        };
        match s.unit {
            Some((u, j)) => step(u, j, s.command).into_iter().collect(),
            None => (0..self.units.len())
                .filter_map(|u| step(u, 0, s.command))
                .collect(),
        }
    }

    /// The words that may come next.
    fn next_words(&self, s: At) -> Box<dyn Iterator<Item = &str> + '_> {
        match s.unit {
            Some((u, j)) => Box::new(std::iter::once(self.units[u].0[j].as_str())),
            None => Box::new(
                self.units
                    .iter()
                    .filter(move |(_, c)| s.command.is_none() || c.is_none() || *c == s.command)
                    .map(|(ws, _)| ws[0].as_str()),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prefix() -> CommandPrefix {
        CommandPrefix::new(&Vocabulary::english())
    }

    #[test]
    fn a_command_and_every_prefix_of_it_are_allowed() {
        let p = prefix();
        for text in [
            "",
            "G",
            "Go",
            "Go ",
            "Go to the le",
            "Go to the left",
            "Go left, go le",
            "Left please.",
        ] {
            assert!(p.allows(text), "{text:?}");
        }
        assert_eq!(p.complete("Go left, go left."), Some(Command::Left));
    }

    #[test]
    fn other_words_and_mixed_commands_are_not() {
        let p = prefix();
        for text in [
            "Gu",
            "Go lefty ",
            "I left",
            "Left right",
            "Go 2",
            "All right",
        ] {
            assert!(!p.allows(text), "{text:?}");
        }
        assert_eq!(p.complete("Go"), None);
    }
}
