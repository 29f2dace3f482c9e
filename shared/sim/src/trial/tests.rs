use super::*;
use hint_intent::{FilterConfig, Goal};

pub(crate) fn setup(strategy: Strategy, target: usize, seed: u64) -> TrialSetup {
    let goals = [(3.0, 0.0), (0.0, 3.0), (0.0, -3.0), (-3.0, 0.0)];
    let scene = Scene::uniform(
        goals
            .iter()
            .enumerate()
            .map(|(i, (x, y))| Goal {
                name: format!("g{i}"),
                position: Vector2::new(*x, *y),
            })
            .collect(),
    )
    .unwrap();
    let filter = FilterConfig {
        particles: 400,
        ..FilterConfig::default()
    };
    TrialSetup {
        scene,
        obstacles: vec![],
        start_position: Vector2::zeros(),
        start_heading: 0.0,
        filter: filter.validate().unwrap(),
        mocap_rate_hz: filter.f_m_hz,
        filter_rate_hz: 10.0,
        sim: SimConfig::default(),
        strategy,
        target,
        max_cues: 5,
        seed,
        time_limit_s: 90.0,
        fly_to_arrival: false,
        trajectory_every: 12,
        questions: None,
    }
}

#[test]
fn a_clear_push_toward_one_of_four_goals_commits_to_it() {
    // Goals 90° apart and a 20° push noise: the first push nearly always wins.
    let hits = (0..6)
        .filter(|&s| {
            let r = run_trial(&setup(Strategy::Push, 2, s)).unwrap();
            r.cues_to_success == Some(1)
        })
        .count();
    assert!(hits >= 5, "{hits} of 6");
}

#[test]
fn a_push_window_commits_once_after_tau_seconds() {
    let r = run_trial(&setup(Strategy::Push, 1, 3)).unwrap();
    let c = &r.cues[0];
    assert!(matches!(c.cue, CueKind::Push { .. }));
    let span = c.t_committed.unwrap() - c.t_given;
    // 600 samples at 120 Hz after the push.
    assert!((span - 5.0).abs() < 1.5 / 120.0, "{span}");
    assert!((c.posterior.iter().sum::<f64>() - 1.0).abs() < 1e-9);
}

#[test]
fn a_word_is_applied_at_its_decode_time() {
    let r = run_trial(&setup(Strategy::Voice, 2, 5)).unwrap();
    let c = &r.cues[0];
    assert!(matches!(c.cue, CueKind::Say { .. }));
    let lag = c.t_committed.unwrap() - c.t_given;
    assert!(
        (lag - SimConfig::default().speech.decode_latency_s).abs() < 1.0 / 120.0 + 1e-9,
        "{lag}"
    );
}

#[test]
fn a_word_is_read_in_the_pose_it_was_said_from_and_a_hand_in_the_pose_then() {
    // After the push the blimp flies: a word said in flight reaches the
    // filter a decode latency later, read in the frame of where the person
    // saw it (hint-voice stamps the pose at the utterance), while a pointing
    // hand is turned into the frame of the pose when it is read.
    let (mut words, mut hands) = (0, 0);
    for seed in 0..12 {
        for strategy in [Strategy::Combined, Strategy::PushPoint] {
            let mut s = setup(strategy, 1, seed);
            // A coarse push that often misses, so that words and hands follow.
            s.sim.participant.coarse_push_sd_deg = 60.0;
            let r = run_trial(&s).unwrap();
            for c in r.cues.iter().skip(1) {
                let (Some(read), Some(then)) = (c.read_in, c.pose_at_commit) else {
                    continue;
                };
                let moved = (read[0] - then[0]).hypot(read[1] - then[1]);
                match c.cue {
                    CueKind::Say { .. } => {
                        words += 1;
                        assert!(moved > 0.0, "a word read in the pose at decoding: {c:?}");
                    }
                    CueKind::Point { .. } => {
                        hands += 1;
                        assert_eq!(read, then, "{c:?}");
                    }
                    _ => panic!("only directional cues are read in a pose: {c:?}"),
                }
            }
            assert!(r.cues[0].read_in.is_none(), "a push is read in no pose");
        }
    }
    assert!(words > 0 && hands > 0, "{words} words, {hands} hands");
}

#[test]
fn the_same_seed_gives_the_same_trial() {
    let a = run_trial(&setup(Strategy::Combined, 3, 11)).unwrap();
    let b = run_trial(&setup(Strategy::Combined, 3, 11)).unwrap();
    assert_eq!(a, b);
    let c = run_trial(&setup(Strategy::Combined, 3, 12)).unwrap();
    assert_ne!(a.trajectory, c.trajectory);
}

#[test]
fn a_robot_that_asks_gets_the_targets_name_as_evidence() {
    // Ratio 0 asks after every cue (at most every 10 s): the participant
    // answers with the target's name, and the filter commits to what it heard.
    let mut asked = 0;
    for seed in 0..4 {
        let mut s = setup(Strategy::Combined, 1, seed);
        s.questions = Some(QuestionPolicy {
            ratio: 0.0,
            min_interval_s: 10.0,
        });
        s.sim.speech.word_error_rate = 0.0;
        let r = run_trial(&s).unwrap();
        asked += r.questions;
        for c in &r.cues {
            if let CueKind::Answer { said, heard, .. } = c.cue {
                assert_eq!((said, heard), (1, 1), "names the target, heard exactly");
                assert_eq!(c.committed_goal, Some(1), "{:?}", c.posterior);
                let lag = c.t_committed.unwrap() - c.t_given;
                assert!((lag - s.sim.speech.decode_latency_s).abs() < 1.0 / 120.0 + 1e-9);
            }
        }
        if r.questions > 0 && !r.success {
            panic!("asked and answered, yet never committed to the target: {r:?}");
        }
    }
    assert!(asked > 0, "a question after the first push");
    // Without a policy the robot never asks.
    let r = run_trial(&setup(Strategy::Combined, 1, 0)).unwrap();
    assert_eq!(r.questions, 0);
    assert!(!r
        .cues
        .iter()
        .any(|c| matches!(c.cue, CueKind::Answer { .. })));
}
