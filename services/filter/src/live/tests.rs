//! The live filter in-process on a mock clock: the estimate's heartbeat,
//! and a push whose detector went silent ended after a second of the
//! test's clock, not of waiting.

use super::*;
use crate::questions::QuestionsConfig;
use crate::settings::{FilterSettings, Resolved};
use crate::task::TaskConfig;
use hint_intent::{FilterConfig, Goal, Scene};
use hint_msgs::PushSample;
use hint_service::testing::TestDomain;
use hint_service::{Harness, MockClock};
use nalgebra::Vector2;
use std::time::Duration;

struct World {
    increments: TopicPublisher<hint_msgs::PushIncrement>,
    hints: TopicPublisher<hint_msgs::DirectionalHint>,
    named: TopicPublisher<hint_msgs::NamedGoal>,
    questions: TopicSubscriber<hint_msgs::Question>,
    estimates: TopicSubscriber<Estimate>,
    dir: std::path::PathBuf,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

impl Drop for World {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn filter(name: &str) -> (Harness<Live>, World) {
    filter_asking(name, QuestionsConfig::default())
}

fn filter_asking(name: &str, questions: QuestionsConfig) -> (Harness<Live>, World) {
    let bus = TestDomain::new("hint-filter", &format!("filter-{name}"));
    let dir = std::env::temp_dir().join(bus.domain().name());
    std::fs::create_dir_all(&dir).unwrap();
    let goal = |name: &str, x: f64, y: f64| Goal {
        name: name.into(),
        position: Vector2::new(x, y),
    };
    let scene = Scene::uniform(vec![goal("door", 3.0, 0.0), goal("window", 0.0, 3.0)]).unwrap();
    let config = FilterConfig {
        particles: 200,
        ..FilterConfig::default()
    };
    let resolved = Resolved {
        scene,
        params: config.validate().unwrap(),
        config,
        task: TaskConfig::default(),
        questions,
    };
    let args = RunArgs {
        filter: FilterSettings {
            scene: "unused".into(),
            seed: 1,
            overrides: vec![],
        },
        checkpoint: dir.join("filter.ckpt"),
        fresh: true,
        no_new_task: false,
        heartbeat_hz: 10.0,
        service: ServiceArgs::default(),
    };
    let clock = MockClock::default();
    let (live, ports) = Live::open(bus.service(), &args, resolved, clock.now_ns()).unwrap();
    let world = World {
        increments: bus.test().publisher(&topics::PUSH_INCREMENT).unwrap(),
        hints: bus.test().publisher(&topics::ROUTED_HINT).unwrap(),
        named: bus.test().publisher(&topics::NAMED_GOAL).unwrap(),
        questions: bus.test().subscriber(&topics::QUESTION).unwrap(),
        estimates: bus.test().subscriber(&topics::ESTIMATE).unwrap(),
        dir,
        _bus: bus,
    };
    (Harness::new(live, ports, clock), world)
}

fn estimates(w: &World) -> Vec<Estimate> {
    std::iter::from_fn(|| w.estimates.receive().unwrap()).collect()
}

const MS: Duration = Duration::from_millis(1);

#[test]
fn without_evidence_the_estimate_goes_out_once_per_heartbeat() {
    let (mut h, w) = filter("heartbeat");
    // The estimate of the start (kept as history for late joiners) and the
    // first heartbeat, 100 ms later.
    h.step(101 * MS).unwrap();
    assert!(!estimates(&w).is_empty());
    h.step(98 * MS).unwrap();
    assert!(estimates(&w).is_empty(), "not before the next 100 ms");
    h.step(2 * MS).unwrap();
    assert_eq!(estimates(&w).len(), 1);
    h.step(100 * MS).unwrap();
    assert_eq!(estimates(&w).len(), 1);
}

#[test]
fn a_push_whose_increments_stop_for_a_second_is_committed_on_what_arrived() {
    let (mut h, w) = filter("abandon");
    // Two increments of a push towards the door (+x), then silence.
    for first in [0u32, 12] {
        let samples: Vec<PushSample> = (0..12)
            .map(|i| PushSample {
                stamp_ns: h.clock.now_ns() + i,
                position: [0.01 * (first + i as u32) as f64, 0.0],
                velocity: [0.3, 0.0],
            })
            .collect();
        let m = hint_msgs::PushIncrement::new(1, 600, first, &samples, false).unwrap();
        w.increments.publish_stamped(m, h.clock.now_ns()).unwrap();
        h.step(100 * MS).unwrap();
    }
    assert!(h.service.filter.push_active());
    let before = estimates(&w);
    assert!(
        before.iter().all(|e| e.commitments == 0),
        "no commitment mid-push"
    );
    // 0.9 s after the last increment the push is still under way ...
    for _ in 0..9 {
        h.step(100 * MS).unwrap();
    }
    assert!(h.service.filter.push_active());
    assert!(estimates(&w).iter().all(|e| e.commitments == 0));
    // ... past 1 s it is over, committed on the 24 samples that came.
    h.step(100 * MS).unwrap();
    h.step(MS).unwrap();
    assert!(!h.service.filter.push_active());
    let last = estimates(&w).pop().expect("the commitment was published");
    assert_eq!(last.commitments, 1);
    assert_eq!(last.committed.goal, 0, "the door");
}

/// "Forward-left" from the origin facing +x: the door (straight ahead) and
/// the window (on the left) equally far off it.
fn between_door_and_window(id: u64) -> hint_msgs::DirectionalHint {
    let decoder = hint_msgs::Label::new("decoder", "typed").unwrap();
    hint_msgs::DirectionalHint::new(
        hint_msgs::HintSource::Typed,
        decoder,
        id,
        [1.0, -1.0],
        [0.0, 0.0],
        0.0,
        1.0,
    )
}

/// That cue from the router, and a turn.
fn cue_between_door_and_window(h: &mut Harness<Live>, w: &World, id: u64) {
    w.hints
        .publish_stamped(between_door_and_window(id), h.clock.now_ns())
        .unwrap();
    h.step(MS).unwrap();
}

fn questions(w: &World) -> Vec<hint_msgs::Question> {
    std::iter::from_fn(|| w.questions.receive().unwrap()).collect()
}

fn asking() -> QuestionsConfig {
    QuestionsConfig {
        ask: true,
        ..QuestionsConfig::default()
    }
}

#[test]
fn a_cue_that_leaves_two_goals_close_makes_the_filter_ask_by_their_names() {
    let (mut h, w) = filter_asking("asks", asking());
    cue_between_door_and_window(&mut h, &w, 1);
    let asked = questions(&w);
    assert_eq!(asked.len(), 1, "{:?}", h.service.filter.posterior());
    let q = asked[0];
    assert_eq!((q.question_id, q.blimp.as_str().unwrap()), (1, "one"));
    let mut names = [
        q.first_name.as_str().unwrap(),
        q.second_name.as_str().unwrap(),
    ];
    names.sort();
    assert_eq!(names, ["door", "window"]);
    // A second such cue within 10 s asks nothing.
    cue_between_door_and_window(&mut h, &w, 2);
    assert!(questions(&w).is_empty());
}

#[test]
fn without_ask_in_the_config_the_filter_never_asks() {
    let (mut h, w) = filter("silent");
    cue_between_door_and_window(&mut h, &w, 1);
    assert!(questions(&w).is_empty());
}

#[test]
fn the_answer_is_evidence_for_the_goal_named_and_commits_to_it() {
    let (mut h, w) = filter_asking("answer", asking());
    cue_between_door_and_window(&mut h, &w, 1);
    let q = questions(&w).pop().expect("asked");
    estimates(&w);
    // The answer names the goal that was second, so it must move the belief.
    let second = q.second_name.as_str().unwrap().to_string();
    let decoder = hint_msgs::Label::new("decoder", "participant").unwrap();
    let answer = hint_msgs::NamedGoal::new(hint_msgs::HintSource::Voice, decoder, 1, &second, 0.9)
        .unwrap()
        .answering(&q);
    h.clock.advance(3000 * MS);
    w.named.publish_stamped(answer, h.clock.now_ns()).unwrap();
    h.step(MS).unwrap();
    let e = estimates(&w).pop().expect("the answer's estimate");
    assert_eq!(e.commitments, 2);
    assert_eq!(e.evidence_kind().unwrap(), EvidenceKind::Hint);
    assert_eq!(e.committed.goal, q.second, "{:?}", e.posterior);
    assert!(e.posterior[q.second as usize] > 0.8, "{:?}", e.posterior);
    // The same answer again is not counted twice.
    w.named.publish_stamped(answer, h.clock.now_ns()).unwrap();
    h.step(MS).unwrap();
    assert!(estimates(&w).iter().all(|e| e.commitments == 2));
}
