//! The radio's loop in-process on a mock clock: the watchdog, the e-stop
//! and the push yield, each decided on the time the test sets, not slept.

use super::*;
use hint_bus::{TopicPublisher, TopicSubscriber};
use hint_msgs::{EStop, Estimate, Pose, PushPhase, PushState};
use hint_service::testing::TestDomain;
use hint_service::{Harness, MockClock};
use std::time::Duration;

struct World {
    poses: TopicPublisher<Pose>,
    estimates: TopicPublisher<Estimate>,
    push_states: TopicPublisher<PushState>,
    estops: TopicPublisher<EStop>,
    setpoints: TopicSubscriber<Setpoint>,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

/// A radio on a private domain, with the test's own ports beside it.
fn radio(name: &str) -> (Harness<Radio>, World) {
    radio_with(name, ControlConfig::default())
}

fn radio_with(name: &str, cfg: ControlConfig) -> (Harness<Radio>, World) {
    let bus = TestDomain::new("hint-radio", &format!("radio-{name}"));
    let clock = MockClock::default();
    let link = Box::new(crate::link::SimLink);
    let (radio, ports) = Radio::open(bus.service(), cfg, link, None, clock.now_ns()).unwrap();
    let t = bus.test();
    let world = World {
        poses: t.publisher(&topics::POSE).unwrap(),
        estimates: t.publisher(&topics::ESTIMATE).unwrap(),
        push_states: t.publisher(&topics::PUSH_STATE).unwrap(),
        estops: t.publisher(&topics::ESTOP).unwrap(),
        setpoints: t.subscriber(&topics::SETPOINT).unwrap(),
        _bus: bus,
    };
    (Harness::new(radio, ports, clock), world)
}

/// A fresh pose and a committed estimate, stamped now.
fn fresh_inputs(h: &Harness<Radio>, w: &World) {
    let now = h.clock.now_ns();
    w.poses
        .publish_stamped(hint_bus::testing::pose(), now)
        .unwrap();
    w.estimates
        .publish_stamped(committed_estimate(), now)
        .unwrap();
}

fn committed_estimate() -> Estimate {
    let mut e = hint_bus::testing::estimate();
    e.commitments = 1;
    e
}

/// The newest setpoint the radio published since the last look.
#[track_caller]
fn last_setpoint(w: &World) -> Setpoint {
    let mut last = None;
    while let Some(sp) = w.setpoints.receive().unwrap() {
        last = Some(sp);
    }
    last.expect("the radio published a setpoint")
}

#[track_caller]
fn mode(w: &World) -> SetpointMode {
    last_setpoint(w).mode().unwrap()
}

const MS: Duration = Duration::from_millis(1);

#[test]
fn a_fresh_pose_and_commitment_fly_and_a_pose_gone_silent_is_zeroed_by_the_heartbeat() {
    let (mut h, w) = radio("stale-pose");
    fresh_inputs(&h, &w);
    h.step(MS).unwrap();
    let sp = last_setpoint(&w);
    assert_eq!(sp.mode().unwrap(), SetpointMode::Streaming);
    assert!(sp.velocity[0].abs() + sp.velocity[1].abs() > 0.0, "{sp:?}");
    // Within the pose timeout (100 ms) the heartbeat still streams ...
    h.step(98 * MS).unwrap();
    assert_eq!(mode(&w), SetpointMode::Streaming);
    // ... past it, with no new input at all, the next heartbeat (at most a
    // period, 20 ms, later) zeroes; none comes before.
    h.step(3 * MS).unwrap();
    assert!(w.setpoints.receive().unwrap().is_none());
    h.step(18 * MS).unwrap();
    let sp = last_setpoint(&w);
    assert_eq!(sp.mode().unwrap(), SetpointMode::Watchdog);
    assert_eq!([sp.velocity[0], sp.velocity[1]], [0.0, 0.0]);
    // A fresh pose brings it back.
    streams_on_a_fresh_pose(&mut h, &w);
}

#[track_caller]
fn streams_on_a_fresh_pose(h: &mut Harness<Radio>, w: &World) {
    let pose = hint_bus::testing::pose();
    w.poses.publish_stamped(pose, h.clock.now_ns()).unwrap();
    h.step(MS).unwrap();
    assert_eq!(mode(w), SetpointMode::Streaming);
}

#[test]
fn with_pose_polling_the_loop_sleeps_only_to_just_before_the_next_pose() {
    let cfg = ControlConfig {
        pose_poll_us: 300.0,
        ..ControlConfig::default()
    };
    let (mut h, w) = radio_with("poll", cfg);
    let wait = |h: &Harness<Radio>| hint_service::wait_ns(&h.service, h.clock.now_ns());
    // Poses every 8 ms: once two came, the loop sleeps to 0.3 ms before the
    // third is due, then polls (no sleep) until 0.3 ms after it.
    let pose = |h: &mut Harness<Radio>, w: &World| {
        let p = hint_bus::testing::pose();
        w.poses.publish_stamped(p, h.clock.now_ns()).unwrap();
        h.step(MS).unwrap();
        h.step(7 * MS).unwrap();
    };
    pose(&mut h, &w);
    pose(&mut h, &w);
    assert_eq!(wait(&h), 700_000);
    h.step(Duration::from_micros(800)).unwrap();
    assert_eq!(wait(&h), 0);
    // Past the window (the pose did not come) it sleeps to the heartbeat.
    h.step(Duration::from_micros(600)).unwrap();
    assert!(wait(&h) > 1_000_000, "{}", wait(&h));
    // Off by default: only the heartbeat.
    let (mut h, w) = radio("no-poll");
    for _ in 0..3 {
        pose(&mut h, &w);
    }
    // The last pose steered at 17 ms; the heartbeat is 20 ms after.
    assert_eq!(wait(&h), 13_000_000);
}

#[test]
fn the_heartbeat_decides_only_when_no_input_came_for_a_period() {
    let (mut h, w) = radio("heartbeat");
    // 19 ms after the start: before the 50 Hz heartbeat, nothing.
    h.step(19 * MS).unwrap();
    assert!(w.setpoints.receive().unwrap().is_none());
    h.step(MS).unwrap();
    // No pose ever: the watchdog's zero.
    assert_eq!(mode(&w), SetpointMode::Watchdog);
    assert!(w.setpoints.receive().unwrap().is_none());
}

#[test]
fn an_engaged_estop_stops_the_blimp_however_fresh_its_inputs() {
    let (mut h, w) = radio("estop");
    fresh_inputs(&h, &w);
    h.step(MS).unwrap();
    assert_eq!(mode(&w), SetpointMode::Streaming);
    w.estops
        .publish_stamped(EStop::engage("test", "wall").unwrap(), h.clock.now_ns())
        .unwrap();
    h.step(MS).unwrap();
    assert_eq!(mode(&w), SetpointMode::EStop);
    for _ in 0..3 {
        fresh_inputs(&h, &w);
        h.step(10 * MS).unwrap();
        assert_eq!(mode(&w), SetpointMode::EStop);
    }
    w.estops
        .publish_stamped(EStop::reset("test", "clear").unwrap(), h.clock.now_ns())
        .unwrap();
    streams_on_a_fresh_pose(&mut h, &w);
}

#[test]
fn a_push_yields_and_a_push_state_gone_silent_mid_push_is_the_watchdog() {
    let (mut h, w) = radio("push");
    fresh_inputs(&h, &w);
    w.push_states
        .publish_stamped(
            PushState::new(PushPhase::InPush, 1, 60, 3),
            h.clock.now_ns(),
        )
        .unwrap();
    h.step(MS).unwrap();
    assert_eq!(mode(&w), SetpointMode::Yielding);
    // Poses keep coming, the push detector is silent past its 300 ms timeout.
    for _ in 0..31 {
        fresh_inputs(&h, &w);
        h.step(10 * MS).unwrap();
    }
    assert_eq!(mode(&w), SetpointMode::Watchdog);
}
