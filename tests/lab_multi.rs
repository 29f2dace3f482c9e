//! Three blimps in one simulated lab (deploy/supervisord/sim-multi.conf): one
//! participant sends each blimp to its own goal — one by name only ("one, go
//! …"), two by pushes only, three by both — naming a blimp when turning to
//! speak to it; every blimp reaches its own target, and each filter took only
//! its own blimp's evidence.

use hint_system_tests::lab::{Lab, LabOptions, MULTI_SERVICES};
use std::time::Duration;

/// One target per blimp, in roster order (deploy/lab/multi/blimps.toml).
const BLIMPS: [&str; 3] = ["one", "two", "three"];
const TARGETS: [&str; 3] = ["door", "window", "shelf"];

#[test]
fn three_blimps_sent_by_name_and_push_each_reach_their_own_target() {
    let lab = Lab::start(
        "multi",
        LabOptions {
            targets: Some(TARGETS.to_vec()),
            seed: 1,
            conf: "deploy/supervisord/sim-multi.conf",
            services: &MULTI_SERVICES,
        },
    );
    let summary = lab.wait_trials(Duration::from_secs(300));
    let trials = summary["trials"].as_array().expect("one trial per blimp");
    assert_eq!(trials.len(), 3, "{summary}");
    for (i, t) in trials.iter().enumerate() {
        assert_eq!(t["blimp"], BLIMPS[i], "{summary}");
        assert_eq!(t["target"], TARGETS[i], "{summary}");
        assert_eq!(t["committed"], TARGETS[i], "{summary}");
        assert_eq!(t["reached"], true, "{summary}");
    }
    assert_eq!(
        summary["all_at_targets"],
        true,
        "{summary}\n{}",
        lab.log("participant")
    );

    // One was sent by name: the router gave the named cue to one, and one's
    // filter took it. Two was sent by pushes only: its filter took pushes and
    // no cue. Three took pushes from its own push detector.
    let attention = lab.log("attention");
    assert!(
        attention.contains("blimp=one named=true"),
        "no named cue routed to one:\n{attention}"
    );
    // (blimp, evidence, whether its filter committed on that evidence): one
    // was spoken to and never pushed, two pushed and never spoken to.
    let committed = [
        ("one", "hint", true),
        ("one", "push", false),
        ("two", "push", true),
        ("two", "hint", false),
        ("three", "push", true),
    ];
    for (blimp, evidence, expected) in committed {
        let log = lab.log(&format!("filter-{blimp}"));
        assert_eq!(
            log.contains(&format!("{evidence} committed")),
            expected,
            "filter-{blimp}: a {evidence} committed should be {expected}:\n{log}"
        );
    }
    let routed_to = |b: &str| attention.matches(&format!("blimp={b} named=")).count();
    let said_to = |b: &str| {
        lab.log("participant")
            .matches(&format!("blimp={b} named="))
            .count()
    };
    for b in BLIMPS {
        assert_eq!(
            routed_to(b),
            said_to(b),
            "cues said to {b} vs routed to {b}:\n{attention}"
        );
    }
    lab.finish();
}
