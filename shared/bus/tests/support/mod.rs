//! Fixture processes and private domains for the bus tests.
#![allow(dead_code)]

use hint_bus::{Bus, BusConfig, Domain, DOMAIN_ENV};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

/// Generous: only a hung fixture ever waits this long.
pub const LINE_TIMEOUT: Duration = Duration::from_secs(20);

/// A domain no other test (or lab) uses: pid + test name.
pub fn private_domain(test: &str) -> Domain {
    Domain::new(&format!("t{}_{test}", std::process::id())).unwrap()
}

pub fn bus(domain: &Domain, name: &str) -> Bus {
    Bus::open(&BusConfig::with_fixed_domain(name, domain)).unwrap()
}

/// Runs `body` in a fresh private domain, then asserts that what it opened
/// (all dropped by the time it returns) left nothing in shared memory.
pub fn in_private_domain(test: &str, body: impl FnOnce(&Domain)) {
    let domain = private_domain(test);
    body(&domain);
    assert_no_leftovers(&domain);
}

/// [`in_private_domain`] with a bus opened there as node `node`
/// (`bus.domain()` is the domain, for fixtures).
pub fn with_bus(test: &str, node: &str, body: impl FnOnce(&Bus)) {
    in_private_domain(test, |domain| body(&bus(domain, node)));
}

/// A running `hint-bus-fixture`, with its stdout as lines.
pub struct Fixture {
    pub child: Child,
    lines: Receiver<String>,
}

impl Fixture {
    pub fn start(domain: &Domain, role: &str) -> Self {
        let f = Self::spawn(domain, role);
        f.expect_ready(role);
        f
    }

    pub fn expect_ready(&self, role: &str) {
        assert_eq!(
            self.next_line().as_deref(),
            Some("ready"),
            "{role} did not start"
        );
    }

    /// Starts without waiting for `ready` (to start several at once).
    pub fn spawn(domain: &Domain, role: &str) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_hint-bus-fixture"))
            .arg(role)
            .env(DOMAIN_ENV, domain.name())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("starting hint-bus-fixture");
        let stdout = child.stdout.take().unwrap();
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self { child, lines }
    }

    pub fn next_line(&self) -> Option<String> {
        self.lines.recv_timeout(LINE_TIMEOUT).ok()
    }

    pub fn sigkill(&mut self) {
        let pid = self.child.id() as i32;
        // SAFETY: plain kill(2) on our own child.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGKILL) }, 0);
        self.child.wait().unwrap();
    }

    pub fn wait_exit_code(&mut self) -> Option<i32> {
        for _ in 0..(LINE_TIMEOUT.as_millis() / 20) {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Cleans the domain up and asserts nothing of it is left in shared memory.
pub fn assert_no_leftovers(domain: &Domain) {
    let left = Bus::sweep(domain).unwrap();
    assert!(left.is_empty(), "stale files of {domain}: {left:?}");
}
