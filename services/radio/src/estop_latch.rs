//! The e-stop latch: an engaged emergency stop kept in a file, so that a
//! radio restarted after a crash (or kill -9, or a supervisor restart) comes
//! back stopped. Without it the restarted radio would learn of the e-stop
//! only from a live publisher's history; `hint-radio estop` leaves after
//! 300 ms, so its engage would be forgotten and the blimp would fly again.
//!
//! The file exists while the e-stop is engaged and is removed on reset. A
//! file that exists but cannot be read or parsed counts as engaged: a latch
//! fails safe.

use std::path::{Path, PathBuf};

/// What the latch file says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Latched {
    Released,
    Engaged { requester: String, reason: String },
}

#[derive(Debug, thiserror::Error)]
#[error("e-stop latch {}: {source}", path.display())]
pub struct LatchError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// The latch file of one radio (one per blimp: each radio has its own).
#[derive(Debug, Clone)]
pub struct EStopLatch {
    path: PathBuf,
}

const ENGAGED: &str = "engaged";

impl EStopLatch {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self { path: path.into() }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The latched state; an unreadable or garbled file is engaged.
    pub fn read(&self) -> Latched {
        match std::fs::read_to_string(&self.path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Latched::Released,
            Err(e) => Latched::Engaged {
                requester: "?".into(),
                reason: format!("latch file unreadable ({e})"),
            },
            Ok(text) => {
                let mut lines = text.lines();
                if lines.next() != Some(ENGAGED) {
                    return Latched::Engaged {
                        requester: "?".into(),
                        reason: "latch file garbled".into(),
                    };
                }
                let mut field = |key: &str| {
                    lines
                        .next()
                        .and_then(|l| l.strip_prefix(key))
                        .unwrap_or("?")
                        .to_string()
                };
                let requester = field("requester=");
                let reason = field("reason=");
                Latched::Engaged { requester, reason }
            }
        }
    }

    /// Latch an engaged e-stop. Written atomically, so a crash mid-write
    /// never leaves a half file (which would read as engaged anyway, but
    /// without who and why).
    pub fn engage(&self, requester: &str, reason: &str) -> Result<(), LatchError> {
        let err = |source| LatchError {
            path: self.path.clone(),
            source,
        };
        let one_line = |s: &str| s.replace(['\n', '\r'], " ");
        let text = format!(
            "{ENGAGED}\nrequester={}\nreason={}\n",
            one_line(requester),
            one_line(reason)
        );
        hint_runtime::write_atomically(&self.path, text.as_bytes()).map_err(err)
    }

    /// Release the latch (nothing to do if it was not engaged).
    pub fn release(&self) -> Result<(), LatchError> {
        match std::fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(LatchError {
                path: self.path.clone(),
                source: e,
            }),
            _ => Ok(()),
        }
    }
}

/// `hint-radio estop [--reset]`: latches (or releases) `latch`, then tells
/// every radio on the bus, and stays 300 ms so late subscribers get it.
pub fn send_estop(
    bus: &hint_bus::Bus,
    reset: bool,
    reason: &str,
    latch: Option<&EStopLatch>,
) -> anyhow::Result<()> {
    use hint_msgs::{topics, EStop};
    if let Some(latch) = latch {
        if reset {
            latch.release()?;
        } else {
            latch.engage("hint-radio estop", reason)?;
        }
    }
    let msg = if reset {
        EStop::reset("hint-radio estop", reason)?
    } else {
        EStop::engage("hint-radio estop", reason)?
    };
    let publisher = bus.publisher(&topics::ESTOP)?;
    publisher.publish(msg)?;
    // Stay a moment so late subscribers get it from history, then leave.
    std::thread::sleep(std::time::Duration::from_millis(300));
    tracing::info!(reset, reason, "e-stop message sent");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hint-latch-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn engaged_is_read_back_with_who_and_why_and_released_is_gone() {
        let dir = scratch("roundtrip");
        let latch = EStopLatch::new(dir.join("radio.estop"));
        assert_eq!(latch.read(), Latched::Released);
        latch
            .engage("hint-monitor", "blimp near\nthe lamp")
            .unwrap();
        assert_eq!(
            latch.read(),
            Latched::Engaged {
                requester: "hint-monitor".into(),
                reason: "blimp near the lamp".into()
            }
        );
        latch.release().unwrap();
        assert_eq!(latch.read(), Latched::Released);
        assert!(!latch.path().exists());
        latch.release().expect("releasing twice is fine");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_garbled_or_unreadable_latch_is_engaged() {
        let dir = scratch("garbled");
        let latch = EStopLatch::new(dir.join("radio.estop"));
        std::fs::write(latch.path(), "\u{0}\u{1}junk").unwrap();
        assert!(
            matches!(latch.read(), Latched::Engaged { reason, .. } if reason.contains("garbled"))
        );
        // A directory where the file should be: unreadable, so engaged.
        let odd = EStopLatch::new(&dir);
        assert!(
            matches!(odd.read(), Latched::Engaged { reason, .. } if reason.contains("unreadable"))
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn its_folder_is_made_and_a_latch_that_cannot_be_written_names_its_path() {
        let dir = scratch("folder");
        let latch = EStopLatch::new(dir.join("state/radio.estop"));
        latch.engage("cli", "test").unwrap();
        assert!(matches!(latch.read(), Latched::Engaged { .. }));
        // A file where the folder should be.
        std::fs::write(dir.join("plain"), "").unwrap();
        let path = dir.join("plain/radio.estop");
        let e = EStopLatch::new(&path).engage("cli", "test").unwrap_err();
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
