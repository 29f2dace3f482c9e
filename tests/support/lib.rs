//! Helpers for tests that run HINT's built binaries.
//!
//! The binaries are built by `cargo build --workspace --bins` (the README's test
//! command does that first); tests find them next to their own executable.

pub mod lab;
pub mod python;
pub mod supervisor;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

/// The path of a workspace binary in the same profile as the running test.
pub fn bin(name: &str) -> PathBuf {
    if let Some(dir) = std::env::var_os("HINT_BIN_DIR") {
        return PathBuf::from(dir).join(name);
    }
    // target/<profile>/deps/<test-binary> -> target/<profile>/<name>
    let exe = std::env::current_exe().expect("test executable path");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test binary sits in target/<profile>/deps");
    let path = profile_dir.join(name);
    assert!(
        path.exists(),
        "{} not built: run `cargo build --workspace --bins` first (or set HINT_BIN_DIR)",
        path.display()
    );
    path
}

/// Runs `command` to its end and returns what it printed; panics, with its
/// stderr, when it cannot start or fails. `what` names it in the message.
pub fn output_ok(command: &mut Command, what: &str) -> std::process::Output {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("{what} does not start: {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The repository root (for deploy/ and ../shared/fixtures).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository root")
        .to_path_buf()
}

/// A child process driven line by line over its stdin and stdout.
pub struct LineProcess {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
}

impl LineProcess {
    pub fn spawn(command: &mut Command) -> Self {
        let mut child = command
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawning the binary under test");
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let stdin = child.stdin.take();
        Self {
            child,
            stdin,
            lines,
        }
    }

    pub fn send(&mut self, line: &str) {
        let stdin = self.stdin.as_mut().expect("stdin still open");
        writeln!(stdin, "{line}").expect("writing to the child");
        stdin.flush().expect("flushing to the child");
    }

    /// The next output line, waiting at most `timeout`.
    pub fn recv(&self, timeout: Duration) -> Option<String> {
        self.lines.recv_timeout(timeout).ok()
    }

    /// Send one line and wait for its answer (the child must answer each line).
    pub fn ask(&mut self, line: &str) -> serde_json::Value {
        self.send(line);
        let answer = self
            .recv(Duration::from_secs(20))
            .unwrap_or_else(|| panic!("no answer to {line}"));
        serde_json::from_str(&answer).unwrap_or_else(|e| panic!("bad JSON {answer}: {e}"))
    }

    /// Close stdin and wait for the child to exit.
    pub fn finish(mut self) -> std::process::ExitStatus {
        drop(self.stdin.take());
        self.child.wait().expect("waiting for the child")
    }
}

impl Drop for LineProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
