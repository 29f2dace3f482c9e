//! Two (or three) hosts for hint-bridge's tests: network namespaces joined
//! by veth pairs when the tests run as root and `ip netns` works, else
//! loopback (each host its own ports). Every host has its own iceoryx2
//! domain; /dev/shm is shared, so the test joins each domain directly.

#![allow(dead_code)]

use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{topics, Estimate, SetpointMode};
use hint_system_tests::{bin, repo_root};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

pub use hint_system_tests::lab::wait_until;
#[allow(unused_imports)] // not every test binary takes the lock
pub use hint_system_tests::supervisor::lab_slot;
use hint_system_tests::supervisor::Supervisorctl;

/// A host of the test: A (the filter's), B (the world's and the
/// participant's), C (the intruders').
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Host {
    A,
    B,
    C,
}

/// How the hosts are kept apart.
pub enum Net {
    /// `ip netns` namespaces; A–B and A–C veth pairs on /24s of their own.
    Namespaces { tag: String, subnet: u8 },
    /// One network stack; hosts differ by port.
    Loopback { base_port: u16 },
}

impl Net {
    /// Namespaces if possible, else loopback; says which on stderr.
    pub fn setup(tag: &str) -> Self {
        let subnet = (std::process::id() % 200 + 20) as u8;
        let tag = format!("{tag}{}", std::process::id() % 100_000);
        // HINT_BRIDGE_TEST_LOOPBACK=1 runs the loopback variant where namespaces work too.
        let forced_loopback = std::env::var_os("HINT_BRIDGE_TEST_LOOPBACK").is_some();
        if !forced_loopback && namespaces_work(&tag) {
            let net = Net::Namespaces { tag, subnet };
            net.build();
            eprintln!("two hosts: network namespaces (ip netns, veth 10.201.{subnet}.0/24 and 10.202.{subnet}.0/24)");
            net
        } else {
            let base_port = 20_000 + (std::process::id() % 20_000) as u16;
            eprintln!("two hosts: loopback (no network namespaces here), ports from {base_port}");
            Net::Loopback { base_port }
        }
    }

    pub fn is_namespaces(&self) -> bool {
        matches!(self, Net::Namespaces { .. })
    }

    fn ns(&self, host: Host) -> Option<String> {
        match self {
            Net::Namespaces { tag, .. } => Some(format!("{tag}{host:?}")),
            Net::Loopback { .. } => None,
        }
    }

    /// The veth of `host` facing A (for B and C), or A's facing B.
    fn veth(&self, host: Host) -> String {
        let Net::Namespaces { tag, .. } = self else {
            unreachable!()
        };
        format!("{tag}{host:?}")
    }

    fn build(&self) {
        let Net::Namespaces { tag, subnet } = self else {
            return;
        };
        for h in [Host::A, Host::B, Host::C] {
            ip(&["netns", "add", &self.ns(h).unwrap()]);
            ip(&["-n", &self.ns(h).unwrap(), "link", "set", "lo", "up"]);
        }
        for (peer, net, a_end) in [(Host::B, 201, "AB"), (Host::C, 202, "AC")] {
            let a_if = format!("{tag}{a_end}");
            let p_if = self.veth(peer);
            ip(&["link", "add", &a_if, "type", "veth", "peer", "name", &p_if]);
            ip(&["link", "set", &a_if, "netns", &self.ns(Host::A).unwrap()]);
            ip(&["link", "set", &p_if, "netns", &self.ns(peer).unwrap()]);
            let a_addr = format!("10.{net}.{subnet}.1/24");
            let p_addr = format!("10.{net}.{subnet}.2/24");
            ip(&[
                "-n",
                &self.ns(Host::A).unwrap(),
                "addr",
                "add",
                &a_addr,
                "dev",
                &a_if,
            ]);
            ip(&[
                "-n",
                &self.ns(peer).unwrap(),
                "addr",
                "add",
                &p_addr,
                "dev",
                &p_if,
            ]);
            ip(&["-n", &self.ns(Host::A).unwrap(), "link", "set", &a_if, "up"]);
            ip(&["-n", &self.ns(peer).unwrap(), "link", "set", &p_if, "up"]);
        }
    }

