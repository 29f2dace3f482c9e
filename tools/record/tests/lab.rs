//! hint-record, hint-replay and hint-foxglove against the running simulated
//! lab (supervisord, its own domain): the recorder's file read back by our
//! reader and by PyPI `mcap`; a recorder killed with SIGKILL; record →
//! replay → record gives the same messages; replay into a live filter with
//! --compare; npm's Foxglove client on the live server.
//!
//! The readers and the client come from tools/setup.d/70-record.sh.

use hint_bus::{Bus, Domain};
use hint_record::channels::hint_topic;
use hint_record::file::{self, Recording};
use hint_system_tests::lab::{Lab, LabOptions};
use hint_system_tests::{bin, repo_root};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn cache() -> PathBuf {
    match std::env::var_os("HINT_RECORD_CACHE") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(std::env::var_os("HOME").unwrap_or_else(|| "/root".into()))
            .join(".cache/hint-record"),
    }
}

fn start(name: &str, domain: &str, args: &[&str]) -> Child {
    Command::new(bin(name))
        .args(args)
        .env("HINT_DOMAIN", domain)
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("starting {name}: {e}"))
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as i32, sig) };
}

fn stop(mut child: Child) {
    signal(&child, libc::SIGINT);
    let status = child.wait().expect("waiting for the child");
    assert!(status.success(), "exited with {status}");
}

