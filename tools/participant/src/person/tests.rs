//! The session rules on a made-up clock: observations every 20 ms, no sleeping.

use super::*;
use hint_sim::{Participant, ParticipantParams, ParticipantTask, Strategy};

const TICK: f64 = 0.02;
const DESK: usize = 2;

fn goals() -> Vec<Vector2<f64>> {
    vec![
        Vector2::new(2.5, 0.0),  // door
        Vector2::new(0.0, 2.5),  // window
        Vector2::new(-2.5, 0.0), // desk
        Vector2::new(0.0, -2.5), // shelf
    ]
}

fn person(strategy: Strategy, max_cues: u32) -> Person {
    person_with(ParticipantParams::default(), strategy, max_cues)
}

/// Pushes of exactly `speed` straight at the target (no spread, no aim error).
fn exact_pusher(speed: f64) -> ParticipantParams {
    ParticipantParams {
        push_speed_mps: speed,
        push_speed_spread_mps: 0.0,
        push_direction_sd_deg: 0.0,
        ..ParticipantParams::default()
    }
}

fn person_with(params: ParticipantParams, strategy: Strategy, max_cues: u32) -> Person {
    let task = ParticipantTask {
        goals: goals(),
        target: DESK,
        obstacles: vec![],
        max_cues,
    };
    let p = Participant::new(params, strategy, task, 7, 0.0);
    Person::new(p, PersonRules::default(), goals()[DESK])
}

/// The world as the person sees it at one instant.
#[derive(Clone, Copy)]
struct World {
    position: Vector2<f64>,
    velocity: Vector2<f64>,
    committed_goal: usize,
    commitments: u64,
}

impl World {
    fn still() -> Self {
        Self {
            position: Vector2::zeros(),
            velocity: Vector2::zeros(),
            committed_goal: 0,
            commitments: 0,
        }
    }

    fn at(&self, t: f64) -> Observation {
        Observation {
            t,
            position: self.position,
            velocity: self.velocity,
            heading: 0.0,
            committed_goal: self.committed_goal,
            commitments: self.commitments,
        }
    }
}

/// Step from `from` to `to` s in a world that `world` says; the actions with their times.
fn run(
    p: &mut Person,
    from: f64,
    to: f64,
    mut world: impl FnMut(f64) -> World,
) -> Vec<(f64, Action)> {
    let mut out = Vec::new();
    let mut i = (from / TICK).round() as u64;
    loop {
        let t = i as f64 * TICK;
        if t >= to {
            return out;
        }
        if let Some(a) = p.step(&world(t).at(t)) {
            out.push((t, a));
        }
        i += 1;
    }
}

fn shove(a: &Action) -> Vector2<f64> {
    match a {
        Action::Push { delta_v } => *delta_v,
        Action::Say(w) => panic!("a word ({w:?}), not a push"),
        Action::Point { direction } => panic!("a point ({direction:?}), not a push"),
    }
}

#[test]
fn a_push_that_draws_no_commitment_is_followed_by_a_harder_one_after_a_human_delay() {
    // A feeble pusher (0.05 m/s): the first shove is firmed to the gentlest
    // a person gives (0.15), the next, unanswered, half as hard again.
    let mut p = person_with(exact_pusher(0.05), Strategy::Push, 5);
    let cues = run(&mut p, 0.0, 20.0, |_| World::still());
    assert!(cues.len() >= 2, "{cues:?}");
    let (t1, first) = cues[0];
    let (t2, second) = cues[1];
    // Patience (8 s) then a reaction time (0.8 ± 0.3 s).
    let gap = t2 - t1;
    assert!((8.5 - TICK..=9.1 + TICK).contains(&gap), "{gap}");
    assert!((shove(&first).norm() - 0.15).abs() < 1e-9, "{first:?}");
    assert!((shove(&second).norm() - 0.225).abs() < 1e-9, "{second:?}");
    assert!(shove(&second).x < 0.0, "still towards the desk: {second:?}");
    assert_eq!(p.retries(), 2);
}

#[test]
fn cues_that_draw_nothing_stop_at_the_trials_limit() {
    let rules = PersonRules {
        max_shove_mps: 0.3,
        ..PersonRules::default()
    };
    let task = ParticipantTask {
        goals: goals(),
        target: DESK,
        obstacles: vec![],
        max_cues: 3,
    };
    let inner = Participant::new(exact_pusher(0.05), Strategy::Push, task, 7, 0.0);
    let mut p = Person::new(inner, rules, goals()[DESK]);
    let cues = run(&mut p, 0.0, 120.0, |_| World::still());
    assert_eq!(cues.len(), 3);
    assert_eq!(p.phase(), ParticipantPhase::GaveUp);
    // Each unanswered push harder than the last, up to the hardest (0.3).
    let speeds: Vec<f64> = cues.iter().map(|(_, a)| shove(a).norm()).collect();
    let expected = [0.15, 0.225, 0.3];
    for (s, e) in speeds.iter().zip(expected) {
        assert!((s - e).abs() < 1e-9, "{speeds:?}");
    }
}

#[test]
fn a_shove_on_a_blimp_already_drifting_the_right_way_is_still_a_jolt_that_way() {
    // The blimp drifts towards the desk at the speed the person would give
    // it: the participant's own Δv is nearly nothing.
    let mut p = person_with(exact_pusher(0.4), Strategy::Push, 5);
    let drifting = World {
        velocity: Vector2::new(-0.4, 0.0),
        ..World::still()
    };
    let cues = run(&mut p, 0.0, 2.0, |_| drifting);
    let dv = shove(&cues[0].1);
    assert!((dv - Vector2::new(-0.15, 0.0)).norm() < 1e-9, "{dv:?}");
}

