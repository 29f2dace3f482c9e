//! A push detector that dies or hangs mid-push must not keep the blimp
//! yielding. The real `hint-sim`, `hint-push` and `hint-radio` (the lab's
//! configs) in a domain of their own, a committed estimate from the test
//! (goal: where the blimp starts, so streaming would fly it back), a shove
//! to open a push; then hint-push is killed (-9) or stopped (SIGSTOP).
//! Within the push state's bound the radio commands zero in mode Watchdog,
//! and the blimp, which would coast on for seconds, stops.

use hint_bus::{Bus, BusConfig, Domain, DOMAIN_ENV};
use hint_msgs::{
    monotonic_ns, topics, Estimate, EvidenceKind, Impulse, Intent, Pose, PushPhase, PushState,
    Setpoint, SetpointMode,
};
use hint_system_tests::{bin, repo_root};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// deploy/lab/radio.toml's `push_state_timeout_ms` (the default).
const PUSH_STATE_TIMEOUT_MS: u64 = 300;
/// Scheduling slack on a loaded 2-core machine, on top of the bound and a pose period.
const SLACK_MS: u64 = 150;

#[derive(Default)]
struct Seen {
    setpoints: Vec<Setpoint>,
    states: Vec<PushState>,
    poses: Vec<Pose>,
}

/// The three services, a publisher of the committed estimate, and a probe;
/// on drop (a failed assertion too) everything is killed and swept.
struct MiniLab {
    domain: Domain,
    children: Vec<(&'static str, Child)>,
    logs: PathBuf,
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
    seen: Arc<Mutex<Seen>>,
    /// The commitments the published estimate carries.
    commitments: Arc<AtomicU64>,
}

impl MiniLab {
    fn start(name: &str) -> Self {
        let domain = Domain::new(&format!("t{}_{name}", std::process::id())).unwrap();
        let logs = std::env::temp_dir().join(format!("hint-{}", domain.name()));
        std::fs::create_dir_all(&logs).unwrap();
        let deploy = repo_root().join("deploy");
        let mut lab = Self {
            domain: domain.clone(),
            children: Vec::new(),
            logs,
            stop: Arc::new(AtomicBool::new(false)),
            threads: Vec::new(),
            seen: Arc::default(),
            commitments: Arc::new(AtomicU64::new(1)),
        };
        let lab_cfg = |f: &str| deploy.join("lab").join(f);
        lab.spawn(
            "sim",
            bin("hint-sim"),
            vec![
                "--scene".into(),
                deploy.join("scenes/sim_lab.toml"),
                "--config".into(),
                lab_cfg("sim.toml"),
            ],
        );
        lab.spawn(
            "push",
            bin("hint-push"),
            vec!["--config".into(), lab_cfg("push.toml")],
        );
        lab.spawn(
            "radio",
            env!("CARGO_BIN_EXE_hint-radio").into(),
            vec!["run".into(), "--config".into(), lab_cfg("radio.toml")],
        );
        lab.publish_estimates();
        lab.probe();
        lab
    }

