//! `hint-filter replay` driven through a pipe, one line at a time.

use hint_system_tests::{bin, repo_root, LineProcess};
use serde_json::Value;
use std::process::Command;

fn scene() -> std::path::PathBuf {
    repo_root().join("deploy/scenes/three_goals.toml")
}

fn replay(extra: &[&str]) -> LineProcess {
    LineProcess::spawn(
        Command::new(bin("hint-filter"))
            .arg("replay")
            .arg("--scene")
            .arg(scene())
            .args(["--seed", "3"])
            .args(extra),
    )
}

/// A straight push from the origin along (dx, dy) at 0.3 m/s, as `n` increments of 12 samples.
fn push_lines(dx: f64, dy: f64, n: usize) -> Vec<String> {
    let norm = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = (dx / norm * 0.3, dy / norm * 0.3);
    (0..n)
        .map(|i| {
            let xs: Vec<[f64; 2]> = (0..12)
                .map(|t| {
                    let s = (12 * i + t) as f64 / 120.0;
                    [ux * s, uy * s]
                })
                .collect();
            serde_json::json!({"type": "push", "x": xs, "v": vec![[ux, uy]; 12], "last": i + 1 == n})
                .to_string()
        })
        .collect()
}

const RIGHT: &str = r#"{"type":"dir","source":"voice","d":[0,1],"pos":[0,0],"heading_deg":0}"#;

fn posterior(v: &Value) -> Vec<f64> {
    v["posterior"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_f64().unwrap())
        .collect()
}

#[test]
fn answers_each_line_before_the_next_is_sent() {
    let mut p = replay(&[]);
    // Push ahead in three increments: only the last commits.
    let lines = push_lines(1.0, 0.0, 3);
    for (i, line) in lines.iter().enumerate() {
        let a = p.ask(line);
        assert_eq!(a["step"], (i + 1) as u64);
        assert_eq!(a["committed"], i == 2, "{a}");
    }
    // "Go right" from the origin facing +x: the goal at (2, -2) is on the right.
    let a = p.ask(RIGHT);
    assert_eq!(a["committed"], true);
    assert_eq!(a["goal_name"], "right", "{a}");
    assert_eq!(a["goal"], 2);
    let post = posterior(&a);
    assert_eq!(post.len(), 3);
    assert!((post.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert!(a["A"][0][0].is_f64() && a["theta1_deg"].is_f64() && a["r"].is_f64());
    assert!(
        a["varsigma"].as_f64().unwrap() < 1.0,
        "a push has set ς: {a}"
    );
    assert!(p.finish().success());
}

#[test]
fn a_bad_line_gets_an_error_and_leaves_the_filter_unchanged() {
    let mut clean = replay(&[]);
    let mut noisy = replay(&[]);
    let bad = [
        "not json",
        r#"{"type":"dir","d":[0,0],"pos":[0,0],"heading_deg":0}"#,
        r#"{"type":"push","x":[],"v":[],"last":true}"#,
        r#"{"type":"push","x":[[0,0]],"v":[[0.1,0],[0.1,0]]}"#,
        r#"{"type":"warp","d":[1,0]}"#,
        r#"{"type":"dir","d":[1,0],"pos":[0,0],"heading_deg":0,"volume":11}"#,
    ];
    for line in push_lines(1.0, -1.0, 2)
        .iter()
        .map(String::as_str)
        .chain([RIGHT])
    {
        for b in bad {
            let e = noisy.ask(b);
            assert!(e["error"].is_string(), "{e}");
            assert!(e.get("goal").is_none());
        }
        // The same answer, bit for bit, as a filter that never saw the bad lines.
        assert_eq!(noisy.ask(line), clean.ask(line));
    }
}

#[test]
fn a_fixed_seed_replays_the_golden_session() {
    let input =
        std::fs::read_to_string(repo_root().join("tests/golden/replay_three_goals.in.jsonl"))
            .unwrap();
    let golden_path = repo_root().join("tests/golden/replay_three_goals.out.jsonl");
    let mut p = replay(&[]);
    let answers: Vec<String> = input.lines().map(|l| p.ask(l).to_string()).collect();
    let got = answers.join("\n") + "\n";
    if std::env::var_os("HINT_BLESS").is_some() {
        std::fs::write(&golden_path, &got).unwrap();
    }
    let want = std::fs::read_to_string(&golden_path).unwrap();
    assert_eq!(
        got,
        want,
        "output differs from {} (HINT_BLESS=1 to update after an intended change)",
        golden_path.display()
    );
}

#[test]
fn a_bad_parameter_is_refused_naming_it() {
    let out = Command::new(bin("hint-filter"))
        .args(["replay", "--scene"])
        .arg(scene())
        .args(["--set", "sigma_d_deg=-3"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sigma_d_deg"), "{err}");
    let help = Command::new(bin("hint-filter"))
        .args(["replay", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("--scene") && help.contains("forward") && help.contains("right"),
        "{help}"
    );
}
