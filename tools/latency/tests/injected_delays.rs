//! hint-latency against a test publisher that plays the lab's pipeline with
//! known delays, in a private domain: each hop's reported median must be the
//! delay put in (stamps set back by a known amount, or a real sleep between
//! two publishes), the counts must match what was sent, and a broken budget
//! must name its hop and exit with code 3 (one that holds, not).

use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{
    monotonic_ns, topics, DirectionalHint, Estimate, EvidenceKind, HintSource, Intent, Label, Pose,
    PushIncrement, PushSample, Setpoint, SetpointMode,
};
use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::support;
use support::{hop, topic};

const MS: u64 = 1_000_000;
const ROUNDS: u64 = 60;

fn estimate(kind: EvidenceKind, evidence_stamp_ns: u64) -> Estimate {
    let i = Intent::new(0, [2.0, 0.0], [-1.0, 0.0, 0.0, -0.5], 0.2, 1.7, 0.5);
    Estimate::new(1, i, i, 0.0, &[0.5, 0.5], kind, evidence_stamp_ns).unwrap()
}

/// The median of a hop in ms, asserting it lies in [lo, hi].
fn assert_p50(summary: &Value, id: &str, lo: f64, hi: f64) {
    let p50 = hop(summary, id)["p50_us"].as_f64().unwrap() / 1e3;
    assert!(
        (lo..=hi).contains(&p50),
        "{id}: p50 {p50:.3} ms not in [{lo}, {hi}] ms"
    );
}

