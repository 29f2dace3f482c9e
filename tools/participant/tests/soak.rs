//! The short soak: `tools/soak.sh` for five minutes with kills, as CI runs
//! it. It fails on a trial lost to a stall, a service that outgrew the
//! memory bound, or shared memory left behind (soak.sh's verdict), and here
//! also on a kill that was not made, or no trial begun after the last kill
//! and reached (the lab carried on). How many trials fit in the minutes is
//! the participant's pace and the machine's load, not what a soak judges:
//! no count is asserted.
//!
//! Needs the lab's binaries built (tools/test.sh builds every binary first)
//! and HINT's venv (tools/setup.sh). Under nextest it is in the `labs` test
//! group (.config/nextest.toml), which bounds the labs that run at once.

use std::path::PathBuf;
use std::process::Command;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn a_short_soak_with_kills_loses_no_trial_grows_no_service_and_leaves_nothing() {
    let out = std::env::temp_dir().join(format!("hint-soak-test-{}", std::process::id()));
    let status = Command::new("bash")
        .args([
            "tools/soak.sh",
            "--minutes",
            "5",
            "--kills",
            "3",
            "--no-build",
        ])
        .arg("--out")
        .arg(&out)
        .current_dir(repo())
        .status()
        .expect("running bash tools/soak.sh");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap_or_default();
    assert!(
        status.success(),
        "soak failed ({status}); kept in {}:\n{summary}",
        out.display()
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let kills = json["kills"].as_array().unwrap();
    assert_eq!(kills.len(), 3, "{summary}");
    assert_eq!(json["trials"]["stalled"], 0, "{summary}");
    let last_kill_s = kills
        .iter()
        .map(|k| k["t_s"].as_f64().unwrap())
        .fold(0.0, f64::max);
    let trials: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("trials.json")).unwrap()).unwrap();
    assert!(
        trials
            .iter()
            .any(|t| t["started_s"].as_f64().unwrap() > last_kill_s && t["reached"] == true),
        "no trial begun after the last kill (at {last_kill_s} s) reached its target:\n{summary}"
    );
    std::fs::remove_dir_all(&out).ok();
}
