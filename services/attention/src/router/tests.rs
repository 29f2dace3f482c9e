//! The router in-process on a mock clock: a named cue goes to its blimp, a
//! push moves the attention before a cue of the same wake-up, a cue is
//! given its addressee's pose (without one: dropped and counted), and the attention is
//! republished at the heartbeat, not before.

use super::*;
use crate::testing::{id, left};
use hint_msgs::{AttentionReason, PushPhase};
use hint_service::testing::TestDomain;
use hint_service::{Clock, Harness, MockClock};
use std::time::Duration;

const BLIMPS: [&str; 3] = ["one", "two", "three"];
const MS: Duration = Duration::from_millis(1);

struct World {
    hints: TopicPublisher<DirectionalHint>,
    poses: Vec<TopicPublisher<Pose>>,
    pushes: Vec<TopicPublisher<PushState>>,
    routed: Vec<TopicSubscriber<DirectionalHint>>,
    attention: TopicSubscriber<Attention>,
    /// Last: the ports above close before the domain is swept.
    bus: TestDomain,
}

/// A router of three blimps on a private domain, with the test's ports.
fn router(name: &str) -> (Harness<Router>, World) {
    let bus = TestDomain::new("hint-attention", &format!("attn-{name}"));
    let test_bus = bus.test();
    let roster = Roster::parse(
        "[[blimp]]\nid = \"one\"\n[[blimp]]\nid = \"two\"\n[[blimp]]\nid = \"three\"",
    )
    .unwrap();
    let clock = MockClock::default();
    let world = World {
        hints: test_bus.publisher(&topics::DIRECTIONAL_HINT).unwrap(),
        poses: BLIMPS
            .iter()
            .map(|b| test_bus.publisher_for(&topics::POSE, &id(b)).unwrap())
            .collect(),
        pushes: BLIMPS
            .iter()
            .map(|b| test_bus.publisher_for(&topics::PUSH_STATE, &id(b)).unwrap())
            .collect(),
        routed: BLIMPS
            .iter()
            .map(|b| {
                test_bus
                    .subscriber_for(&topics::ROUTED_HINT, &id(b))
                    .unwrap()
            })
            .collect(),
        attention: test_bus.subscriber(&topics::ATTENTION).unwrap(),
        bus,
    };
    // The test's ports first: the router says the attention as it opens.
    let (router, lanes) = Router::open(
        world.bus.service(),
        roster,
        &AttentionConfig::default(),
        None,
        clock.now_ns(),
    )
    .unwrap();
    (Harness::new(router, lanes, clock), world)
}

impl World {
    fn say(&self, h: &Harness<Router>, hint: DirectionalHint) {
        self.hints.publish_stamped(hint, h.clock.now_ns()).unwrap();
    }

    fn every_pose(&self, h: &Harness<Router>) {
        for p in &self.poses {
            stamp(h, p, [0.0, 0.0, 1.0]);
        }
    }

    /// The hint ids each blimp got since the last look.
    fn routed(&self) -> Vec<Vec<u64>> {
        self.routed
            .iter()
            .map(|r| {
                std::iter::from_fn(|| r.receive().unwrap())
                    .map(|h| h.hint_id)
                    .collect()
            })
            .collect()
    }

    /// Every attention message since the last look.
    fn attention(&self) -> Vec<Attention> {
        std::iter::from_fn(|| self.attention.receive().unwrap()).collect()
    }
}

/// A tracked pose at `at`, on the mock clock.
fn stamp(h: &Harness<Router>, poses: &TopicPublisher<Pose>, at: [f64; 3]) {
    poses
        .publish_stamped(Pose::tracked(at, [0.0; 3], 0.0), h.clock.now_ns())
        .unwrap();
}

fn holder(a: &Attention) -> Option<String> {
    a.blimp().map(|b| b.to_string())
}

