//! The real `hint-attention` on the bus with the three-blimp roster and
//! `--state`: "two, left" gives two the attention; after kill -9 and a
//! restart, an unaddressed "left" still goes to two, and the restarted
//! router says so on `hint/cue/attention`. With its file gone, a restarted
//! router holds nobody and drops the unaddressed cue (so it is the file
//! that carried the attention).

use hint_attention::testing::{id, left};
use hint_bus::{Bus, BusConfig, Domain, TopicSubscriber, DOMAIN_ENV};
use hint_msgs::{topics, Attention, DirectionalHint, Pose};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

const BLIMPS: [&str; 3] = ["one", "two", "three"];

fn roster() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/lab/multi/blimps.toml")
}

fn start_router(domain: &Domain, state: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hint-attention"))
        .arg("--roster")
        .arg(roster())
        .arg("--state")
        .arg(state)
        .env(DOMAIN_ENV, domain.name())
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("starting hint-attention")
}

/// Every blimp's pose at 20 Hz (the router expresses a cue in its addressee's frame).
fn publish_poses(domain: Domain, stop: Arc<AtomicBool>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-poses", &domain)).unwrap();
        let pubs: Vec<_> = BLIMPS
            .iter()
            .map(|b| bus.publisher_for(&topics::POSE, &id(b)).unwrap())
            .collect();
        while !stop.load(Ordering::Relaxed) {
            for p in &pubs {
                p.publish(Pose::tracked([0.0, 0.0, 1.0], [0.0; 3], 0.0))
                    .unwrap();
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    })
}

struct Cleanup {
    child: Child,
    stop: Arc<AtomicBool>,
    poses: Option<std::thread::JoinHandle<()>>,
    domain: Domain,
    dir: PathBuf,
}

impl Cleanup {
    fn kill_router(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Cleanup {
    fn drop(&mut self) {
        self.kill_router();
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.poses.take() {
            let _ = t.join();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
        let _ = Bus::sweep(&self.domain);
    }
}

fn wait_for(what: &str, timeout: Duration, mut ok: impl FnMut() -> bool) {
    let deadline = Instant::now() + timeout;
    while !ok() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for a router's attention message holding `holder` (None: nobody).
fn wait_attention(attention: &TopicSubscriber<Attention>, holder: Option<&str>) {
    wait_for(
        &format!("attention on {holder:?}"),
        Duration::from_secs(20),
        || {
            std::iter::from_fn(|| attention.receive().unwrap())
                .any(|a| a.blimp().map(|b| b.to_string()).as_deref() == holder)
        },
    );
}

/// How many cues each blimp got within `window`.
fn routed_counts(routed: &[TopicSubscriber<DirectionalHint>], window: Duration) -> Vec<usize> {
    let until = Instant::now() + window;
    let mut counts = vec![0; routed.len()];
    while Instant::now() < until {
        for (c, r) in counts.iter_mut().zip(routed) {
            while r.receive().unwrap().is_some() {
                *c += 1;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    counts
}

#[test]
fn a_restarted_router_carries_on_with_the_attention_it_had() {
    let domain = Domain::new(&format!("t{}_attn_restart", std::process::id())).unwrap();
    let dir = std::env::temp_dir().join(format!("hint-attn-restart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let state = dir.join("state/hint-attention.state");
    let stop = Arc::new(AtomicBool::new(false));
    let mut run = Cleanup {
        child: start_router(&domain, &state),
        poses: Some(publish_poses(domain.clone(), stop.clone())),
        stop,
        domain: domain.clone(),
        dir: dir.clone(),
    };
    let bus = Bus::open(&BusConfig::with_fixed_domain("test-person", &domain)).unwrap();
    let hints = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
    let attention = bus.subscriber(&topics::ATTENTION).unwrap();
    let routed: Vec<_> = BLIMPS
        .iter()
        .map(|b| bus.subscriber_for(&topics::ROUTED_HINT, &id(b)).unwrap())
        .collect();

    wait_attention(&attention, None);
    hints.publish(left(1, Some("two"))).unwrap();
    wait_attention(&attention, Some("two"));
    assert_eq!(
        routed_counts(&routed, Duration::from_millis(300)),
        [0, 1, 0],
        "the named cue"
    );

    // kill -9, restart: the new router holds two from the start, and the
    // next unaddressed cue goes to two.
    run.kill_router();
    while attention.receive().unwrap().is_some() {}
    run.child = start_router(&domain, &state);
    wait_attention(&attention, Some("two"));
    hints.publish(left(2, None)).unwrap();
    assert_eq!(
        routed_counts(&routed, Duration::from_secs(1)),
        [0, 1, 0],
        "the unaddressed cue after the restart"
    );

    // Control: without the file a restarted router holds nobody and drops it.
    run.kill_router();
    std::fs::remove_file(&state).unwrap();
    while attention.receive().unwrap().is_some() {}
    run.child = start_router(&domain, &state);
    wait_attention(&attention, None);
    hints.publish(left(3, None)).unwrap();
    assert_eq!(
        routed_counts(&routed, Duration::from_secs(1)),
        [0, 0, 0],
        "an unaddressed cue with nobody holding the attention"
    );
}
