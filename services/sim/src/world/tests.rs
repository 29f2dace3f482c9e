//! The world in-process on a mock clock: one pose per blimp each frame and
//! none between, a shove moves the blimp, a setpoint is followed, and a
//! setpoint stream gone silent for 500 ms stops the blimp — each decided on
//! the time the test sets, not slept.

use super::*;
use hint_intent::SceneFile;
use hint_service::testing::TestDomain;
use hint_service::{Clock, Harness, MockClock};
use std::time::Duration;

struct Lab {
    setpoints: TopicPublisher<Setpoint>,
    impulses: TopicPublisher<Impulse>,
    poses: TopicSubscriber<Pose>,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

const RATE: Rate = Rate {
    rate_hz: 100.0,
    height_m: 1.0,
    seed: 0,
};
/// One frame at 100 Hz.
const FRAME: Duration = Duration::from_millis(10);

/// A world of one blimp at the sim lab's start, on a private domain.
fn world(name: &str) -> (Harness<World>, Lab) {
    let bus = TestDomain::new("hint-sim", &format!("sim-{name}"));
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/scenes/sim_lab.toml");
    let file: SceneFile = hint_runtime::load_toml(&scene).unwrap();
    let lab = LabScene::from_file(&file).unwrap();
    let roster = Roster::single(bus.service().blimp().clone());
    let clock = MockClock::default();
    let (world, ports) = World::open(
        bus.service(),
        SimConfig::default(),
        lab,
        &RATE,
        &roster,
        None,
        clock.now_ns(),
    )
    .unwrap();
    let t = bus.test();
    let lab = Lab {
        setpoints: t.publisher(&topics::SETPOINT).unwrap(),
        impulses: t.publisher(&topics::SIM_IMPULSE).unwrap(),
        poses: t.subscriber(&topics::POSE).unwrap(),
        _bus: bus,
    };
    (Harness::new(world, ports, clock), lab)
}

fn poses(lab: &Lab) -> Vec<Pose> {
    std::iter::from_fn(|| lab.poses.receive().unwrap()).collect()
}

fn forward(lab: &Lab, h: &Harness<World>, vx: f64) {
    lab.setpoints
        .publish_stamped(
            Setpoint::new(SetpointMode::Streaming, [vx, 0.0, 0.0], 0.0, 1),
            h.clock.now_ns(),
        )
        .unwrap();
}

fn drive(h: &Harness<World>) -> Drive {
    h.service.blimps[0].drive
}

#[test]
fn one_pose_a_frame_and_none_between_and_a_shove_moves_the_blimp() {
    let (mut h, lab) = world("frames");
    h.step(FRAME / 2).unwrap();
    assert!(poses(&lab).is_empty(), "no frame before its period");
    h.step(FRAME / 2).unwrap();
    let first = poses(&lab);
    assert_eq!(first.len(), 1);
    assert_eq!(first[0].mocap_frame_id, 1);
    assert!(first[0].is_tracked());
    for frame in 2..=5 {
        h.step(FRAME).unwrap();
        let p = poses(&lab);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].mocap_frame_id, frame);
    }
    // At rest, the velocity is mocap noise; a 0.5 m/s shove along +y shows.
    lab.impulses
        .publish_stamped(Impulse::new([0.0, 0.5]), h.clock.now_ns())
        .unwrap();
    h.step(FRAME).unwrap();
    let p = poses(&lab).pop().unwrap();
    assert!(p.velocity[1] > 0.3, "{p:?}");
}

#[test]
fn a_setpoint_is_followed_and_one_gone_silent_for_500_ms_stops_the_blimp() {
    let (mut h, lab) = world("timeout");
    // A second of 0.3 m/s forward, a setpoint every 20 ms (the radio's 50 Hz).
    for i in 0..100 {
        if i % 2 == 0 {
            forward(&lab, &h, 0.3);
        }
        h.step(FRAME).unwrap();
    }
    assert_eq!(drive(&h), Drive::Track(Vector2::new(0.3, 0.0)));
    assert!(h.service.blimps[0].blimp.velocity.x > 0.1);
    poses(&lab);
    // The last setpoint came 10 ms ago: the drive holds until 500 ms after it ...
    h.step(Duration::from_millis(490)).unwrap();
    assert_eq!(drive(&h), Drive::Track(Vector2::new(0.3, 0.0)));
    // ... and past it the blimp levels out and stops.
    h.step(FRAME).unwrap();
    assert_eq!(drive(&h), Drive::Track(Vector2::zeros()));
    let v = h.service.blimps[0].blimp.velocity.x;
    for _ in 0..300 {
        h.step(FRAME).unwrap();
    }
    let slowed = h.service.blimps[0].blimp.velocity.x;
    assert!(slowed.abs() < v.abs() / 4.0, "{v} -> {slowed}");
}