fn recorder(out: &Path, domain: &str, extra: &[&str]) -> Child {
    let root = repo_root();
    let scene = root.join("deploy/scenes/sim_lab.toml");
    let lab = root.join("deploy/lab");
    let mut args = vec![
        "record",
        "--out",
        out.to_str().unwrap(),
        "--scene",
        scene.to_str().unwrap(),
        "--lab-config",
        lab.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    start("hint-record", domain, &args)
}

/// `hint-replay FILE FLAGS..` onto `domain`, not yet run.
fn replay(file: &Path, domain: &Domain, flags: &[&str]) -> Command {
    let mut command = Command::new(bin("hint-replay"));
    command
        .arg(file)
        .args(flags)
        .env("HINT_DOMAIN", domain.name());
    command
}

/// Waits until `topic` has at least `n` subscribers in `domain` (a tool is up).
fn wait_for_subscribers(bus: &Bus, n: usize) {
    let probe = bus
        .publisher(&hint_msgs::topics::SIM_IMPULSE)
        .expect("a probe publisher");
    let t0 = Instant::now();
    while probe.subscriber_count() < n {
        assert!(
            t0.elapsed() < Duration::from_secs(15),
            "no tool subscribed within 15 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Per HINT topic, the JSON payloads without their headers (which the bus
/// stamps anew on every publish).
fn payloads(r: &Recording) -> BTreeMap<String, Vec<Value>> {
    let mut out: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for m in &r.messages {
        if m.schema_name.starts_with("hint.") && m.topic.starts_with("/hint/") {
            let mut v: Value = serde_json::from_slice(&m.data).expect("JSON");
            v.as_object_mut().unwrap().remove("header");
            out.entry(hint_topic(&m.topic).to_string())
                .or_default()
                .push(v);
        }
    }
    out
}

fn python_read(path: &Path) -> Value {
    let mut command = Command::new(hint_system_tests::python::python());
    command
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/clients/read_mcap.py"))
        .arg(path);
    let what = "read_mcap.py (the venv's python3 with PyPI mcap, tools/setup.d/70-record.sh)";
    let out = hint_system_tests::output_ok(&mut command, what);
    serde_json::from_slice(&out.stdout).expect("the script prints JSON")
}

fn counts(r: &Recording) -> BTreeMap<String, u64> {
    let mut c = BTreeMap::new();
    for m in &r.messages {
        *c.entry(m.topic.clone()).or_default() += 1;
    }
    c
}

fn fresh_domain(tag: &str) -> Domain {
    Domain::new(&format!("t-rec-{tag}-{}", std::process::id())).expect("a valid domain")
}

#[test]
fn the_lab_recorded_killed_replayed_compared_and_served_live() {
    let dir = std::env::temp_dir().join(format!("hint-record-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (a, killed) = (dir.join("a.mcap"), dir.join("killed.mcap"));

    // 1. The lab, with the participant sending the blimp to the window (push, then voice).
    // The participant starts once the recorders run, so they see the whole trial.
    let lab = Lab::start(
        "record",
        LabOptions {
            targets: None,
            seed: 1,
            ..Default::default()
        },
    );
    let d = lab.domain.name().to_string();
    let bus = lab.bus("test-record-probe");
    let rec_a = recorder(&a, &d, &[]);
    let rec_killed = recorder(&killed, &d, &["--flush-ms", "200"]);
    let mut live = start(
        "hint-foxglove",
        &d,
        &[
            "--port",
            "0",
            "--scene",
            repo_root()
                .join("deploy/scenes/sim_lab.toml")
                .to_str()
                .unwrap(),
        ],
    );
    // hint-sim listens for impulses; so do both recorders and the live server.
    wait_for_subscribers(&bus, 4);

    // The live server: npm's client lists, subscribes and decodes.
    let mut line = String::new();
    BufReader::new(live.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .trim()
        .strip_prefix("listening on ")
        .expect("the server prints its URL")
        .to_string();
    let out = Command::new("node")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/clients/ws_client.js"))
        .arg(&url)
        .env("NODE_PATH", cache().join("npm/node_modules"))
        .output()
        .expect("node with @foxglove/ws-protocol (tools/setup.d/70-record.sh)");
    let ws: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|_| panic!("client output: {}", String::from_utf8_lossy(&out.stdout)));
    assert!(out.status.success(), "ws client: {ws}");
    let topics: Vec<&str> = ws["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["topic"].as_str().unwrap())
        .collect();
    for t in [
        "/hint/mocap/pose",
        "/hint/filter/estimate",
        "/hint/cue/direction",
        "/foxglove/scene",
        "/foxglove/log",
    ] {
        assert!(topics.contains(&t), "{t} not advertised: {topics:?}");
    }
    assert_eq!(
        ws["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["topic"] == "/foxglove/scene")
            .unwrap()["schemaName"],
        "foxglove.SceneUpdate"
    );
    let posterior = ws["decoded"]["/hint/filter/estimate"]["posterior"]
        .as_array()
        .expect("a decoded estimate");
    let p: f64 = posterior.iter().take(4).map(|x| x.as_f64().unwrap()).sum();
    assert!(
        (p - 1.0).abs() < 1e-6,
        "posterior over the 4 goals sums to {p}"
    );
    assert!(ws["decoded"]["/hint/mocap/pose"]["position"].is_array());
    stop(live);

    // The trial: the participant pushes, then speaks; let evidence flow.
    let (ok, out) = lab.ctl(&["start", "participant"]);
    assert!(ok, "starting the participant: {out}");
    std::thread::sleep(Duration::from_secs(6));
    signal(&rec_killed, libc::SIGKILL);
    let mut rec_killed = rec_killed;
    let _ = rec_killed.wait();
    std::thread::sleep(Duration::from_secs(6));
    stop(rec_a);
    drop(bus);
    lab.finish();

    // 2. Our reader and PyPI mcap agree on the whole file.
    let ra = file::read(&a).unwrap();
    assert!(ra.truncated.is_none(), "{:?}", ra.truncated);
    let ca = counts(&ra);
    let poses = ca["/hint/mocap/pose"];
    assert!(poses > 120 * 8, "{poses} poses in ~12 s at 120 Hz");
    assert!(
        ca.get("/hint/push/increment").copied().unwrap_or(0) > 0,
        "no push increments: {ca:?}"
    );
    assert!(
        ca.get("/foxglove/scene").copied().unwrap_or(0) > 10,
        "{ca:?}"
    );
    for m in [
        "hint.software",
        "hint.scene",
        "hint.lab",
        "hint.recording",
        "hint.drops",
    ] {
        assert!(
            ra.metadata.contains_key(m),
            "metadata {m} missing: {:?}",
            ra.metadata.keys()
        );
    }
    assert!(ra.metadata["hint.lab"].contains_key("filter.toml"));
    assert_eq!(
        ra.metadata["hint.recording"]
            .get("blimp")
            .map(String::as_str),
        Some("one"),
        "the recording names whose per-blimp topics it holds"
    );
    let py = python_read(&a);
    assert!(py["error"].is_null(), "{py}");
    let py_counts: BTreeMap<String, u64> = serde_json::from_value(py["counts"].clone()).unwrap();
    assert_eq!(py_counts, ca);
    assert!(py["metadata"]
        .as_array()
        .unwrap()
        .iter()
        .any(|m| m == "hint.drops"));
    assert!(py["first_estimate"]["posterior"].is_array());

    // CSV: one file per HINT topic, a row per message, a column per field.
    let csv_dir = dir.join("csv");
    let status = Command::new(bin("hint-record"))
        .args([
            "export",
            "--csv",
            csv_dir.to_str().unwrap(),
            a.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let pose_csv = std::fs::read_to_string(csv_dir.join("hint_mocap_pose.csv")).unwrap();
    let header = pose_csv.lines().next().unwrap();
    assert!(
        header.starts_with("log_time_ns,publish_time_ns,") && header.contains("position[2]"),
        "{header}"
    );
    assert_eq!(pose_csv.lines().count() as u64, poses + 1);
    assert!(
        !csv_dir.join("foxglove_drops.csv").exists(),
        "only HINT topics are exported"
    );

    // 3. The SIGKILLed recorder's file reads up to its last flushed chunk, in both readers.
    let rk = file::read(&killed).unwrap();
    let killed_poses = counts(&rk).get("/hint/mocap/pose").copied().unwrap_or(0);
    assert!(
        killed_poses > 120 * 3,
        "only {killed_poses} poses survived the kill"
    );
    let pk = python_read(&killed);
    let pk_poses = pk["counts"]["/hint/mocap/pose"].as_u64().unwrap_or(0);
    assert!(
        pk_poses + 120 >= killed_poses && pk_poses > 120 * 3,
        "PyPI mcap read {pk_poses} poses of {killed_poses}: {pk}"
    );

    // 4. record → replay → record: the same messages (headers aside), none lost.
    let d2 = fresh_domain("rt");
    let b = dir.join("b.mcap");
    let rec_b = recorder(&b, d2.name(), &[]);
    {
        let bus2 = Bus::open(&hint_bus::BusConfig::with_fixed_domain(
            "test-rt-probe",
            &d2,
        ))
        .unwrap();
        wait_for_subscribers(&bus2, 1);
    }
    let status = replay(&a, &d2, &["--rate", "3", "--wait-subscribers", "10"])
        .status()
        .unwrap();
    assert!(status.success());
    std::thread::sleep(Duration::from_millis(300));
    stop(rec_b);
    let rb = file::read(&b).unwrap();
    let (pa, pb) = (payloads(&ra), payloads(&rb));
    assert_eq!(pa.keys().collect::<Vec<_>>(), pb.keys().collect::<Vec<_>>());
    for (topic, msgs) in &pa {
        assert_eq!(msgs.len(), pb[topic].len(), "{topic}: message count");
        assert!(msgs == &pb[topic], "{topic}: the replayed messages differ");
    }
    let drops = &rb.metadata["hint.drops"];
    assert!(
        drops.values().all(|v| v.contains("lost 0 invalid 0")),
        "{drops:?}"
    );
    let _ = Bus::sweep(&d2);

    // 5. Replay the evidence into a fresh live filter: it recomputes the
    // recorded estimates; a filter with another push weight does not.
    let (same, text) = compare_with_live_filter(&a, &dir, "cmp", &[]);
    assert!(same && text.contains("identical"), "--compare:\n{text}");
    let (same, text) = compare_with_live_filter(&a, &dir, "cmpk", &["--set", "kappa_p=3"]);
    assert!(
        !same && text.contains("differ"),
        "--compare with kappa_p=3:\n{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hint-replay --compare` of `file` into a fresh `hint-filter run` (the
/// lab's scene and config, plus `filter_args`): (exit success, stdout).
fn compare_with_live_filter(
    file: &Path,
    dir: &Path,
    tag: &str,
    filter_args: &[&str],
) -> (bool, String) {
    let domain = fresh_domain(tag);
    let root = repo_root();
    let mut filter = Command::new(bin("hint-filter"))
        .args(["run", "--fresh", "--scene"])
        .arg(root.join("deploy/scenes/sim_lab.toml"))
        .arg("--config")
        .arg(root.join("deploy/lab/filter.toml"))
        .arg("--checkpoint")
        .arg(dir.join(format!("{tag}.ckpt")))
        .args(filter_args)
        .env("HINT_DOMAIN", domain.name())
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let out = replay(
        file,
        &domain,
        &[
            "--compare",
            "--rate",
            "4",
            "--wait-subscribers",
            "15",
            "--topics",
            "hint/push/increment,hint/cue/routed",
        ],
    )
    .output()
    .unwrap();
    signal(&filter, libc::SIGINT);
    let _ = filter.wait();
    let _ = Bus::sweep(&domain);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).to_string(),
    )
}
