//! Typed hints of our own (`--inject-hints N`), so `cue_to_routed`,
//! `hint_to_estimate` and `hint_to_setpoint` get samples on a lab where
//! nobody speaks. Each hint is said as a person would say it: on
//! `hint/cue/direction`, addressed to one blimp, with that blimp's newest
//! pose; the router (`hint-attention`) gives it to the blimp and the filter
//! steps on it, and the hops are read off the headers like any other cue's.
//!
//! The hints steer that blimp: left, right and forward in turn, one per
//! period. Not for a lab in use; for a benchmark, after the trials.

use hint_bus::{Bus, BusConfig, BusError, Domain, TopicPublisher};
use hint_msgs::{topics, BlimpId, DirectionalHint, HintSource, Label, Pose};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The decoder the injected hints name, so a reader of the cues can tell them apart.
pub const DECODER: &str = "hint-latency";

#[derive(Debug, Clone)]
pub struct Plan {
    pub count: u32,
    pub period: Duration,
    pub blimp: BlimpId,
}

/// Says `plan.count` hints, one per period, from a node of its own in
/// `domain` (so the router and hint-latency are woken by a real
/// notification); waits for the blimp's first pose. Returns how many it
/// said: fewer when `stop` is set (the watch ended), on SIGINT/SIGTERM, or
/// when no pose came for 5 s.
pub fn inject(domain: &Domain, plan: &Plan, stop: &AtomicBool) -> Result<u32, BusError> {
    let bus = Bus::open(&BusConfig::with_fixed_domain("hint-latency-inject", domain))?;
    let poses = bus.subscriber_for(&topics::POSE, &plan.blimp)?;
    let cues = bus.publisher(&topics::DIRECTIONAL_HINT)?;
    // Hint ids of this run only: the filter hears (publisher, decoder, id)
    // once, and every cue reaches it from the router's one publisher, so a
    // second run's hint 1 must not look like the first run's.
    let first_id = u64::from(std::process::id()) << 32;
    let mut said = 0;
    let mut next = Instant::now();
    let mut last_pose = Instant::now();
    while said < plan.count && !bus.stop_requested() && !stop.load(Ordering::Relaxed) {
        poses.wait(Duration::from_millis(20))?;
        let pose = poses.latest()?;
        if pose.is_some() {
            last_pose = Instant::now();
        } else if last_pose.elapsed() > Duration::from_secs(5) {
            tracing::warn!(blimp = %plan.blimp, said, "no pose of the blimp for 5 s: no more hints");
            break;
        }
        let Some(pose) = pose.filter(|p| p.is_tracked()) else {
            continue;
        };
        if Instant::now() < next {
            continue;
        }
        say(&cues, &pose, &plan.blimp, first_id, said)?;
        said += 1;
        next += plan.period;
    }
    Ok(said)
}

/// Typed hint `i` (left, right, forward in turn) from where the blimp is.
fn say(
    cues: &TopicPublisher<DirectionalHint>,
    pose: &Pose,
    blimp: &BlimpId,
    first_id: u64,
    i: u32,
) -> Result<(), BusError> {
    let direction = [[0.0, -1.0], [0.0, 1.0], [1.0, 0.0]][i as usize % 3];
    let decoder = Label::new("decoder", DECODER).expect("a short ASCII label");
    let mut hint = DirectionalHint::new(
        HintSource::Typed,
        decoder,
        first_id + u64::from(i) + 1,
        direction,
        [pose.position[0], pose.position[1]],
        pose.heading,
        1.0,
    )
    .addressed_to(blimp)
    .with_pose_of(blimp);
    hint.header.source_stamp_ns = pose.header.stamp_ns;
    cues.publish(hint)?;
    Ok(())
}