    fn spawn(&mut self, name: &'static str, exe: PathBuf, args: Vec<PathBuf>) {
        let log = std::fs::File::create(self.logs.join(format!("{name}.log"))).unwrap();
        let child = Command::new(exe)
            .args(args)
            .env(DOMAIN_ENV, self.domain.name())
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("starting hint-{name}: {e}"));
        self.children.push((name, child));
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.logs.join(format!("{name}.log"))).unwrap_or_default()
    }

    fn pid(&self, name: &str) -> i32 {
        self.children
            .iter()
            .find(|(n, _)| *n == name)
            .unwrap()
            .1
            .id() as i32
    }

    fn signal(&self, name: &str, signal: i32) {
        assert_eq!(
            unsafe { libc::kill(self.pid(name), signal) },
            0,
            "kill {name}"
        );
    }

    /// The filter's stand-in: a committed A = −I to where the blimp starts, at 10 Hz.
    fn publish_estimates(&mut self) {
        let (domain, stop, commitments) = (
            self.domain.clone(),
            self.stop.clone(),
            self.commitments.clone(),
        );
        self.threads.push(std::thread::spawn(move || {
            let bus = Bus::open(&BusConfig::with_fixed_domain("test-filter", &domain)).unwrap();
            let estimates = bus.publisher(&topics::ESTIMATE).unwrap();
            let intent = Intent::new(0, [0.0, 0.0], [-1.0, 0.0, 0.0, -1.0], 0.0, 1.5, 1.0);
            while !stop.load(Ordering::Relaxed) {
                let mut e =
                    Estimate::new(1, intent, intent, 1.0, &[1.0], EvidenceKind::Push, 1).unwrap();
                e.commitments = commitments.load(Ordering::Relaxed);
                estimates.publish(e).unwrap();
                std::thread::sleep(Duration::from_millis(100));
            }
        }));
    }

    fn probe(&mut self) {
        let (domain, stop, seen) = (self.domain.clone(), self.stop.clone(), self.seen.clone());
        let (ready, is_ready) = std::sync::mpsc::channel();
        self.threads.push(std::thread::spawn(move || {
            let bus = Bus::open(&BusConfig::with_fixed_domain("test-probe", &domain)).unwrap();
            let setpoints = bus.subscriber(&topics::SETPOINT).unwrap();
            let states = bus.subscriber(&topics::PUSH_STATE).unwrap();
            let poses = bus.subscriber(&topics::POSE).unwrap();
            ready.send(()).unwrap();
            while !stop.load(Ordering::Relaxed) {
                let _ = setpoints.wait(Duration::from_millis(5));
                let mut s = seen.lock().unwrap();
                while let Ok(Some(m)) = setpoints.receive() {
                    s.setpoints.push(m);
                }
                while let Ok(Some(m)) = states.receive() {
                    s.states.push(m);
                }
                while let Ok(Some(m)) = poses.receive() {
                    s.poses.push(m);
                }
            }
        }));
        is_ready.recv_timeout(Duration::from_secs(10)).unwrap();
    }

    fn with<R>(&self, f: impl FnOnce(&Seen) -> R) -> R {
        f(&self.seen.lock().unwrap())
    }

    fn wait_until(&self, what: &str, timeout: Duration, mut ok: impl FnMut(&Seen) -> bool) {
        let deadline = Instant::now() + timeout;
        while !self.with(&mut ok) {
            assert!(
                Instant::now() < deadline,
                "timed out waiting for {what}; radio log:\n{}",
                self.log("radio")
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn last_mode(&self) -> Option<SetpointMode> {
        self.with(|s| s.setpoints.last().and_then(|p| p.mode().ok()))
    }

    /// The blimp's speed, averaged over the last 12 poses (0.1 s; the mocap
    /// velocity noise is 0.02 m/s).
    fn speed(&self) -> f64 {
        self.with(|s| {
            let last: Vec<f64> = s
                .poses
                .iter()
                .rev()
                .take(12)
                .map(|p| p.velocity[0].hypot(p.velocity[1]))
                .collect();
            last.iter().sum::<f64>() / last.len().max(1) as f64
        })
    }

    /// Streaming at rest, then a shove: the push opens and the radio yields.
    fn open_a_push(&self) {
        self.wait_until("streaming", Duration::from_secs(20), |s| {
            s.setpoints
                .last()
                .is_some_and(|p| p.mode() == Ok(SetpointMode::Streaming))
        });
        std::thread::sleep(Duration::from_millis(500));
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-hand", &self.domain)).unwrap();
        let shoves = bus.publisher(&topics::SIM_IMPULSE).unwrap();
        shoves.publish(Impulse::new([0.5, 0.0])).unwrap();
        self.wait_until("the push state", Duration::from_secs(5), |s| {
            s.states
                .last()
                .is_some_and(|p| p.phase() == Ok(PushPhase::InPush))
        });
        self.wait_until("the radio yielding", Duration::from_secs(2), |s| {
            s.setpoints
                .last()
                .is_some_and(|p| p.mode() == Ok(SetpointMode::Yielding))
        });
        std::thread::sleep(Duration::from_millis(100));
        let speed = self.speed();
        assert!(
            speed > 0.15,
            "the shove moved the blimp at only {speed:.2} m/s"
        );
    }

    /// After the push detector went silent: zero in mode Watchdog within
    /// the bound past its last state, for as long as it stays silent, and
    /// the blimp stops.
    fn check_the_watchdog_stops_the_blimp(&self, how: &str) {
        let last_state_ns = self.with(|s| s.states.last().unwrap().header.stamp_ns);
        let first_watchdog =
            |s: &Seen| first_setpoint(s, last_state_ns, |m| m == Some(SetpointMode::Watchdog));
        self.wait_until("a Watchdog setpoint", Duration::from_secs(3), |s| {
            first_watchdog(s).is_some()
        });
        let wd = self.with(first_watchdog).unwrap();
        let after_ms = (wd.header.stamp_ns - last_state_ns) / 1_000_000;
        eprintln!("push {how}: Watchdog {after_ms} ms after its last state");
        assert!(
            after_ms <= PUSH_STATE_TIMEOUT_MS + SLACK_MS,
            "Watchdog only {after_ms} ms after the last push state"
        );
        let coasting_speed = self.speed();
        std::thread::sleep(Duration::from_millis(1500));
        self.with(|s| {
            let since: Vec<_> = s
                .setpoints
                .iter()
                .filter(|p| p.header.stamp_ns >= wd.header.stamp_ns)
                .collect();
            assert!(since.len() >= 75, "{} setpoints in 1.5 s", since.len());
            for p in since {
                assert_eq!(p.mode(), Ok(SetpointMode::Watchdog), "{p:?}");
                assert_eq!(p.velocity, [0.0; 3], "{p:?}");
            }
        });
        let speed = self.speed();
        eprintln!(
            "push {how}: {coasting_speed:.2} m/s at the watchdog, {speed:.3} m/s 1.5 s later"
        );
        // Coasting on drag (τ = 3 s) it would still do more than half its speed.
        assert!(speed < 0.06, "the blimp still moves at {speed:.3} m/s");
        let log = self.log("radio");
        assert_eq!(
            log.matches("watchdog: commanding zero velocity reason=StalePushState")
                .count(),
            1,
            "the stale push state is logged once:\n{log}"
        );
    }
}

impl Drop for MiniLab {
    fn drop(&mut self) {
        for (_, child) in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        let _ = std::fs::remove_dir_all(&self.logs);
        let _ = Bus::sweep(&self.domain);
    }
}

/// The first setpoint stamped after `since_ns` whose mode passes `ok`
/// (`None`: a mode code the radio does not know).
fn first_setpoint(
    s: &Seen,
    since_ns: u64,
    ok: impl Fn(Option<SetpointMode>) -> bool,
) -> Option<Setpoint> {
    s.setpoints
        .iter()
        .find(|p| p.header.stamp_ns > since_ns && ok(p.mode().ok()))
        .copied()
}

/// A lab whose push detector `signal` silenced mid-push (`how`, for the
/// log), once the watchdog has stopped the blimp; and the time then.
fn silenced_mid_push(name: &str, signal: i32, how: &str) -> (MiniLab, u64) {
    let lab = MiniLab::start(name);
    lab.open_a_push();
    lab.signal("push", signal);
    lab.check_the_watchdog_stops_the_blimp(how);
    (lab, monotonic_ns())
}

#[test]
fn a_push_detector_killed_mid_push_stops_the_blimp_until_a_commitment() {
    let (lab, committed_at) = silenced_mid_push("push_kill", libc::SIGKILL, "killed");
    // The filter's commitment (it abandons a silent push) flies again.
    lab.commitments.store(2, Ordering::Relaxed);
    lab.wait_until(
        "streaming after a commitment",
        Duration::from_secs(2),
        |s| first_setpoint(s, committed_at, |m| m == Some(SetpointMode::Streaming)).is_some(),
    );
}

#[test]
fn a_push_detector_stopped_mid_push_stops_the_blimp_until_it_speaks_again() {
    let (lab, resumed_at) = silenced_mid_push("push_stop", libc::SIGSTOP, "stopped");
    lab.signal("push", libc::SIGCONT);
    // A fresh state again: the radio leaves the watchdog (yields or streams).
    lab.wait_until("a fresh push state obeyed", Duration::from_secs(3), |s| {
        first_setpoint(s, resumed_at, |m| m != Some(SetpointMode::Watchdog)).is_some()
    });
    assert_ne!(lab.last_mode(), Some(SetpointMode::Watchdog));
}