#[test]
fn reported_hops_agree_with_injected_delays_and_a_broken_budget_fails_the_run() {
    let domain = Domain::new(&format!("t-latency-inject-{}", std::process::id())).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hint-latency"))
        .args(["--domain", domain.name(), "--format", "json", "--quiet"])
        .args(["--budget", "estimate_to_setpoint:p50=1ms"]) // breaks: 4 ms are injected
        .args(["--budget", "mocap_to_pose:p99=50ms"]) // holds
        .env_remove("RUST_LOG")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting hint-latency");

    let sent = {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-pipeline", &domain)).unwrap();
        let poses = bus.publisher(&topics::POSE).unwrap();
        let increments = bus.publisher(&topics::PUSH_INCREMENT).unwrap();
        let estimates = bus.publisher(&topics::ESTIMATE).unwrap();
        let setpoints = bus.publisher(&topics::SETPOINT).unwrap();
        let said = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
        let routed = bus.publisher(&topics::ROUTED_HINT).unwrap();
        let up = Instant::now();
        while [
            poses.subscriber_count(),
            increments.subscriber_count(),
            estimates.subscriber_count(),
            setpoints.subscriber_count(),
            said.subscriber_count(),
            routed.subscriber_count(),
        ]
        .contains(&0)
        {
            assert!(
                up.elapsed() < Duration::from_secs(20),
                "hint-latency did not subscribe"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        // A heartbeat first: seq 0 means "no estimate" in a setpoint.
        estimates.publish(estimate(EvidenceKind::None, 0)).unwrap();
        for round in 0..ROUNDS {
            let mut pose = Pose::tracked([0.01 * round as f64, 0.0, 1.0], [0.1, 0.0, 0.0], 0.0);
            pose.header.source_stamp_ns = monotonic_ns() - MS; // mocap → pose: 1 ms
            let pose = poses.publish(pose).unwrap();
            let e = if round % 2 == 0 {
                let sample = PushSample {
                    stamp_ns: pose.header.stamp_ns,
                    position: [pose.position[0], 0.0],
                    velocity: [0.1, 0.0],
                };
                let mut inc = PushIncrement::new(round, 600, 0, &[sample], false).unwrap();
                inc.header.source_stamp_ns = monotonic_ns() - 3 * MS; // pose → increment: 3 ms
                increments.publish(inc).unwrap();
                let mut e = estimate(EvidenceKind::Push, monotonic_ns() - 5 * MS); // 5 ms
                e.header.source_stamp_ns = pose.header.stamp_ns;
                e
            } else {
                // A cue said, then given to the blimp 3 ms later (a real sleep).
                let cue = DirectionalHint::new(
                    HintSource::Voice,
                    Label::new("decoder", "test").unwrap(),
                    round,
                    [0.0, 1.0],
                    [0.0, 0.0],
                    0.0,
                    1.0,
                );
                said.publish(cue).unwrap();
                std::thread::sleep(Duration::from_millis(3));
                routed.publish(cue).unwrap();
                estimate(EvidenceKind::Hint, monotonic_ns() - 2 * MS) // hint → estimate: 2 ms
            };
            let e = estimates.publish(e).unwrap();
            std::thread::sleep(Duration::from_millis(4)); // estimate → setpoint: 4 ms
            let mut s = Setpoint::new(SetpointMode::Streaming, [0.1, 0.0, 0.0], 0.0, e.header.seq);
            s.header.source_stamp_ns = monotonic_ns() - 7 * MS; // mocap → setpoint: 7 ms
            setpoints.publish(s).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        // Let the last messages arrive before the stop.
        std::thread::sleep(Duration::from_millis(300));
        ROUNDS
    };
    // SIGTERM: the summary is written on the way out.
    // SAFETY: kill(2) of the child this test started.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let deadline = Instant::now() + Duration::from_secs(20);
    while child.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < deadline,
            "hint-latency did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}\nstderr: {stderr}",
            String::from_utf8_lossy(&out.stdout)
        )
    });

    // Stamps set back by a known amount: the hop is that amount plus microseconds.
    assert_p50(&summary, "mocap_to_pose", 1.0, 2.0);
    assert_p50(&summary, "pose_to_increment", 3.0, 4.0);
    assert_p50(&summary, "increment_to_estimate", 5.0, 6.0);
    assert_p50(&summary, "hint_to_estimate", 2.0, 3.0);
    assert_p50(&summary, "cue_to_routed", 3.0, 5.5);
    assert_p50(&summary, "mocap_to_setpoint", 7.0, 8.0);
    // A real 4 ms sleep between the estimate and the setpoint that flies it.
    assert_p50(&summary, "estimate_to_setpoint", 4.0, 6.5);
    assert_p50(&summary, "hint_to_setpoint", 6.0, 9.0);
    // The push chain: pose publish → setpoint = the sleep plus the publishes between.
    assert_p50(&summary, "push_to_setpoint", 4.0, 7.0);
    assert_eq!(hop(&summary, "mocap_to_pose")["n"], sent);
    assert_eq!(hop(&summary, "increment_to_estimate")["n"], sent / 2);
    assert_eq!(hop(&summary, "estimate_to_setpoint")["n"], sent);
    assert_eq!(hop(&summary, "cue_to_routed")["n"], sent / 2);

    let pose = topic(&summary, topics::POSE.name);
    assert_eq!(pose["received"], sent);
    assert_eq!(pose["lost"], 0);
    // One round every ≈ 14 ms or more: well under 72 Hz, well over 10 Hz.
    let rate = pose["rate_hz"].as_f64().unwrap();
    assert!((10.0..72.0).contains(&rate), "pose rate {rate}");
    assert_eq!(topic(&summary, topics::ESTIMATE.name)["received"], sent + 1);
    assert_eq!(
        topic(&summary, topics::DIRECTIONAL_HINT.name)["received"],
        sent / 2
    );

    let budgets = summary["budgets"].as_array().unwrap();
    assert_eq!(budgets[0]["held"], false, "{budgets:?}");
    assert_eq!(budgets[1]["held"], true, "{budgets:?}");
    assert_eq!(out.status.code(), Some(3), "stderr: {stderr}");
    assert!(
        stderr.contains("budget broken") && stderr.contains("estimate_to_setpoint"),
        "the broken hop is named: {stderr}"
    );
    assert!(
        !stderr.contains("mocap_to_pose"),
        "a budget that held is not reported broken: {stderr}"
    );
    assert!(summary["overhead"]["cpu_ms"].as_f64().unwrap() > 0.0);

    let left = Bus::sweep(&domain).unwrap();
    assert!(left.is_empty(), "stale shared memory: {left:?}");
}