#[test]
fn a_spoken_word_that_draws_nothing_is_followed_by_another_sooner_than_a_push() {
    let mut p = person(Strategy::Voice, 5);
    let cues = run(&mut p, 0.0, 8.0, |_| World::still());
    assert!(cues.len() >= 2, "{cues:?}");
    assert!(cues.iter().all(|(_, a)| matches!(a, Action::Say(_))));
    let gap = cues[1].0 - cues[0].0;
    assert!((4.5 - TICK..=5.1 + TICK).contains(&gap), "{gap}");
}

#[test]
fn a_pointing_hand_that_draws_nothing_is_followed_by_another_at_the_target() {
    let mut p = person(Strategy::Point, 5);
    let cues = run(&mut p, 0.0, 8.0, |_| World::still());
    assert!(cues.len() >= 2, "{cues:?}");
    for (_, a) in &cues {
        let Action::Point { direction } = a else {
            panic!("a point, not {a:?}");
        };
        // From the blimp at the origin straight at the desk, (−2.5, 0).
        assert!(
            (direction - Vector2::new(-1.0, 0.0)).norm() < 1e-9,
            "{direction:?}"
        );
    }
    // The point's patience (5 s) and a reaction time (0.5–1.1 s).
    let gap = cues[1].0 - cues[0].0;
    assert!((5.5 - TICK..=6.1 + TICK).contains(&gap), "{gap}");
}

/// Push at ~1 s, committed at 6 s, the blimp flying towards the desk until
/// `turns_at`, then towards the door.
fn flies_to_desk_then_door(turns_at: f64) -> impl FnMut(f64) -> World {
    move |t| {
        if t < 6.0 {
            World::still()
        } else if t < turns_at {
            World {
                position: Vector2::new(-0.3 * (t - 6.0), 0.0),
                velocity: Vector2::new(-0.3, 0.0),
                committed_goal: DESK,
                commitments: 1,
            }
        } else {
            World {
                position: Vector2::new(-0.3 * (turns_at - 6.0) + 0.3 * (t - turns_at), 0.0),
                velocity: Vector2::new(0.3, 0.0),
                committed_goal: 0,
                commitments: 1,
            }
        }
    }
}

#[test]
fn a_satisfied_person_who_sees_the_blimp_fly_away_cues_again() {
    let mut p = person(Strategy::Combined, 5);
    let cues = run(&mut p, 0.0, 12.0, flies_to_desk_then_door(10.0));
    assert_eq!(cues.len(), 1, "one push, then satisfied: {cues:?}");
    assert_eq!(p.phase(), ParticipantPhase::Satisfied);
    let more = run(&mut p, 12.0, 16.0, flies_to_desk_then_door(10.0));
    assert_eq!(more.len(), 1, "{more:?}");
    // Doubt for 2 s, then a reaction time; Combined speaks after the first push.
    let t = more[0].0;
    assert!((12.5..=13.2).contains(&t), "{t}");
    assert!(matches!(more[0].1, Action::Say(_)));
}

#[test]
fn a_satisfied_person_who_sees_the_blimp_at_rest_at_another_goal_cues_again() {
    // The blimp flies to the desk's neighbour, the window, and stops there;
    // its measured velocity is noise that points now here, now there.
    let mut p = person(Strategy::Combined, 5);
    run(&mut p, 0.0, 12.0, flies_to_desk_then_door(f64::INFINITY));
    assert_eq!(p.phase(), ParticipantPhase::Satisfied);
    let at_window = |t: f64| {
        let k = (t / TICK).round() as i32;
        let noise = 0.04 * Vector2::new(((k * 7) % 5 - 2) as f64, ((k * 3) % 5 - 2) as f64) / 2.0;
        World {
            position: Vector2::new(0.0, 2.5),
            velocity: noise,
            committed_goal: 1,
            commitments: 1,
        }
    };
    let more = run(&mut p, 12.0, 16.0, at_window);
    assert_eq!(more.len(), 1, "{more:?}");
    assert!((12.5..=15.2).contains(&more[0].0), "{more:?}");
}

#[test]
fn a_satisfied_person_watching_the_blimp_close_on_the_target_does_nothing() {
    let mut p = person(Strategy::Combined, 5);
    let cues = run(&mut p, 0.0, 14.0, flies_to_desk_then_door(f64::INFINITY));
    assert_eq!(cues.len(), 1, "{cues:?}");
    assert_eq!(p.phase(), ParticipantPhase::Satisfied);
    assert_eq!(p.retries(), 0);
}

#[test]
fn a_push_that_was_taken_up_resets_how_hard_the_next_one_is() {
    let mut p = person(Strategy::Push, 5);
    run(&mut p, 0.0, 10.0, |_| World::still());
    assert!(p.shove_floor() > 0.15, "one push unanswered");
    run(&mut p, 10.0, 20.0, |t| World {
        commitments: if t >= 15.0 { 1 } else { 0 },
        ..World::still()
    });
    assert!((p.shove_floor() - 0.15).abs() < 1e-12);
}

#[test]
fn rules_out_of_range_are_named() {
    let r = PersonRules {
        harder_factor: 0.5,
        ..PersonRules::default()
    };
    assert_eq!(r.validate().unwrap_err().field, "harder_factor");
    assert!(PersonRules::default().validate().is_ok());
}