    /// A's address as `peer` reaches it.
    pub fn addr_of_a_for(&self, peer: Host) -> String {
        match self {
            Net::Namespaces { subnet, .. } => match peer {
                Host::C => format!("10.202.{subnet}.1"),
                _ => format!("10.201.{subnet}.1"),
            },
            Net::Loopback { .. } => "127.0.0.1".into(),
        }
    }

    /// `host`'s own addresses (for its certificate).
    pub fn addrs(&self, host: Host) -> Vec<String> {
        match (self, host) {
            (Net::Loopback { .. }, _) => vec!["127.0.0.1".into()],
            (Net::Namespaces { subnet, .. }, Host::A) => {
                vec![format!("10.201.{subnet}.1"), format!("10.202.{subnet}.1")]
            }
            (Net::Namespaces { subnet, .. }, Host::B) => vec![format!("10.201.{subnet}.2")],
            (Net::Namespaces { subnet, .. }, Host::C) => vec![format!("10.202.{subnet}.2")],
        }
    }

    /// The port `host`'s bridge number `n` listens on.
    pub fn port(&self, host: Host, n: u16) -> u16 {
        match self {
            Net::Namespaces { .. } => 7447 + n,
            Net::Loopback { base_port } => base_port + (host as u16) * 10 + n,
        }
    }

    /// `program args...` run on `host`.
    pub fn command(&self, host: Host, program: impl AsRef<std::ffi::OsStr>) -> Command {
        match self.ns(host) {
            Some(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", &ns]).arg(program);
                c
            }
            None => Command::new(program),
        }
    }

    /// Takes the A–B link down (namespaces) — on loopback the caller stops
    /// B's bridge instead.
    pub fn set_link_ab(&self, up: bool) {
        let Net::Namespaces { tag, .. } = self else {
            panic!("no link to cut on loopback")
        };
        let state = if up { "up" } else { "down" };
        ip(&[
            "-n",
            &self.ns(Host::A).unwrap(),
            "link",
            "set",
            &format!("{tag}AB"),
            state,
        ]);
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        if let Net::Namespaces { .. } = self {
            for h in [Host::A, Host::B, Host::C] {
                // Deleting a namespace deletes its veth ends too.
                let _ = Command::new("ip")
                    .args(["netns", "del", &self.ns(h).unwrap()])
                    .status();
            }
        }
    }
}

fn ip(args: &[&str]) {
    let what = format!("ip {}", args.join(" "));
    hint_system_tests::output_ok(Command::new("ip").args(args), &what);
}

fn namespaces_work(tag: &str) -> bool {
    let probe = format!("{tag}probe");
    let ok = Command::new("ip")
        .args(["netns", "add", &probe])
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if ok {
        let _ = Command::new("ip").args(["netns", "del", &probe]).status();
    }
    ok
}

/// The lab's certificates, made by the committed script into `dir`.
pub fn make_pki(dir: &Path, hosts: &[(&str, Vec<String>)]) {
    let script = repo_root().join("services/bridge/pki/make-lab-pki.sh");
    let mut c = Command::new("bash");
    c.arg(script).arg(dir);
    for (name, addrs) in hosts {
        c.arg(format!("{name}={}", addrs.join(",")));
    }
    hint_system_tests::output_ok(&mut c, "make-lab-pki.sh");
}

/// A fresh run folder under the system temp dir.
pub fn run_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hint-bridge-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("log")).unwrap();
    std::fs::create_dir_all(dir.join("state")).unwrap();
    dir
}

/// A unique iceoryx2 domain for this test process.
pub fn domain(name: &str) -> Domain {
    Domain::new(&format!("tb-{name}-{}", std::process::id())).unwrap()
}

/// What a test node saw on one domain.
#[derive(Debug, Default)]
pub struct Seen {
    pub poses: usize,
    pub setpoint_modes: Vec<SetpointMode>,
    pub estimates: Vec<Estimate>,
    /// (decoder label, hint id) of every lab-wide cue (`hint/cue/direction`).
    pub hints: Vec<(String, u64)>,
    /// (decoder label, hint id, addressee) of every cue the router gave to
    /// the blimp (`hint/one/cue/routed`): what the filter reads.
    pub routed: Vec<(String, u64, String)>,
    /// Requester of every e-stop message.
    pub estops: Vec<String>,
}