#[test]
fn a_named_cue_goes_to_its_blimp_and_an_unaddressed_one_follows_it() {
    let (mut h, w) = router("named");
    // Nobody holds the attention at the start: said at once.
    assert_eq!(w.attention().iter().map(holder).collect::<Vec<_>>(), [None]);
    w.every_pose(&h);
    w.say(&h, left(1, None));
    h.step(MS).unwrap();
    assert_eq!(
        w.routed(),
        [Vec::<u64>::new(), vec![], vec![]],
        "nobody named yet: dropped"
    );
    assert_eq!(w.attention().last().unwrap().dropped, 1);
    w.say(&h, left(2, Some("two")));
    h.step(MS).unwrap();
    w.say(&h, left(3, None));
    h.step(MS).unwrap();
    assert_eq!(w.routed(), [vec![], vec![2, 3], vec![]]);
    let a = w.attention().pop().unwrap();
    assert_eq!(holder(&a).as_deref(), Some("two"));
    assert_eq!(a.reason(), Ok(AttentionReason::Named));
    assert_eq!((a.routed, a.dropped), (2, 1));
}

#[test]
fn a_push_takes_the_attention_before_a_cue_of_the_same_wake_up() {
    let (mut h, w) = router("pushed");
    w.every_pose(&h);
    w.say(&h, left(1, Some("two")));
    h.step(MS).unwrap();
    // Three is pushed and "left" said within one wake-up: it goes to three.
    w.pushes[2]
        .publish_stamped(
            PushState::new(PushPhase::InPush, 7, 30, 3),
            h.clock.now_ns(),
        )
        .unwrap();
    w.say(&h, left(2, None));
    h.step(MS).unwrap();
    assert_eq!(w.routed(), [vec![], vec![1], vec![2]]);
    let a = w.attention().pop().unwrap();
    assert_eq!(holder(&a).as_deref(), Some("three"));
    assert_eq!(a.reason(), Ok(AttentionReason::Pushed));
}

#[test]
fn a_cue_is_given_the_addressees_pose_and_dropped_and_counted_without_one() {
    let (mut h, w) = router("no-pose");
    // Cues stamped with one's pose (the voice watched one); two has none yet.
    let of_one = |hint_id, to| left(hint_id, Some(to)).with_pose_of(&id("one"));
    stamp(&h, &w.poses[0], [0.0, 0.0, 1.0]);
    w.say(&h, of_one(1, "two"));
    w.say(&h, of_one(2, "one"));
    h.step(MS).unwrap();
    assert_eq!(w.routed(), [vec![2], vec![], vec![]]);
    let a = w.attention().pop().unwrap();
    assert_eq!((a.routed, a.dropped), (1, 1));
    // With two tracked, its cue carries two's pose.
    stamp(&h, &w.poses[1], [2.0, 3.0, 1.0]);
    w.say(&h, of_one(3, "two"));
    h.step(MS).unwrap();
    let to_two = w.routed[1].receive().unwrap().unwrap();
    assert_eq!(to_two.hint_id, 3);
    assert_eq!(to_two.position, [2.0, 3.0]);
    assert_eq!(to_two.pose_of(), Some(id("two")));
}

#[test]
fn the_attention_is_republished_at_the_heartbeat_and_not_before() {
    let (mut h, w) = router("heartbeat");
    assert_eq!(w.attention().len(), 1, "said at the start");
    // 2 Hz: nothing until 500 ms after the last publish.
    h.step(499 * MS).unwrap();
    assert!(w.attention().is_empty());
    h.step(MS).unwrap();
    assert_eq!(w.attention().len(), 1);
    // A change publishes at once and restarts the period.
    w.every_pose(&h);
    w.say(&h, left(1, Some("one")));
    h.step(100 * MS).unwrap();
    assert_eq!(w.attention().len(), 1);
    h.step(499 * MS).unwrap();
    assert!(w.attention().is_empty());
    h.step(MS).unwrap();
    let a = w.attention();
    assert_eq!(a.len(), 1);
    assert_eq!(holder(&a[0]).as_deref(), Some("one"));
}
