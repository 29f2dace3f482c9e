//! A whole trial in the live system under supervisord: the simulated
//! participant pushes, then speaks; the filter commits to the target and the
//! radio flies the blimp there.

use hint_msgs::{EvidenceKind, SetpointMode};
use hint_system_tests::lab::{Lab, LabOptions, SERVICES};
use std::time::Duration;

/// sim_lab.toml's goal order.
const GOALS: [&str; 4] = ["door", "window", "desk", "shelf"];

#[test]
fn a_push_then_voice_trial_commits_to_the_target_and_reaches_it() {
    let lab = Lab::start(
        "trial",
        LabOptions {
            targets: Some(vec!["window"]),
            seed: 1,
            ..Default::default()
        },
    );
    let trials = lab.wait_trials(Duration::from_secs(120));
    let t = &trials[0];
    assert_eq!(t["target"], "window", "{trials}");
    assert_eq!(t["committed"], "window", "{trials}");
    assert_eq!(t["reached"], true, "{trials}");

    let (kinds, committed_goal, streamed) = lab.probe().with(|r| {
        let kinds: Vec<EvidenceKind> = r
            .estimates
            .iter()
            .filter_map(|e| e.msg.evidence_kind().ok())
            .filter(|k| *k != EvidenceKind::None)
            .collect();
        let last = r.estimates.last().expect("estimates were seen").msg;
        let streamed = r.setpoints.iter().any(|s| {
            s.msg.mode() == Ok(SetpointMode::Streaming)
                && s.msg.velocity[0].hypot(s.msg.velocity[1]) > 0.1
        });
        (kinds, GOALS[last.committed.goal as usize], streamed)
    });
    // Push evidence first, then the voice hints (the participant's combined strategy).
    let first_push = kinds.iter().position(|k| *k == EvidenceKind::Push);
    let first_hint = kinds.iter().position(|k| *k == EvidenceKind::Hint);
    assert!(
        first_push.is_some(),
        "no push evidence reached the filter: {kinds:?}"
    );
    if let (Some(p), Some(h)) = (first_push, first_hint) {
        assert!(p < h, "a hint came before the first push: {kinds:?}");
    }
    assert_eq!(committed_goal, "window");
    assert!(
        streamed,
        "the radio never streamed a velocity towards a goal"
    );
    // Nothing had to be restarted.
    let supervisord = lab.log("supervisord");
    for s in SERVICES {
        assert!(
            !supervisord.contains(&format!("exited: {s} ")),
            "{s} exited during the trial:\n{supervisord}"
        );
    }
    lab.finish();
}
