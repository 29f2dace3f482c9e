//! What the radio binary's tests share: a stand-in world on the bus, the
//! `hint-radio estop` command, and a guard that cleans up after a test.
#![allow(dead_code)] // each test file uses its own part

use hint_bus::{Bus, BusConfig, Domain, DOMAIN_ENV};
use hint_msgs::{topics, Estimate, EvidenceKind, Intent, Pose};
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Poses at 120 Hz (at the origin, facing +x) and a committed estimate
/// (goal (1, 1), A = −I) at 10 Hz, until stopped.
pub fn publish_world(domain: Domain, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-world", &domain)).unwrap();
        let pose_pub = bus.publisher(&topics::POSE).unwrap();
        let est_pub = bus.publisher(&topics::ESTIMATE).unwrap();
        let intent = Intent::new(0, [1.0, 1.0], [-1.0, 0.0, 0.0, -1.0], 0.0, 1.5, 1.0);
        let mut estimate =
            Estimate::new(1, intent, intent, 1.0, &[1.0], EvidenceKind::Push, 1).unwrap();
        estimate.commitments = 1;
        let period = Duration::from_nanos(1_000_000_000 / 120);
        let mut next = Instant::now();
        let mut i = 0u64;
        while !stop.load(Ordering::Relaxed) {
            let mut pose = Pose::tracked([0.0, 0.0, 1.0], [0.0; 3], 0.0);
            pose.mocap_frame_id = i;
            pose_pub.publish(pose).unwrap();
            if i.is_multiple_of(12) {
                est_pub.publish(estimate).unwrap();
            }
            i += 1;
            next += period;
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
    })
}

pub fn wait_for(what: &str, timeout: Duration, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + timeout;
    while !ok() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Whatever happens in the test (a failed assertion too): the radio is
/// killed if it still runs, the scratch file or folder removed, the domain
/// swept.
pub struct Cleanup {
    pub child: std::process::Child,
    pub stop_world: Arc<AtomicBool>,
    pub world: Option<std::thread::JoinHandle<()>>,
    pub domain: Domain,
    pub scratch: PathBuf,
}

impl Cleanup {
    pub fn stop_world(&mut self) {
        self.stop_world.store(true, Ordering::Relaxed);
        if let Some(world) = self.world.take() {
            world.join().expect("the world publisher");
        }
    }

    /// Kill -9 the radio and reap it.
    pub fn kill_radio(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            self.kill_radio();
        }
        self.stop_world.store(true, Ordering::Relaxed);
        if let Some(world) = self.world.take() {
            let _ = world.join();
        }
        if self.scratch.is_dir() {
            let _ = std::fs::remove_dir_all(&self.scratch);
        } else {
            let _ = std::fs::remove_file(&self.scratch);
        }
        let _ = Bus::sweep(&self.domain);
    }
}

/// `hint-radio estop [--reset]` in `domain`, with `extra` arguments; waits for it.
pub fn run_estop(domain: &Domain, reset: bool, extra: &[&std::ffi::OsStr]) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hint-radio"));
    cmd.arg("estop").args(extra).env(DOMAIN_ENV, domain.name());
    if reset {
        cmd.arg("--reset");
    }
    assert!(
        cmd.status().unwrap().success(),
        "hint-radio estop (reset {reset})"
    );
}
