//! `hint-filter run` on a private domain, driven by hand: a push whose
//! detector dies mid-push (increments stop, no last one) is committed on
//! what arrived after a second, not left open for ever.

use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{monotonic_ns, topics, EvidenceKind, PushIncrement, PushSample};
use hint_system_tests::{bin, repo_root};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_push_whose_increments_stop_is_committed_on_what_arrived() {
    let domain = Domain::new(&format!("t-abandon-{}", std::process::id())).unwrap();
    let dir = std::env::temp_dir().join(format!("hint-{}", domain.name()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = std::fs::File::create(dir.join("filter.log")).unwrap();
    let mut filter = Command::new(bin("hint-filter"))
        .args(["run", "--fresh", "--scene"])
        .arg(repo_root().join("deploy/scenes/sim_lab.toml"))
        .arg("--checkpoint")
        .arg(dir.join("filter.ckpt"))
        .env("HINT_DOMAIN", domain.name())
        .stdin(Stdio::null())
        .stderr(log)
        .spawn()
        .unwrap();
    let commits = {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-pusher", &domain)).unwrap();
        let increments = bus.publisher(&topics::PUSH_INCREMENT).unwrap();
        let estimates = bus.subscriber(&topics::ESTIMATE).unwrap();
        // Wait for the filter's first estimate (it subscribes before it publishes).
        let start = Instant::now();
        while estimates.latest().unwrap().is_none() {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "no estimate from the filter"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        // A shove along +y (towards "window"), three increments of a 600-sample window, then silence.
        for step in 0..3u32 {
            let samples: Vec<PushSample> = (0..12)
                .map(|i| {
                    let k = (step * 12 + i) as f64;
                    PushSample {
                        stamp_ns: monotonic_ns(),
                        position: [0.0, 0.004 * k],
                        velocity: [0.0, 0.5],
                    }
                })
                .collect();
            increments
                .publish(PushIncrement::new(1, 600, step * 12, &samples, false).unwrap())
                .unwrap();
            std::thread::sleep(Duration::from_millis(100));
        }
        let sent_at = Instant::now();
        let mut push_estimates = Vec::new();
        while sent_at.elapsed() < Duration::from_secs(4) {
            while let Some(e) = estimates.receive().unwrap() {
                if e.evidence_kind() == Ok(EvidenceKind::Push) {
                    push_estimates.push((sent_at.elapsed(), e.commitments));
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        push_estimates
    };
    unsafe { libc::kill(filter.id() as i32, libc::SIGTERM) };
    let _ = filter.wait();
    let _ = Bus::sweep(&domain);
    let text = std::fs::read_to_string(dir.join("filter.log")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    // Three increments, each an estimate without commitment, then the
    // abandonment's, with one.
    let committed: Vec<_> = commits.iter().filter(|(_, c)| *c > 0).collect();
    assert_eq!(committed.len(), 1, "{commits:?}\n{text}");
    assert!(
        committed[0].0 >= Duration::from_millis(700),
        "committed before the push went quiet: {commits:?}"
    );
    assert!(text.contains("push abandoned"), "{text}");
}
