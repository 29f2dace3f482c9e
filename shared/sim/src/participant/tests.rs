use super::*;

fn quiet() -> ParticipantParams {
    ParticipantParams {
        reaction_jitter_s: 0.0,
        push_direction_sd_deg: 0.0,
        coarse_push_sd_deg: 0.0,
        push_speed_spread_mps: 0.0,
        bearing_judgement_sd_deg: 0.0,
        perception: IntentPerception::Exact,
        left_right_slip_rate: 0.0,
        ..ParticipantParams::default()
    }
}

fn obs(t: f64, heading: f64, committed_goal: usize, commitments: u64) -> Observation {
    Observation {
        t,
        position: Vector2::zeros(),
        velocity: Vector2::zeros(),
        heading,
        committed_goal,
        commitments,
    }
}

fn task(
    goals: Vec<Vector2<f64>>,
    target: usize,
    obstacles: Vec<Circle>,
    max_cues: u32,
) -> ParticipantTask {
    ParticipantTask {
        goals,
        target,
        obstacles,
        max_cues,
    }
}

fn participant(strategy: Strategy, goals: Vec<Vector2<f64>>, target: usize) -> Participant {
    Participant::new(quiet(), strategy, task(goals, target, vec![], 5), 1, 0.0)
}

#[test]
fn a_voice_participant_says_right_for_a_target_on_the_robots_right() {
    // z-up world, robot at the origin facing +x: (0, −2) is on its right.
    let mut p = participant(
        Strategy::Voice,
        vec![Vector2::new(0.0, -2.0), Vector2::new(0.0, 2.0)],
        0,
    );
    assert_eq!(p.step(&obs(0.0, 0.0, 1, 0)), None, "waits a reaction time");
    assert_eq!(p.step(&obs(1.0, 0.0, 1, 0)), Some(Action::Say(Word::Right)));
    let mut p = participant(
        Strategy::Voice,
        vec![Vector2::new(0.0, -2.0), Vector2::new(0.0, 2.0)],
        1,
    );
    assert_eq!(p.step(&obs(1.0, 0.0, 0, 0)), Some(Action::Say(Word::Left)));
}

#[test]
fn combined_pushes_toward_the_target_first_then_speaks() {
    let goals = vec![Vector2::new(2.0, 0.0), Vector2::new(0.0, -2.0)];
    let mut p = participant(Strategy::Combined, goals, 1);
    let a = p.step(&obs(1.0, 0.0, 0, 0)).unwrap();
    match a {
        Action::Push { delta_v } => {
            assert!(
                (delta_v - Vector2::new(0.0, -0.4)).norm() < 1e-12,
                "{delta_v}"
            )
        }
        other => panic!("expected a push, got {other:?}"),
    }
    // The push commits to the wrong goal; after watching, the participant speaks.
    assert_eq!(p.step(&obs(6.0, 0.0, 0, 1)), None);
    assert!(matches!(p.phase(), ParticipantPhase::Watching { .. }));
    assert_eq!(p.step(&obs(9.1, 0.0, 0, 1)), None);
    assert_eq!(
        p.step(&obs(10.0, 0.0, 0, 1)),
        Some(Action::Say(Word::Right))
    );
    assert_eq!(p.cues(), 2);
}

#[test]
fn the_participant_is_satisfied_only_after_watching_the_right_commitment() {
    let goals = vec![Vector2::new(2.0, 0.0), Vector2::new(0.0, -2.0)];
    let mut p = participant(Strategy::Push, goals, 0);
    assert!(p.step(&obs(1.0, 0.0, 1, 0)).is_some());
    p.step(&obs(6.0, 0.0, 0, 1));
    assert!(!p.done());
    p.step(&obs(9.0, 0.0, 0, 1));
    assert_eq!(p.phase(), ParticipantPhase::Satisfied);
}

#[test]
fn the_participant_gives_up_after_the_allowed_cues() {
    let goals = vec![Vector2::new(2.0, 0.0), Vector2::new(0.0, -2.0)];
    let mut p = Participant::new(quiet(), Strategy::Voice, task(goals, 0, vec![], 2), 1, 0.0);
    let mut t = 0.0;
    let mut commits = 0;
    while !p.done() && t < 100.0 {
        if p.step(&obs(t, 0.0, 1, commits)).is_some() {
            commits += 1;
        }
        t += 0.1;
    }
    assert_eq!(p.phase(), ParticipantPhase::GaveUp);
    assert_eq!(p.cues(), 2);
}

#[test]
fn a_blocked_target_gets_a_waypoint_push_then_a_left_or_right() {
    let goals = vec![
        Vector2::new(4.0, 0.0),
        Vector2::new(2.0, 2.2),
        Vector2::new(2.0, -2.2),
    ];
    let obstacles = vec![Circle {
        center: Vector2::new(2.0, 0.0),
        radius: 0.6,
    }];
    let mut p = Participant::new(
        quiet(),
        Strategy::Combined,
        task(goals.clone(), 0, obstacles, 5),
        4,
        0.0,
    );
    let Some(Action::Push { delta_v }) = p.step(&obs(1.0, 0.0, 0, 0)) else {
        panic!("expected a push")
    };
    let to_left = goals[1].normalize();
    let to_right = goals[2].normalize();
    let d = delta_v.normalize();
    assert!(
        (d - to_left).norm() < 1e-9 || (d - to_right).norm() < 1e-9,
        "{d}"
    );
    let went_left = (d - to_left).norm() < 1e-9;
    // The robot now faces its waypoint; straight on would be "straight", but
    // the participant redirects with a side word.
    let heading = d.y.atan2(d.x);
    p.step(&obs(6.0, heading, 1, 1));
    let word = p.step(&obs(10.0, heading, 1, 1));
    let word = word.or_else(|| p.step(&obs(11.0, heading, 1, 1)));
    let expect = if went_left { Word::Right } else { Word::Left };
    assert_eq!(word, Some(Action::Say(expect)));
}

#[test]
fn from_motion_the_participant_reads_the_goal_the_robot_flies_toward() {
    let goals = vec![
        Vector2::new(3.0, 0.0),
        Vector2::new(0.0, 3.0),
        Vector2::new(-3.0, 0.0),
    ];
    let params = ParticipantParams {
        perception: IntentPerception::Motion,
        ..quiet()
    };
    let p = Participant::new(params, Strategy::Push, task(goals, 0, vec![], 5), 1, 0.0);
    let mut o = obs(5.0, 0.0, 2, 1);
    // Committed to goal 2, but flying toward goal 1 (a curved path): it looks like goal 1.
    o.velocity = Vector2::new(0.05, 0.3);
    assert_eq!(p.perceived_goal(&o), 1);
    // Stopped next to goal 0: it is there.
    o.velocity = Vector2::zeros();
    o.position = Vector2::new(2.8, 0.1);
    assert_eq!(p.perceived_goal(&o), 0);
}
