//! Helpers for hint-voice's binary tests: the built binaries, the clips,
//! a private bus domain, children killed on drop.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

pub fn voice_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_hint-voice"))
}

/// Another workspace binary, next to hint-voice (`cargo build --workspace --bins`).
pub fn workspace_bin(name: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os("HINT_BIN_DIR") {
        return PathBuf::from(dir).join(name);
    }
    let p = voice_bin().parent().unwrap().join(name);
    assert!(
        p.exists(),
        "{} not built: run `cargo build --workspace --bins` first",
        p.display()
    );
    p
}

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The folder `name` in the target dir, made (once: the scripts keep what
/// they made) by `tools/voice/SCRIPT ARGS… FOLDER`.
pub fn made_by(script: &str, args: &[&str], name: &str) -> PathBuf {
    let out = voice_bin().parent().unwrap().join(name);
    let status = Command::new("bash")
        .arg(repo_root().join("tools/voice").join(script))
        .args(args)
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .unwrap_or_else(|e| panic!("running tools/voice/{script}: {e}"));
    assert!(status.success(), "tools/voice/{script} failed");
    out
}

/// The espeak-ng clips, made once per target dir by tools/voice/clips.sh.
pub fn clips() -> PathBuf {
    made_by("clips.sh", &[], "voice-clips")
}

pub fn wavs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    v.sort();
    v
}

/// A domain of this test alone, swept when dropped and at exit.
pub use hint_service::testing::ScratchDomain;

/// A child process killed (SIGTERM, then SIGKILL) when dropped.
pub struct Proc(pub Child);

impl Proc {
    pub fn spawn(cmd: &mut Command) -> Self {
        Self(cmd.spawn().expect("spawning a binary under test"))
    }
    pub fn terminate(&mut self) {
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
    }
    pub fn wait_exit(&mut self, secs: u64) -> Option<std::process::ExitStatus> {
        let until = std::time::Instant::now() + std::time::Duration::from_secs(secs);
        while std::time::Instant::now() < until {
            if let Ok(Some(s)) = self.0.try_wait() {
                return Some(s);
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        None
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            self.terminate();
            if self.wait_exit(3).is_none() {
                let _ = self.0.kill();
                let _ = self.0.wait();
            }
        }
    }
}
