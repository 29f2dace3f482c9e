//! The push detector's service in-process on a mock clock: a shove's window
//! in increments, the state on change and on the heartbeat, a weak shove
//! counted, all at mocap times the test sets.

use super::*;
use hint_service::testing::TestDomain;
use hint_service::{Clock, Harness, MockClock};

const FRAME: Duration = Duration::from_nanos(1_000_000_000 / 120);

struct World {
    poses: TopicPublisher<Pose>,
    increments: TopicSubscriber<PushIncrement>,
    states: TopicSubscriber<PushState>,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

fn push(name: &str) -> (Harness<Push>, World) {
    let bus = TestDomain::new("hint-push", &format!("push-{name}"));
    let clock = MockClock::default();
    let (service, ports) =
        Push::open(bus.service(), PushConfig::default(), clock.now_ns()).unwrap();
    let t = bus.test();
    let world = World {
        poses: t.publisher(&topics::POSE).unwrap(),
        increments: t.subscriber(&topics::PUSH_INCREMENT).unwrap(),
        states: t.subscriber(&topics::PUSH_STATE).unwrap(),
        _bus: bus,
    };
    (Harness::new(service, ports, clock), world)
}

/// One mocap frame later, a pose moving at `vx` (m/s), then a turn.
fn frame(h: &mut Harness<Push>, w: &World, vx: f64) {
    h.clock.advance(FRAME);
    let pose = Pose::tracked([0.0, 0.0, 1.0], [vx, 0.0, 0.0], 0.0);
    w.poses.publish_stamped(pose, h.clock.now_ns()).unwrap();
    h.step(Duration::ZERO).unwrap();
}

fn states(w: &World) -> Vec<PushState> {
    std::iter::from_fn(|| w.states.receive().unwrap()).collect()
}

#[test]
fn a_shove_is_one_window_of_n_tau_samples_in_step_increments_the_last_marked() {
    let (mut h, w) = push("window");
    for _ in 0..10 {
        frame(&mut h, &w, 0.0);
    }
    assert!(w.increments.receive().unwrap().is_none());
    // A shove at 0.3 m/s, held longer than the 5 s window (600 frames);
    // read as the filter does, as they come (the topic buffers about 1 s).
    let mut incs = Vec::new();
    let mut phases = Vec::new();
    for _ in 0..700 {
        frame(&mut h, &w, 0.3);
        incs.extend(std::iter::from_fn(|| w.increments.receive().unwrap()));
        phases.extend(states(&w).iter().map(|s| s.phase().unwrap()));
    }
    let samples: usize = incs.iter().map(|i| i.samples().len()).sum();
    assert_eq!(samples, 600, "{} increments", incs.len());
    assert!(
        incs.iter().all(|i| i.samples().len() <= 12),
        "10 Hz increments at 120 Hz"
    );
    assert_eq!(incs.iter().filter(|i| i.last == 1).count(), 1);
    assert_eq!(incs.last().unwrap().last, 1);
    let first_push = phases.iter().position(|p| *p == PushPhase::InPush).unwrap();
    assert!(
        phases[..first_push].iter().all(|p| *p == PushPhase::Idle),
        "{phases:?}"
    );
    assert_eq!(phases.last(), Some(&PushPhase::Cooldown), "{phases:?}");
}

#[test]
fn the_state_goes_out_at_once_and_again_after_each_silent_period() {
    let (mut h, w) = push("heartbeat");
    h.step(Duration::from_millis(1)).unwrap();
    assert_eq!(states(&w).len(), 1, "the first state at once");
    h.step(Duration::from_millis(98)).unwrap();
    assert!(
        states(&w).is_empty(),
        "nothing changed, the period not over"
    );
    h.step(Duration::from_millis(2)).unwrap();
    let again = states(&w);
    assert_eq!(again.len(), 1);
    assert_eq!(again[0].phase().unwrap(), PushPhase::Idle);
}

#[test]
fn a_shove_below_the_threshold_is_no_push_but_is_counted_in_the_state() {
    let (mut h, w) = push("weak");
    for _ in 0..5 {
        frame(&mut h, &w, 0.0);
    }
    for _ in 0..20 {
        frame(&mut h, &w, 0.09);
    }
    // A weak shove is over once the blimp has been quiet for 0.3 s.
    for _ in 0..60 {
        frame(&mut h, &w, 0.0);
    }
    assert!(w.increments.receive().unwrap().is_none());
    let last = states(&w).pop().expect("a state on the change");
    assert_eq!(last.phase().unwrap(), PushPhase::Idle);
    assert_eq!(last.weak_shoves, 1);
    assert!(
        (last.weak_peak_m_s - 0.09).abs() < 0.01,
        "{}",
        last.weak_peak_m_s
    );
    assert_eq!(last.threshold_m_s, 0.12);
}