/// A thread of the test in a domain, recording poses, setpoints, estimates,
/// cues (lab-wide and routed to the blimp) and e-stops; per-blimp topics
/// are blimp "one"'s (the default).
pub struct Recorder {
    stop: Arc<AtomicBool>,
    seen: Arc<Mutex<Seen>>,
    thread: Option<JoinHandle<()>>,
}

impl Recorder {
    pub fn start(domain: &Domain) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let seen = Arc::new(Mutex::new(Seen::default()));
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let thread = {
            let (stop, seen, domain) = (stop.clone(), seen.clone(), domain.clone());
            std::thread::spawn(move || {
                let bus = Bus::open(&BusConfig::with_fixed_domain("test-recorder", &domain))
                    .expect("the recorder joins its domain");
                let poses = bus.subscriber(&topics::POSE).unwrap();
                let setpoints = bus.subscriber(&topics::SETPOINT).unwrap();
                let estimates = bus.subscriber(&topics::ESTIMATE).unwrap();
                let hints = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
                let routed = bus.subscriber(&topics::ROUTED_HINT).unwrap();
                let estops = bus.subscriber(&topics::ESTOP).unwrap();
                let _ = ready_tx.send(());
                while !stop.load(Ordering::Relaxed) {
                    let _ = setpoints.wait(Duration::from_millis(10));
                    let mut s = seen.lock().unwrap();
                    while let Ok(Some(_)) = poses.receive() {
                        s.poses += 1;
                    }
                    while let Ok(Some(m)) = setpoints.receive() {
                        if let Ok(mode) = m.mode() {
                            s.setpoint_modes.push(mode);
                        }
                    }
                    while let Ok(Some(m)) = estimates.receive() {
                        s.estimates.push(m);
                    }
                    while let Ok(Some(m)) = hints.receive() {
                        let decoder = m.decoder.as_str().unwrap_or("?").to_string();
                        s.hints.push((decoder, m.hint_id));
                    }
                    while let Ok(Some(m)) = routed.receive() {
                        let decoder = m.decoder.as_str().unwrap_or("?").to_string();
                        let to = m.addressee.as_str().unwrap_or("?").to_string();
                        s.routed.push((decoder, m.hint_id, to));
                    }
                    while let Ok(Some(m)) = estops.receive() {
                        s.estops
                            .push(m.requester.as_str().unwrap_or("?").to_string());
                    }
                    drop(s);
                    bus.maintain();
                }
            })
        };
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the recorder did not join the bus");
        Self {
            stop,
            seen,
            thread: Some(thread),
        }
    }

    pub fn with<R>(&self, f: impl FnOnce(&Seen) -> R) -> R {
        f(&self.seen.lock().unwrap())
    }

    /// The newest setpoint mode seen.
    pub fn last_mode(&self) -> Option<SetpointMode> {
        self.with(|s| s.setpoint_modes.last().copied())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A hint-bridge started by the test itself (not supervised).
pub struct BridgeProcess {
    pub child: Child,
    pub log: PathBuf,
}

impl BridgeProcess {
    pub fn spawn(
        net: &Net,
        host: Host,
        domain: &Domain,
        config: &Path,
        args: &[String],
        log: PathBuf,
        pki: &Path,
    ) -> Self {
        let out = std::fs::File::create(&log).unwrap();
        let child = net
            .command(host, bin("hint-bridge"))
            .arg("--config")
            .arg(config)
            .args(args)
            .env("HINT_DOMAIN", domain.name())
            .env("HINT_PKI_DIR", pki)
            .env_remove("RUST_LOG")
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .expect("starting hint-bridge");
        Self { child, log }
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// SIGTERM, then wait (a clean stop leaves nothing in shared memory).
    pub fn stop(&mut self) {
        // SAFETY: kill(2) of our own child.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let done = wait_until(Duration::from_secs(10), || {
            matches!(self.child.try_wait(), Ok(Some(_)))
        });
        if !done {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Drop for BridgeProcess {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            self.stop();
        }
    }
}

/// Sweeps a domain after its processes stopped; returns what is left.
pub fn sweep(domain: &Domain) -> Vec<PathBuf> {
    hint_bus::Bus::sweep(domain).unwrap_or_else(|_| hint_bus::stale_files(domain))
}

/// The deploy/bridge file `name`, copied into `dir` with `zenoh_config`
/// pointing back at deploy/bridge/zenoh.json5 (so tests run the committed
/// configs, with only endpoints and the certificate folder their own).
pub fn deploy_bridge_config(name: &str, dir: &Path) -> PathBuf {
    let deploy = repo_root().join("deploy/bridge");
    let text = std::fs::read_to_string(deploy.join(name)).unwrap();
    let zenoh = deploy.join("zenoh.json5");
    let text = text.replace(
        "zenoh_config = \"zenoh.json5\"",
        &format!("zenoh_config = {:?}", zenoh.display().to_string()),
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A thread publishing a typed hint "go forward" with decoder `label` every
/// 100 ms in `domain`, until dropped.
pub struct HintSender {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl HintSender {
    pub fn start(domain: &Domain, label: &'static str) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (stop, domain) = (stop.clone(), domain.clone());
            std::thread::spawn(move || {
                let bus = Bus::open(&BusConfig::with_fixed_domain("test-hints", &domain)).unwrap();
                let hints = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
                let mut id = 0;
                while !stop.load(Ordering::Relaxed) {
                    id += 1;
                    let _ = hints.publish(hint(label, id));
                    std::thread::sleep(Duration::from_millis(100));
                }
            })
        };
        Self {
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for HintSender {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A typed "go forward" hint from decoder `label`.
pub fn hint(label: &str, id: u64) -> hint_msgs::DirectionalHint {
    let decoder = hint_msgs::Label::new("decoder", label).unwrap();
    hint_msgs::DirectionalHint::new(
        hint_msgs::HintSource::Typed,
        decoder,
        id,
        [1.0, 0.0],
        [0.0, 0.0],
        0.0,
        1.0,
    )
}

/// One host's supervisord, running in the host's namespace.
pub struct Supervised {
    pub run_dir: PathBuf,
    pub domain: Domain,
    supervisor: Supervisorctl,
    child: Option<Child>,
}

impl Supervised {
    /// Starts `deploy/bridge/supervisord/<conf>` on `host` and waits until `programs` run.
    pub fn start(
        net: &Net,
        host: Host,
        conf: &str,
        run_dir: PathBuf,
        domain: &Domain,
        env: &[(&str, String)],
        programs: &[&str],
    ) -> Self {
        std::fs::create_dir_all(run_dir.join("log")).unwrap();
        std::fs::create_dir_all(run_dir.join("state")).unwrap();
        let conf = repo_root().join("deploy/bridge/supervisord").join(conf);
        let out = std::fs::File::create(run_dir.join("log/supervisord.out")).unwrap();
        let bin_dir = bin("hint-bridge").parent().unwrap().to_path_buf();
        let mut c = net.command(host, hint_system_tests::python::python());
        c.args(["-m", "supervisor.supervisord", "-n", "-c"])
            .arg(&conf)
            .env("HINT_RUN_DIR", &run_dir)
            .env("HINT_DOMAIN", domain.name())
            .env("HINT_BIN_DIR", &bin_dir)
            .env_remove("RUST_LOG")
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out);
        for (k, v) in env {
            c.env(k, v);
        }
        let child = c
            .spawn()
            .expect("starting supervisord (tools/setup.sh installs it)");
        let s = Self {
            supervisor: Supervisorctl::new(run_dir.join("supervisor.sock")),
            run_dir,
            domain: domain.clone(),
            child: Some(child),
        };
        assert!(
            wait_until(Duration::from_secs(30), || programs
                .iter()
                .all(|p| s.state(p) == "RUNNING")),
            "{conf:?}: not all of {programs:?} came up: {}",
            s.ctl(&["status"]).1
        );
        s
    }

    pub fn kill9_and_wait_restart(&self, program: &str) -> (i32, i32) {
        let old = self.kill9(program);
        (
            old,
            self.wait_restarted(program, old, Duration::from_secs(20)),
        )
    }

    pub fn log(&self, program: &str) -> String {
        std::fs::read_to_string(self.run_dir.join("log").join(format!("{program}.log")))
            .unwrap_or_default()
    }

    /// The participant's outcomes, once it exited.
    pub fn wait_trials(&self, timeout: Duration) -> serde_json::Value {
        self.wait_ended("participant", timeout);
        let text = std::fs::read_to_string(self.run_dir.join("trials.json")).unwrap_or_else(|_| {
            panic!(
                "no trials.json; participant log:\n{}",
                self.log("participant")
            )
        });
        serde_json::from_str(&text).unwrap()
    }

    /// Stops every program (SIGTERM) and supervisord; sweeps the domain.
    pub fn shutdown(&mut self) -> Vec<PathBuf> {
        if let Some(mut child) = self.child.take() {
            let _ = self.ctl(&["shutdown"]);
            if !wait_until(Duration::from_secs(20), || {
                matches!(child.try_wait(), Ok(Some(_)))
            }) {
                let _ = child.kill();
                let _ = child.wait();
            }
        }
        sweep(&self.domain)
    }

    pub fn dump_logs(&self, programs: &[&str]) {
        for p in programs {
            let text = self.log(p);
            let lines: Vec<&str> = text.lines().collect();
            eprintln!("---- {} {p}.log (last 30) ----", self.domain);
            for l in &lines[lines.len().saturating_sub(30)..] {
                eprintln!("{l}");
            }
        }
    }
}

impl Drop for Supervised {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

/// supervisorctl against this host's supervisord.
impl std::ops::Deref for Supervised {
    type Target = Supervisorctl;
    fn deref(&self) -> &Supervisorctl {
        &self.supervisor
    }
}

/// A bridge config in `dir` for a loopback test: `head` (top-level keys),
/// no scouting, the deployed Zenoh file, `host`'s certificate from `pki/`,
/// and each of `topics` forwarded `direction`.
pub fn loopback_config(
    dir: &Path,
    name: &str,
    host: &str,
    head: &str,
    topics: &[&str],
    direction: &str,
) -> PathBuf {
    let zenoh = repo_root().join("deploy/bridge/zenoh.json5");
    let mut text = format!(
        "{head}\nscouting_multicast = false\nzenoh_config = {:?}\n\
         [tls]\ndir = \"pki\"\nhost = \"{host}\"\n",
        zenoh.display().to_string()
    );
    for t in topics {
        text.push_str(&format!(
            "[[forward]]\ntopic = \"{t}\"\ndirection = \"{direction}\"\n"
        ));
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Two bridges on loopback, A (`lab-a`, domain `da`) listening on `port`
/// and B (`lab-b`, `db`) on `port + 1` connecting to it, logging to
/// `dir/{a,b}.log`; returns once they are connected.
pub fn loopback_pair(
    dir: &Path,
    pki: &Path,
    (da, config_a): (&Domain, &Path),
    (db, config_b): (&Domain, &Path),
    port: u16,
) -> (BridgeProcess, BridgeProcess) {
    let net = Net::Loopback { base_port: port };
    let a = BridgeProcess::spawn(
        &net,
        Host::A,
        da,
        config_a,
        &[format!("--listen=tls/127.0.0.1:{port}")],
        dir.join("a.log"),
        pki,
    );
    let b = BridgeProcess::spawn(
        &net,
        Host::B,
        db,
        config_b,
        &[
            format!("--listen=tls/127.0.0.1:{}", port + 1),
            format!("--connect=tls/127.0.0.1:{port}"),
        ],
        dir.join("b.log"),
        pki,
    );
    assert!(
        wait_until(Duration::from_secs(20), || a
            .log_text()
            .contains("peer connected")),
        "the bridges did not connect:\n{}\n{}",
        a.log_text(),
        b.log_text()
    );
    (a, b)
}
