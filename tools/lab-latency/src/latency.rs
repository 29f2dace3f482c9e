//! Watches a running lab's topics and times every hop from the stamps the
//! messages carry (CLOCK_MONOTONIC, the same clock in every process):
//! - mocap → setpoint: `setpoint.stamp − setpoint.source_stamp` (the stamp
//!   of the pose the radio steered by);
//! - hint → estimate: `estimate.stamp − estimate.evidence_stamp` (the
//!   stamp of the hint that estimate is the step of);
//! - the IPC alone: publish stamp → this subscriber's wake-up and receive,
//!   for poses, hints, setpoints and estimates (this process waits on a
//!   WaitSet as the services do, so it sees what a waiting service sees).

use crate::stats::{row, summarize};
use anyhow::{Context, Result};
use hint_bus::iceoryx2::prelude::CallbackProgression;
use hint_bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
use hint_msgs::{
    monotonic_ns, topics, DirectionalHint, EvidenceKind, HintSource, Label, Message, Pose,
};
use std::collections::HashSet;
use std::time::{Duration, Instant};

#[derive(Default)]
struct Samples {
    mocap_to_setpoint: Vec<u64>,
    hint_to_estimate: Vec<u64>,
    injected_hint_to_estimate: Vec<u64>,
    push_to_estimate: Vec<u64>,
    pose_ipc: Vec<u64>,
    hint_ipc: Vec<u64>,
    setpoint_ipc: Vec<u64>,
    estimate_ipc: Vec<u64>,
}

/// Receives everything waiting on `sub`; `ipc` gets publish → receive of
/// the first message only (the later ones of a batch waited in the queue
/// for this process, not for the bus).
fn drain<T: Message>(
    sub: &TopicSubscriber<T>,
    ipc: &mut Vec<u64>,
    mut each: impl FnMut(&T),
) -> Result<()> {
    sub.take_events()?;
    let mut first = true;
    while let Some(m) = sub.receive()? {
        let now = monotonic_ns();
        if first {
            ipc.push(now.saturating_sub(m.header().stamp_ns));
            first = false;
        }
        each(&m);
    }
    Ok(())
}

pub struct Plan {
    pub seconds: f64,
    pub inject_hints: u32,
    pub hint_period: Duration,
}

pub fn measure(domain: Option<&str>, plan: &Plan) -> Result<()> {
    let bus = Bus::open(&BusConfig::new("hint-lab-latency", domain)).context("joining the lab")?;
    let poses = bus.subscriber(&topics::POSE)?;
    let hints = bus.subscriber(&topics::DIRECTIONAL_HINT)?;
    let setpoints = bus.subscriber(&topics::SETPOINT)?;
    let estimates = bus.subscriber(&topics::ESTIMATE)?;
    let injected = std::sync::Arc::new(std::sync::Mutex::new(HashSet::new()));
    let injector = {
        let injected = injected.clone();
        let domain = bus.domain().clone();
        let period = plan.hint_period;
        let (count, wait) = (plan.inject_hints, Duration::from_secs_f64(plan.seconds));
        std::thread::spawn(move || inject_hints(&domain, wait, count, period, &injected))
    };
    let waitset = bus.waitset()?;
    let _guards = [
        poses.attach_to(&waitset)?,
        hints.attach_to(&waitset)?,
        setpoints.attach_to(&waitset)?,
        estimates.attach_to(&waitset)?,
    ];
    let mut s = Samples::default();
    let start = Instant::now();
    let inject_from = Duration::from_secs_f64(plan.seconds);
    let end = inject_from + plan.hint_period * (plan.inject_hints + 5);
    while start.elapsed() < end && !bus.stop_requested() {
        let mut failure = None;
        waitset
            .wait_and_process_once_with_timeout(
                |_| {
                    let r = (|| -> Result<()> {
                        drain(&poses, &mut s.pose_ipc, |_| {})?;
                        drain(&hints, &mut s.hint_ipc, |_| {})?;
                        let mut totals = Vec::new();
                        drain(&setpoints, &mut s.setpoint_ipc, |sp| {
                            if sp.header.source_stamp_ns != 0 {
                                totals.push(sp.header.stamp_ns - sp.header.source_stamp_ns);
                            }
                        })?;
                        s.mocap_to_setpoint.extend(totals);
                        let mut steps = Vec::new();
                        drain(&estimates, &mut s.estimate_ipc, |e| {
                            steps.push((e.evidence_kind(), e.header.stamp_ns, e.evidence_stamp_ns))
                        })?;
                        let injected = injected.lock().unwrap();
                        for (kind, stamp, evidence) in steps {
                            let d = stamp.saturating_sub(evidence);
                            match kind {
                                Ok(EvidenceKind::Hint) if injected.contains(&evidence) => {
                                    s.injected_hint_to_estimate.push(d)
                                }
                                Ok(EvidenceKind::Hint) => s.hint_to_estimate.push(d),
                                Ok(EvidenceKind::Push) => s.push_to_estimate.push(d),
                                _ => {}
                            }
                        }
                        Ok(())
                    })();
                    if let Err(e) = r {
                        failure = Some(e);
                        return CallbackProgression::Stop;
                    }
                    CallbackProgression::Continue
                },
                Duration::from_millis(20),
            )
            .map_err(|e| anyhow::anyhow!("waiting: {e:?}"))?;
        if let Some(e) = failure {
            return Err(e);
        }
        bus.maintain();
    }
    injector
        .join()
        .map_err(|_| anyhow::anyhow!("the hint injector panicked"))??;
    report(s, plan);
    Ok(())
}

