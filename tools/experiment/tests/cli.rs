//! The built binary: same figures for any job count, the summary's stable form, plots written.

use std::path::Path;
use std::process::Command;

fn run(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_hint-experiment"))
        .args(args)
        .output()
        .expect("hint-experiment runs");
    assert!(
        out.status.success(),
        "hint-experiment {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 table")
}

/// `run` with a small filter, the output in `dir` and the summary in
/// `dir/summary.json` (returned with the table).
fn run_in(dir: &Path, args: &[&str]) -> (String, std::path::PathBuf) {
    let summary = dir.join("summary.json");
    let mut all = args.to_vec();
    all.extend([
        "--filter",
        "particles=400",
        "--out",
        dir.to_str().unwrap(),
        "--summary-json",
        summary.to_str().unwrap(),
    ]);
    (run(&all), summary)
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).expect("file written")).expect("valid JSON")
}

#[test]
fn one_job_and_two_jobs_write_the_same_trials_and_summary() {
    let dir = std::env::temp_dir().join(format!("hint-exp-jobs-{}", std::process::id()));
    let mut results = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.join(jobs);
        let summary = out.join("summary.json");
        let table = run(&[
            "exp1",
            "--trials",
            "4",
            "--seed",
            "9",
            "--jobs",
            jobs,
            "--no-plots",
            "--filter",
            "particles=400",
            "--out",
            out.to_str().unwrap(),
            "--summary-json",
            summary.to_str().unwrap(),
        ]);
        assert!(
            table.contains("combined") && table.contains("86%"),
            "{table}"
        );
        results.push((
            read_json(&out.join("exp1/trials.json")),
            read_json(&summary),
        ));
    }
    assert_eq!(results[0], results[1]);
    let exp1 = &results[0].1["exp1"];
    for m in ["push", "voice", "combined", "push+point"] {
        assert!(exp1[m]["success_rate"].is_f64(), "{exp1}");
        assert_eq!(
            exp1[m]["interactions_histogram"].as_array().unwrap().len(),
            5
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exp3_writes_its_bars_as_png_and_svg_and_merges_the_summary() {
    let dir = std::env::temp_dir().join(format!("hint-exp-plots-{}", std::process::id()));
    let summary = dir.join("summary.json");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&summary, r#"{"exp1": {"kept": true}}"#).unwrap();
    run_in(&dir, &["exp3", "--trials", "2"]);
    for ext in ["png", "svg"] {
        let p = dir.join("exp3").join(format!("mean_interactions.{ext}"));
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{}",
            p.display()
        );
    }
    let s = read_json(&summary);
    assert_eq!(s["exp1"]["kept"], true, "other keys survive: {s}");
    for prior in ["uniform", "helpful", "adversarial"] {
        assert!(s["exp3"][prior].get("mean_interactions").is_some(), "{s}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exp2_draws_its_scene_and_reports_success_and_collisions() {
    let dir = std::env::temp_dir().join(format!("hint-exp-scene-{}", std::process::id()));
    let (table, summary) = run_in(&dir, &["exp2", "--trials", "3", "--jobs", "2"]);
    assert!(table.contains("touched the obstacle"), "{table}");
    let png = dir.join("exp2/scene.png");
    assert!(std::fs::metadata(&png)
        .map(|m| m.len() > 10_000)
        .unwrap_or(false));
    let s = read_json(&summary);
    for key in ["success_rate", "collision_rate"] {
        let v = s["exp2"][key].as_f64().unwrap_or(-1.0);
        assert!((0.0..=1.0).contains(&v), "{key}: {s}");
    }
    let trials = read_json(&dir.join("exp2/trials.json"));
    let first = &trials[0];
    assert!(
        !first["trajectory"].as_array().unwrap().is_empty(),
        "exp2 records the path"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_session_run_reports_each_belief_condition_over_every_task() {
    let out = std::env::temp_dir().join(format!("hint-exp-session-{}", std::process::id()));
    let (table, summary) = run_in(&out, &["session", "--trials", "3", "--tasks", "5"]);
    for c in [
        "one belief",
        "new task, shapes kept",
        "new task, shapes redrawn",
    ] {
        assert!(table.contains(c), "{table}");
    }
    let figures = read_json(&summary)["session"].clone();
    let figures = figures.as_array().expect("one entry per condition");
    assert_eq!(figures.len(), 3, "{figures:?}");
    for f in figures {
        assert_eq!(f["tasks"], 15, "{f}");
    }
    // Only the conditions with a reset start tasks from the prior.
    assert_eq!(figures[0]["new_tasks"], 0, "{figures:?}");
    assert!(figures[2]["new_tasks"].as_u64().unwrap() > 0, "{figures:?}");
    let sessions = read_json(&out.join("session/sessions.json"));
    assert_eq!(sessions[0][1].as_array().unwrap().len(), 3, "3 sessions");
    assert!(out.join("session/success_rate.svg").exists());
    std::fs::remove_dir_all(&out).ok();
}
