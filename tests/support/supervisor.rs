//! Talking to a test's supervisord, and the one-lab-at-a-time lock, for
//! every test that runs services under supervisord (this crate's lab, the
//! tools' lab tests, the bridge's two hosts).

use crate::lab::wait_until;
use crate::python::python_module;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

/// `supervisorctl` against one supervisord's unix socket.
#[derive(Debug, Clone)]
pub struct Supervisorctl {
    socket: PathBuf,
}

impl Supervisorctl {
    pub fn new(socket: PathBuf) -> Self {
        Self { socket }
    }

    /// `supervisorctl <args>`: (success, stdout).
    pub fn ctl(&self, args: &[&str]) -> (bool, String) {
        let out = python_module("supervisor.supervisorctl")
            .arg("-s")
            .arg(format!("unix://{}", self.socket.display()))
            .args(args)
            .stdin(Stdio::null())
            .output()
            .expect("running supervisorctl");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    }

    /// supervisord's state of one program: RUNNING, STARTING, EXITED, ...
    pub fn state(&self, program: &str) -> String {
        let (_, out) = self.ctl(&["status", program]);
        out.split_whitespace()
            .nth(1)
            .unwrap_or("UNKNOWN")
            .to_string()
    }

    /// The program's pid, if it runs.
    pub fn pid(&self, program: &str) -> Option<i32> {
        let (_, out) = self.ctl(&["pid", program]);
        out.trim().parse().ok().filter(|&p| p > 0)
    }

    /// Waits until `program` has ended (exited, failed or been stopped);
    /// panics naming it if it is still running after `timeout`.
    pub fn wait_ended(&self, program: &str, timeout: Duration) {
        assert!(
            wait_until(timeout, || matches!(
                self.state(program).as_str(),
                "EXITED" | "FATAL" | "STOPPED"
            )),
            "the {program} did not finish within {timeout:?}"
        );
    }

    /// kill -9 the program; returns its pid.
    pub fn kill9(&self, program: &str) -> i32 {
        let pid = self
            .pid(program)
            .unwrap_or_else(|| panic!("{program} is not running"));
        // SAFETY: a plain kill(2) of a pid supervisord reports as its child.
        let rc = unsafe { libc::kill(pid, libc::SIGKILL) };
        assert_eq!(rc, 0, "kill -9 {pid} ({program})");
        pid
    }

    /// Waits until supervisord runs `program` under a pid other than `old`.
    pub fn wait_restarted(&self, program: &str, old: i32, timeout: Duration) -> i32 {
        let mut new = None;
        assert!(
            wait_until(timeout, || {
                new = self.pid(program).filter(|&p| p != old);
                new.is_some() && self.state(program) == "RUNNING"
            }),
            "supervisord did not restart {program} (was pid {old}): {}",
            self.ctl(&["status"]).1
        );
        new.unwrap()
    }
}

/// How many simulated labs the tests run at once on this machine. A lab is
/// about ten processes at 120 Hz and a few percent of a core; two of them
/// beside one other test is no more load than the suite already puts beside
/// one lab, and the labs are most of the suite's length.
pub const LABS_AT_ONCE: usize = 2;

/// One of [`LABS_AT_ONCE`] machine-wide slots, held with flock(2) for a lab's
/// lifetime (released when dropped or when the process dies): it bounds the
/// labs that `cargo test` would start together from one test binary, so the
/// watchdog bounds the tests check are not eaten by many labs' load. Under
/// nextest the `labs` test group (.config/nextest.toml) is the same bound.
pub fn lab_slot() -> std::fs::File {
    use std::os::fd::AsRawFd;
    let mut slots: Vec<std::fs::File> = (0..LABS_AT_ONCE)
        .map(|slot| {
            let path = std::env::temp_dir().join(format!("hint-lab-tests.{slot}.lock"));
            std::fs::OpenOptions::new()
                .create(true)
                .truncate(false)
                .write(true)
                .open(&path)
                .expect("opening a lab slot's lock file")
        })
        .collect();
    loop {
        // SAFETY: flock(2) on file descriptors this function owns.
        let free = slots.iter().position(
            |f| unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } == 0,
        );
        if let Some(i) = free {
            return slots.swap_remove(i);
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}
