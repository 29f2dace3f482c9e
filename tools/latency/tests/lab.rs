//! hint-latency against the running simulated lab (supervisord, the
//! participant flying a trial): every service's topic shows at its rate, the
//! lab's hops are timed, the hints it injects are timed through the router
//! and the filter, and the summary says what watching cost.

use hint_msgs::topics;
use hint_system_tests::lab::{Lab, LabOptions};
use serde_json::Value;
use std::process::Command;

use crate::support;
use support::{hop, topic};

/// Typed hints hint-latency says itself (one per 300 ms, within the 8 s).
const INJECTED: u64 = 5;

#[test]
fn the_running_lab_shows_its_rates_and_hops() {
    let lab = Lab::start("latency", LabOptions::default());
    let out = Command::new(env!("CARGO_BIN_EXE_hint-latency"))
        .args([
            "--domain",
            lab.domain.name(),
            "--duration",
            "8",
            "--format",
            "json",
        ])
        // Generous: a gate, not a benchmark (the figures are in BENCHMARKS.md).
        .args(["--budget", "mocap_to_setpoint:p50=50ms"])
        .args([
            "--inject-hints",
            &INJECTED.to_string(),
            "--hint-period-ms",
            "300",
        ])
        .env_remove("RUST_LOG")
        .output()
        .expect("running hint-latency");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "hint-latency failed: {stderr}");
    let summary: Value = serde_json::from_slice(&out.stdout).expect("a JSON summary");
    // Every injected hint went through the router to the filter and was
    // timed on both hops (the participant's own hints may add to them).
    assert!(
        stderr.contains(&format!("said {INJECTED} of {INJECTED} typed hints to one")),
        "{stderr}"
    );
    for id in ["cue_to_routed", "hint_to_estimate"] {
        let n = hop(&summary, id)["n"].as_u64().unwrap();
        assert!(
            n >= INJECTED,
            "{id}: {n} samples for {INJECTED} injected hints"
        );
    }
    let rate = |name: &str| topic(&summary, name)["rate_hz"].as_f64().unwrap();
    // hint-sim at 120 Hz; the radio decides on every input (each pose, each
    // estimate and push state), its tick only a heartbeat; the filter's
    // 10 Hz heartbeat.
    assert!(
        (100.0..=135.0).contains(&rate(topics::POSE.name)),
        "{}",
        rate(topics::POSE.name)
    );
    assert!(
        rate(topics::SETPOINT.name) >= 0.9 * rate(topics::POSE.name)
            && rate(topics::SETPOINT.name) <= 200.0,
        "setpoints {} Hz, poses {} Hz",
        rate(topics::SETPOINT.name),
        rate(topics::POSE.name)
    );
    assert!(
        rate(topics::ESTIMATE.name) >= 5.0,
        "{}",
        rate(topics::ESTIMATE.name)
    );
    let mocap_to_setpoint = hop(&summary, "mocap_to_setpoint");
    assert!(
        mocap_to_setpoint["n"].as_u64().unwrap() > 200,
        "{mocap_to_setpoint}"
    );
    hop(&summary, "mocap_to_pose");
    assert_eq!(summary["budgets"][0]["held"], true);
    let cpu = summary["overhead"]["cpu_percent"].as_f64().unwrap();
    assert!(cpu > 0.0 && cpu < 50.0, "own CPU {cpu} %");
    lab.finish();
}
