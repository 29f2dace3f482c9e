//! The simulated lab under supervisord, for fault tests: each [`Lab`] runs
//! `deploy/supervisord/sim-lab.conf` in its own temporary run directory and
//! its own iceoryx2 domain, watches the bus from a [`Probe`] thread, and on
//! drop (also when the test fails) shuts supervisord down, kills whatever of
//! its domain is still alive and sweeps the domain's shared memory.

use crate::supervisor::{lab_slot, Supervisorctl};
use crate::{bin, repo_root};
use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{
    monotonic_ns, topics, DirectionalHint, Estimate, Message, Pose, PushState, Setpoint,
};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The services supervisord keeps alive (program names in sim-lab.conf).
pub const SERVICES: [&str; 5] = ["sim", "filter", "attention", "push", "radio"];

/// The services of the lab with a pointing participant (sim-gesture.conf).
pub const GESTURE_SERVICES: [&str; 6] = ["sim", "filter", "attention", "push", "radio", "gesture"];

/// The services of the three-blimp lab (sim-multi.conf).
pub const MULTI_SERVICES: [&str; 11] = [
    "sim",
    "attention",
    "filter-one",
    "push-one",
    "radio-one",
    "filter-two",
    "push-two",
    "radio-two",
    "filter-three",
    "push-three",
    "radio-three",
];

/// How a lab is started.
#[derive(Debug, Clone)]
pub struct LabOptions {
    /// The participant's goals, in turn; `None`: the participant is not started.
    pub targets: Option<Vec<&'static str>>,
    pub seed: u64,
    /// The supervisord config, from the repository root.
    pub conf: &'static str,
    /// Its programs that must be running before the lab counts as up.
    pub services: &'static [&'static str],
}

impl Default for LabOptions {
    fn default() -> Self {
        Self {
            targets: Some(vec!["window"]),
            seed: 1,
            conf: "deploy/supervisord/sim-lab.conf",
            services: &SERVICES,
        }
    }
}

/// A message as the probe saw it, with its local receive time.
#[derive(Debug, Clone, Copy)]
pub struct Seen<T> {
    pub at_ns: u64,
    pub msg: T,
}

/// What `seen` holds from publishers that had not published before `at_ns`:
/// a restarted process's messages, told apart from its predecessor's.
pub fn from_successor<T: Message>(seen: &[Seen<T>], at_ns: u64) -> impl Iterator<Item = &Seen<T>> {
    let publisher = |s: &Seen<T>| s.msg.header().publisher_id;
    let before: Vec<u64> = seen
        .iter()
        .filter(|s| s.at_ns < at_ns)
        .map(publisher)
        .collect();
    seen.iter()
        .filter(move |s| s.at_ns > at_ns && !before.contains(&publisher(s)))
}

/// Everything the probe received, in order.
#[derive(Debug, Default)]
pub struct Recorded {
    pub setpoints: Vec<Seen<Setpoint>>,
    pub estimates: Vec<Seen<Estimate>>,
    pub push_states: Vec<Seen<PushState>>,
    pub poses: Vec<Seen<Pose>>,
    /// Every directional hint (voice, gesture, typed) on `hint/cue/direction`.
    pub hints: Vec<Seen<DirectionalHint>>,
}

/// A bus node in the test process that records every setpoint, estimate,
/// push state, pose and directional hint of the lab's domain on its own thread.
pub struct Probe {
    stop: Arc<AtomicBool>,
    recorded: Arc<Mutex<Recorded>>,
    thread: Option<JoinHandle<()>>,
}

