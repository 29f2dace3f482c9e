//! The blimps of a lab (`deploy/lab/multi/blimps.toml`): their ids, the
//! names people call them by, and where the simulator starts them.

use hint_msgs::BlimpId;
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum RosterError {
    #[error(transparent)]
    Config(#[from] crate::ConfigError),
    #[error("in {path}: blimp {index}: {why}")]
    Invalid {
        path: String,
        index: usize,
        why: String,
    },
}

/// One `[[blimp]]` of the roster file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct BlimpEntry {
    id: String,
    /// Words that name it in speech ("two", "blue"); the id when absent.
    #[serde(default)]
    names: Vec<String>,
    /// Simulation only: start pose `[x_m, y_m, heading_deg]`.
    #[serde(default)]
    start: Option<[f64; 3]>,
    /// Real lab only: the OptiTrack rigid body id that tracks it.
    #[serde(default)]
    rigid_body: Option<i32>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RosterFile {
    blimp: Vec<BlimpEntry>,
}

/// One blimp of the lab.
#[derive(Debug, Clone, PartialEq)]
pub struct RosterBlimp {
    pub id: BlimpId,
    /// Lowercase spoken names, at least one.
    pub names: Vec<String>,
    /// `(x, y, heading_rad)`, if the file gives one.
    pub start: Option<(f64, f64, f64)>,
    pub rigid_body: Option<i32>,
}

/// Every blimp of the lab, in file order. A lab without a roster file
/// flies one blimp, [`hint_msgs::DEFAULT_BLIMP`].
#[derive(Debug, Clone, PartialEq)]
pub struct Roster {
    pub blimps: Vec<RosterBlimp>,
}

impl Default for Roster {
    fn default() -> Self {
        Self::single(BlimpId::default_blimp())
    }
}

impl Roster {
    pub fn single(id: BlimpId) -> Self {
        Self {
            blimps: vec![RosterBlimp {
                names: vec![id.as_str().to_string()],
                id,
                start: None,
                rigid_body: None,
            }],
        }
    }

    /// The roster in `path`, or the one-blimp roster when `None`.
    pub fn load_or_single(path: Option<&Path>) -> Result<Self, RosterError> {
        match path {
            Some(p) => Self::load(p),
            None => Ok(Self::default()),
        }
    }

    pub fn load(path: &Path) -> Result<Self, RosterError> {
        let file: RosterFile = crate::load_toml(path)?;
        Self::from_entries(file.blimp, &path.display().to_string())
    }

    /// From TOML text (for tests and tools that embed a roster).
    pub fn parse(text: &str) -> Result<Self, RosterError> {
        let file: RosterFile =
            crate::parse_toml(text).map_err(|message| crate::ConfigError::Parse {
                path: "<roster>".into(),
                message,
            })?;
        Self::from_entries(file.blimp, "<roster>")
    }

    fn from_entries(entries: Vec<BlimpEntry>, path: &str) -> Result<Self, RosterError> {
        let invalid = |index: usize, why: String| RosterError::Invalid {
            path: path.to_string(),
            index: index + 1,
            why,
        };
        if entries.is_empty() {
            return Err(invalid(0, "the roster lists no `[[blimp]]`".into()));
        }
        let mut blimps: Vec<RosterBlimp> = Vec::new();
        for (i, e) in entries.into_iter().enumerate() {
            let id = BlimpId::new(&e.id).map_err(|err| invalid(i, format!("`id`: {err}")))?;
            let mut names: Vec<String> = if e.names.is_empty() {
                vec![id.as_str().to_string()]
            } else {
                e.names.iter().map(|n| n.trim().to_lowercase()).collect()
            };
            names.dedup();
            if names
                .iter()
                .any(|n| n.is_empty() || n.contains(char::is_whitespace))
            {
                return Err(invalid(i, "`names`: each name is one word".into()));
            }
            if let Some([x, y, h]) = e.start {
                if !(x.is_finite() && y.is_finite() && h.is_finite()) {
                    return Err(invalid(
                        i,
                        "`start` must be finite [x_m, y_m, heading_deg]".into(),
                    ));
                }
            }
            for other in &blimps {
                if other.id == id {
                    return Err(invalid(i, format!("`id` {id} is listed twice")));
                }
                if let Some(n) = names.iter().find(|n| other.names.contains(n)) {
                    return Err(invalid(
                        i,
                        format!("`names`: {n:?} also names blimp {}", other.id),
                    ));
                }
                if e.rigid_body.is_some() && other.rigid_body == e.rigid_body {
                    return Err(invalid(i, "`rigid_body` is listed twice".into()));
                }
            }
            blimps.push(RosterBlimp {
                id,
                names,
                start: e.start.map(|[x, y, h]| (x, y, h.to_radians())),
                rigid_body: e.rigid_body,
            });
        }
        Ok(Self { blimps })
    }

    pub fn ids(&self) -> impl Iterator<Item = &BlimpId> {
        self.blimps.iter().map(|b| &b.id)
    }

    pub fn get(&self, id: &BlimpId) -> Option<&RosterBlimp> {
        self.blimps.iter().find(|b| &b.id == id)
    }

    /// The blimp a spoken word names, if any.
    pub fn named(&self, word: &str) -> Option<&BlimpId> {
        let word = word.to_lowercase();
        self.blimps
            .iter()
            .find(|b| b.names.contains(&word))
            .map(|b| &b.id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const THREE: &str = r#"
[[blimp]]
id = "one"
start = [0.0, 0.0, 90.0]
[[blimp]]
id = "two"
names = ["two", "Blue"]
[[blimp]]
id = "three"
"#;

    #[test]
    fn names_default_to_the_id_and_are_lowercase() {
        let r = Roster::parse(THREE).unwrap();
        assert_eq!(r.blimps.len(), 3);
        assert_eq!(r.named("one").map(BlimpId::as_str), Some("one"));
        assert_eq!(r.named("blue").map(BlimpId::as_str), Some("two"));
        assert_eq!(r.named("BLUE").map(BlimpId::as_str), Some("two"));
        assert_eq!(r.named("four"), None);
        let (_, _, h) = r.blimps[0].start.unwrap();
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn a_bad_roster_names_the_blimp_and_the_field() {
        let e = Roster::parse("[[blimp]]\nid = \"Two\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("blimp 1") && e.contains("`id`"), "{e}");
        let e = Roster::parse("[[blimp]]\nid = \"a\"\n[[blimp]]\nid = \"b\"\nnames = [\"a\"]")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("blimp 2") && e.contains("also names blimp a"),
            "{e}"
        );
        let e = Roster::parse("[[blimp]]\nid = \"a\"\nspeed = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("speed"), "{e}");
        assert!(Roster::parse("blimp = []").is_err());
    }

    #[test]
    fn no_file_is_one_blimp() {
        let r = Roster::load_or_single(None).unwrap();
        assert_eq!(r.ids().map(BlimpId::as_str).collect::<Vec<_>>(), ["one"]);
    }
}