/// After `wait`, publishes `count` typed hints, one per `period`, from a
/// node of its own (so the measuring loop is woken by a real notification).
fn inject_hints(
    domain: &hint_bus::Domain,
    wait: Duration,
    count: u32,
    period: Duration,
    injected: &std::sync::Mutex<HashSet<u64>>,
) -> Result<()> {
    let bus = Bus::open(&BusConfig::with_fixed_domain(
        "hint-lab-latency-injector",
        domain,
    ))?;
    let poses = bus.subscriber(&topics::POSE)?;
    let hints = bus.publisher(&topics::DIRECTIONAL_HINT)?;
    std::thread::sleep(wait);
    let mut sent = 0;
    let mut next = Instant::now();
    while sent < count && !bus.stop_requested() {
        poses.wait(Duration::from_millis(20))?;
        let pose = poses.latest()?;
        if Instant::now() < next {
            continue;
        }
        if let Some(p) = pose {
            let stamp = inject(&hints, &p, sent)?;
            injected.lock().unwrap().insert(stamp);
            sent += 1;
            next += period;
        }
    }
    // Stay until the last step's estimate has come back.
    std::thread::sleep(Duration::from_millis(500));
    Ok(())
}

/// A typed hint from where the blimp is: left, right, forward in turn.
fn inject(publisher: &TopicPublisher<DirectionalHint>, pose: &Pose, i: u32) -> Result<u64> {
    let d = [[0.0, -1.0], [0.0, 1.0], [1.0, 0.0]][i as usize % 3];
    let mut hint = DirectionalHint::new(
        HintSource::Typed,
        Label::new("decoder", "lab-latency")?,
        1_000_000 + i as u64,
        d,
        [pose.position[0], pose.position[1]],
        pose.heading,
        1.0,
    );
    hint.header.source_stamp_ns = pose.header.stamp_ns;
    Ok(publisher.publish(hint)?.header.stamp_ns)
}

fn report(s: Samples, plan: &Plan) {
    println!("| hop | n | p50 µs | p99 µs | max µs | what it includes |");
    println!("|---|---|---|---|---|---|");
    println!(
        "{}",
        row(
            "mocap sample → setpoint (radio)",
            summarize(s.mocap_to_setpoint),
            "age of the newest pose at the radio's 50 Hz tick (0–8.3 ms at 120 Hz, by design) + the radio's step + publish"
        )
    );
    println!(
        "{}",
        row(
            "hint → estimate (participant's voice hints)",
            summarize(s.hint_to_estimate),
            "IPC wake-up of the filter + one filter step (2000 particles) + publish"
        )
    );
    println!(
        "{}",
        row(
            &format!(
                "hint → estimate (injected, every {} ms)",
                plan.hint_period.as_millis()
            ),
            summarize(s.injected_hint_to_estimate),
            "same, with more samples"
        )
    );
    println!(
        "{}",
        row(
            "push increment → estimate",
            summarize(s.push_to_estimate),
            "IPC wake-up + one push step (12 samples) + publish"
        )
    );
    println!(
        "{}",
        row(
            "IPC: pose publish → waiting subscriber",
            summarize(s.pose_ipc),
            "the mocap → radio/push hop's IPC part"
        )
    );
    println!(
        "{}",
        row(
            "IPC: hint publish → waiting subscriber",
            summarize(s.hint_ipc),
            "the hint → filter hop's IPC part"
        )
    );
    println!(
        "{}",
        row(
            "IPC: setpoint publish → waiting subscriber",
            summarize(s.setpoint_ipc),
            "the radio → sim hop's IPC part"
        )
    );
    println!(
        "{}",
        row(
            "IPC: estimate publish → waiting subscriber",
            summarize(s.estimate_ipc),
            "the filter → radio hop's IPC part"
        )
    );
}