impl Probe {
    fn start(domain: Domain) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let recorded = Arc::new(Mutex::new(Recorded::default()));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = {
            let stop = stop.clone();
            let recorded = recorded.clone();
            std::thread::spawn(move || {
                let bus = Bus::open(&BusConfig::with_fixed_domain("test-probe", &domain))
                    .expect("the probe joins the lab's domain");
                let poses = bus.subscriber(&topics::POSE).expect("pose subscriber");
                let setpoints = bus.subscriber(&topics::SETPOINT).expect("setpoints");
                let estimates = bus.subscriber(&topics::ESTIMATE).expect("estimates");
                let states = bus.subscriber(&topics::PUSH_STATE).expect("push states");
                let hints = bus
                    .subscriber(&topics::DIRECTIONAL_HINT)
                    .expect("directional hints");
                let _ = ready_tx.send(());
                while !stop.load(Ordering::Relaxed) {
                    // Poses come at 120 Hz; without them, wake every 5 ms anyway.
                    let _ = poses.wait(Duration::from_millis(5));
                    let mut r = recorded.lock().unwrap();
                    while let Ok(Some(m)) = poses.receive() {
                        r.poses.push(seen(m));
                    }
                    while let Ok(Some(m)) = setpoints.receive() {
                        r.setpoints.push(seen(m));
                    }
                    while let Ok(Some(m)) = estimates.receive() {
                        r.estimates.push(seen(m));
                    }
                    while let Ok(Some(m)) = states.receive() {
                        r.push_states.push(seen(m));
                    }
                    while let Ok(Some(m)) = hints.receive() {
                        r.hints.push(seen(m));
                    }
                    drop(r);
                    bus.maintain();
                }
            })
        };
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the probe did not join the bus");
        Self {
            stop,
            recorded,
            thread: Some(thread),
        }
    }

    /// Look at what was recorded so far.
    pub fn with<R>(&self, f: impl FnOnce(&Recorded) -> R) -> R {
        f(&self.recorded.lock().unwrap())
    }

    fn shut(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Probe {
    fn drop(&mut self) {
        self.shut();
    }
}

fn seen<T>(msg: T) -> Seen<T> {
    Seen {
        at_ns: monotonic_ns(),
        msg,
    }
}

/// Waits until `cond` holds, checking every 20 ms; false on timeout.
pub fn wait_until(timeout: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    loop {
        if cond() {
            return true;
        }
        if Instant::now() >= end {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub struct Lab {
    pub domain: Domain,
    pub run_dir: PathBuf,
    supervisor: Supervisorctl,
    supervisord: Option<Child>,
    probe: Option<Probe>,
    finished: bool,
    /// The services of this lab's config: their logs are shown on a failure.
    services: &'static [&'static str],
    /// Held while the lab runs: one of the machine's lab slots
    /// ([`lab_slot`]), so the watchdog bounds the tests check are not eaten
    /// by many labs' load.
    _slot: std::fs::File,
}

static COUNTER: AtomicU32 = AtomicU32::new(0);

impl Lab {
    /// Starts supervisord with the sim-lab config and waits until every
    /// service runs and the probe sees poses, setpoints and an estimate.
    pub fn start(name: &str, opts: LabOptions) -> Self {
        Self::start_with_env(name, opts, &[])
    }

    /// [`Lab::start`] with more environment for supervisord's config (e.g.
    /// sim-gesture.conf's `HINT_STRATEGY`).
    pub fn start_with_env(name: &str, opts: LabOptions, env: &[(&str, &str)]) -> Self {
        let lock = lab_slot();
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let short: String = name
            .chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .take(20)
            .collect();
        let domain =
            Domain::new(&format!("t-{short}-{}-{n}", std::process::id())).expect("a valid domain");
        let run_dir = std::env::temp_dir().join(format!("hint-{}", domain.name()));
        let _ = std::fs::remove_dir_all(&run_dir);
        std::fs::create_dir_all(run_dir.join("log")).expect("creating the run directory");
        std::fs::create_dir_all(run_dir.join("state")).expect("creating the state directory");
        let bin_dir = bin("hint-sim")
            .parent()
            .expect("binaries sit in a folder")
            .to_path_buf();
        let targets = opts
            .targets
            .as_ref()
            .map(|t| t.join(","))
            .unwrap_or_else(|| "window".to_string());
        let conf = repo_root().join(opts.conf);
        let out = std::fs::File::create(run_dir.join("log/supervisord.out")).unwrap();
        let child = crate::python::python_module("supervisor.supervisord")
            .args(["-n", "-c"])
            .arg(&conf)
            .env("HINT_RUN_DIR", &run_dir)
            .env("HINT_DOMAIN", domain.name())
            .env("HINT_BIN_DIR", &bin_dir)
            .env("HINT_TARGETS", &targets)
            .env("HINT_SEED", opts.seed.to_string())
            .env(
                "HINT_PARTICIPANT_AUTOSTART",
                if opts.targets.is_some() {
                    "true"
                } else {
                    "false"
                },
            )
            .envs(env.iter().copied())
            .env_remove("RUST_LOG")
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .expect("starting supervisord (the venv's python3 -m supervisor.supervisord; run tools/setup.sh)");
        let mut lab = Self {
            supervisor: Supervisorctl::new(run_dir.join("supervisor.sock")),
            domain: domain.clone(),
            run_dir,
            supervisord: Some(child),
            probe: None,
            finished: false,
            services: opts.services,
            _slot: lock,
        };
        assert!(
            wait_until(Duration::from_secs(20), || opts
                .services
                .iter()
                .all(|s| lab.state(s) == "RUNNING")),
            "the lab's services did not all come up: {}",
            lab.ctl(&["status"]).1
        );
        lab.probe = Some(Probe::start(domain));
        assert!(
            wait_until(Duration::from_secs(20), || lab.probe().with(|r| {
                !r.poses.is_empty() && !r.setpoints.is_empty() && !r.estimates.is_empty()
            })),
            "the probe saw no poses, setpoints or estimates"
        );
        lab
    }

    pub fn probe(&self) -> &Probe {
        self.probe.as_ref().expect("the probe runs until finish")
    }

    /// The pids of every service, in [`SERVICES`] order.
    pub fn service_pids(&self) -> Vec<Option<i32>> {
        SERVICES.iter().map(|s| self.pid(s)).collect()
    }

    pub fn log_path(&self, program: &str) -> PathBuf {
        self.run_dir.join("log").join(format!("{program}.log"))
    }

    pub fn log(&self, program: &str) -> String {
        std::fs::read_to_string(self.log_path(program)).unwrap_or_default()
    }

    /// The participant's outcomes (trials.json), once it has written them.
    pub fn trials(&self) -> Option<serde_json::Value> {
        let text = std::fs::read_to_string(self.run_dir.join("trials.json")).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Waits until the participant has exited and written its outcomes.
    pub fn wait_trials(&self, timeout: Duration) -> serde_json::Value {
        self.wait_ended("participant", timeout);
        self.trials().unwrap_or_else(|| {
            panic!(
                "the participant wrote no trials.json; its log:\n{}",
                self.log("participant")
            )
        })
    }

    /// A bus node of the test's own in this lab's domain (drop it before [`Lab::finish`]).
    pub fn bus(&self, name: &str) -> Bus {
        Bus::open(&BusConfig::with_fixed_domain(name, &self.domain)).expect("joining the lab")
    }

    /// Stops the lab cleanly and asserts that nothing of its domain is left
    /// in shared memory. (Drop does the same without asserting.)
    pub fn finish(mut self) {
        let left = self.stop();
        self.finished = true;
        assert!(
            left.is_empty(),
            "stale shared memory after the lab stopped: {left:?}"
        );
        let _ = std::fs::remove_dir_all(&self.run_dir);
    }

    /// Shuts supervisord down (SIGTERM to every service), then kills what
    /// of the domain is still alive and sweeps it; returns what is left.
    fn stop(&mut self) -> Vec<PathBuf> {
        if let Some(mut p) = self.probe.take() {
            p.shut();
        }
        if let Some(mut child) = self.supervisord.take() {
            let _ = self.ctl(&["shutdown"]);
            let exited = wait_until(Duration::from_secs(20), || {
                matches!(child.try_wait(), Ok(Some(_)))
            });
            if !exited {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        kill_domain_processes(&self.domain);
        hint_bus::Bus::sweep(&self.domain).unwrap_or_else(|e| {
            eprintln!("sweeping {}: {e}", self.domain);
            hint_bus::stale_files(&self.domain)
        })
    }

    fn dump_logs(&self) {
        let names = std::iter::once("supervisord")
            .chain(self.services.iter().copied())
            .chain(std::iter::once("participant"));
        for name in names {
            let text = self.log(name);
            let lines: Vec<&str> = text.lines().collect();
            let tail = &lines[lines.len().saturating_sub(25)..];
            eprintln!("---- {name}.log (last {} lines) ----", tail.len());
            for l in tail {
                eprintln!("{l}");
            }
        }
    }
}

impl Drop for Lab {
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        if std::thread::panicking() {
            self.dump_logs();
            eprintln!("lab logs kept in {}", self.run_dir.display());
        }
        let left = self.stop();
        if !left.is_empty() {
            eprintln!("stale shared memory of {}: {left:?}", self.domain);
        }
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.run_dir);
        }
    }
}

/// SIGKILLs every process whose environment has `HINT_DOMAIN=<domain>`:
/// only this lab's children can have it (the domain is unique per lab).
fn kill_domain_processes(domain: &Domain) {
    let needle = format!("HINT_DOMAIN={}", domain.name());
    let me = std::process::id() as i32;
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return;
    };
    for entry in entries.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<i32>().ok())
        else {
            continue;
        };
        if pid == me {
            continue;
        }
        let Ok(env) = std::fs::read(Path::new("/proc").join(pid.to_string()).join("environ"))
        else {
            continue;
        };
        if env.split(|&b| b == 0).any(|kv| kv == needle.as_bytes()) {
            // SAFETY: kill(2) of a process of this lab's own domain.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
    }
}

/// supervisorctl against this lab: `lab.ctl(..)`, `lab.state(..)`,
/// `lab.pid(..)`, `lab.kill9(..)`, `lab.wait_restarted(..)`.
impl std::ops::Deref for Lab {
    type Target = Supervisorctl;
    fn deref(&self) -> &Supervisorctl {
        &self.supervisor
    }
}
