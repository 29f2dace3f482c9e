//! Who held the attention, kept in a file so a restarted router carries on.
//!
//! Without it, a router restarted after a crash would hold nobody, and in a
//! lab of several blimps every unaddressed cue ("left") would be dropped
//! until the person named or pushed a blimp again. With it, the restarted
//! router gives the next "left" to the blimp the person was talking to.
//!
//! A missing file is nobody. A garbled file, or one naming a blimp the
//! roster no longer lists, is also nobody (and the caller logs why): a lost
//! attention drops cues, a wrong one would fly the wrong blimp.

use hint_msgs::{AttentionReason, BlimpId};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The attention as saved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Held {
    pub blimp: BlimpId,
    pub reason: AttentionReason,
    /// `monotonic_ns()` of the interaction that gave it.
    pub since_ns: u64,
}

#[derive(Debug, Error)]
pub enum SavedError {
    #[error("attention file {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("attention file {}: {what}", path.display())]
    Garbled { path: PathBuf, what: String },
}

/// The router's attention file.
#[derive(Debug, Clone)]
pub struct AttentionFile {
    path: PathBuf,
}

fn reason_name(r: AttentionReason) -> &'static str {
    match r {
        AttentionReason::Nobody => "nobody",
        AttentionReason::Only => "only",
        AttentionReason::Named => "named",
        AttentionReason::Pushed => "pushed",
    }
}

fn reason_of(name: &str) -> Option<AttentionReason> {
    [
        AttentionReason::Nobody,
        AttentionReason::Only,
        AttentionReason::Named,
        AttentionReason::Pushed,
    ]
    .into_iter()
    .find(|r| reason_name(*r) == name)
}

impl AttentionFile {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn io(&self, source: std::io::Error) -> SavedError {
        SavedError::Io {
            path: self.path.clone(),
            source,
        }
    }

    /// The saved attention; `Ok(None)` if nobody held it (or no file).
    pub fn load(&self) -> Result<Option<Held>, SavedError> {
        let text = match std::fs::read_to_string(&self.path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(self.io(e)),
            Ok(t) => t,
        };
        let garbled = |what: String| SavedError::Garbled {
            path: self.path.clone(),
            what,
        };
        let (mut blimp, mut reason, mut since_ns) = (None, None, None);
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let Some((key, value)) = line.split_once('=') else {
                return Err(garbled(format!("`{line}` is not key=value")));
            };
            match key {
                "blimp" => {
                    blimp = Some(BlimpId::new(value).map_err(|e| garbled(format!("blimp: {e}")))?)
                }
                "reason" => {
                    reason =
                        Some(reason_of(value).ok_or_else(|| garbled(format!("reason `{value}`")))?)
                }
                "since_ns" => {
                    since_ns = Some(
                        value
                            .parse()
                            .map_err(|_| garbled(format!("since_ns `{value}`")))?,
                    )
                }
                other => return Err(garbled(format!("unknown key `{other}`"))),
            }
        }
        match (blimp, reason, since_ns) {
            (None, Some(AttentionReason::Nobody), _) => Ok(None),
            (Some(blimp), Some(reason), Some(since_ns)) if reason != AttentionReason::Nobody => {
                Ok(Some(Held {
                    blimp,
                    reason,
                    since_ns,
                }))
            }
            _ => Err(garbled("needs blimp, reason and since_ns".into())),
        }
    }

    /// Save `held` (atomically: a crash mid-write leaves the old state,
    /// never half of one).
    pub fn save(&self, held: Option<&Held>) -> Result<(), SavedError> {
        let text = match held {
            Some(h) => format!(
                "blimp={}\nreason={}\nsince_ns={}\n",
                h.blimp,
                reason_name(h.reason),
                h.since_ns
            ),
            None => "reason=nobody\n".to_string(),
        };
        hint_runtime::write_atomically(&self.path, text.as_bytes()).map_err(|e| self.io(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hint-attn-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_saved_holder_loads_back_and_nobody_is_none() {
        let dir = scratch("roundtrip");
        let file = AttentionFile::new(dir.join("state/attention"));
        assert!(file.load().unwrap().is_none(), "no file is nobody");
        let held = Held {
            blimp: BlimpId::new("two").unwrap(),
            reason: AttentionReason::Pushed,
            since_ns: 123_456,
        };
        file.save(Some(&held)).unwrap();
        assert_eq!(file.load().unwrap(), Some(held));
        file.save(None).unwrap();
        assert!(file.load().unwrap().is_none());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_garbled_file_is_an_error_naming_the_file_and_what_is_wrong() {
        let dir = scratch("garbled");
        std::fs::create_dir_all(&dir).unwrap();
        let file = AttentionFile::new(dir.join("attention"));
        for (text, what) in [
            ("blimp=two\nreason=waved\nsince_ns=1\n", "reason `waved`"),
            ("blimp=Two!\nreason=named\nsince_ns=1\n", "blimp"),
            (
                "blimp=two\nreason=named\n",
                "needs blimp, reason and since_ns",
            ),
            ("blimp=two\ncolour=red\n", "unknown key `colour`"),
            ("\u{0}junk", "not key=value"),
        ] {
            std::fs::write(file.path(), text).unwrap();
            let e = file.load().unwrap_err().to_string();
            assert!(e.contains("attention") && e.contains(what), "{text:?}: {e}");
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}
