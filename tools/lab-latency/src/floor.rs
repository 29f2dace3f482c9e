//! The bus floor at the lab's pace: ping (this process) publishes a Pose
//! every `period`, pong (a child) answers with a Setpoint; both block in
//! `TopicSubscriber::wait` as the services do. `hint-bus-bench ping-pong`
//! sends the next ping at once, with both processes hot on their cores; at
//! 120 Hz a service sleeps 8 ms between samples, so each wake-up starts
//! from an idle core, which is what a hop in the lab pays.

use crate::stats::{row, summarize};
use anyhow::{bail, Context, Result};
use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{monotonic_ns, topics, Pose, Setpoint, SetpointMode};
use std::time::{Duration, Instant};

pub fn ping(iterations: usize, period: Duration) -> Result<()> {
    let domain = Domain::new(&format!("latency-floor-{}", std::process::id()))?;
    let bus = Bus::open(&BusConfig::with_fixed_domain("floor-ping", &domain))?;
    let poses = bus.publisher(&topics::POSE)?;
    let replies = bus.subscriber(&topics::SETPOINT)?;
    let mut child = std::process::Command::new(std::env::current_exe()?)
        .args(["--domain", domain.name(), "pong"])
        .spawn()
        .context("starting pong")?;
    let ready = Instant::now();
    while poses.subscriber_count() == 0 || replies.publisher_count() == 0 {
        if ready.elapsed() > Duration::from_secs(10) {
            bail!("pong did not start");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut one_way = Vec::with_capacity(iterations);
    let mut round_trip = Vec::with_capacity(iterations);
    for i in 0..iterations + 20 {
        std::thread::sleep(period);
        let sent = poses.publish(Pose::tracked([i as f64 * 1e-6, 0.0, 1.0], [0.0; 3], 0.0))?;
        let reply = loop {
            replies.wait(Duration::from_secs(1))?;
            if let Some(r) = replies.receive()? {
                break r;
            }
        };
        let back = monotonic_ns();
        if reply.header.source_stamp_ns != sent.header.stamp_ns {
            bail!("reply {i} answers another ping");
        }
        if i >= 20 {
            one_way.push(reply.header.stamp_ns - sent.header.stamp_ns);
            round_trip.push(back - sent.header.stamp_ns);
        }
    }
    drop(poses);
    child.wait().context("waiting for pong")?;
    let ms = period.as_secs_f64() * 1e3;
    println!(
        "{}",
        row(
            &format!("floor at the lab's pace: one way, a ping every {ms:.1} ms"),
            summarize(one_way),
            "ping publish → pong woken, received, published"
        )
    );
    println!(
        "{}",
        row(
            &format!("floor at the lab's pace: round trip, a ping every {ms:.1} ms"),
            summarize(round_trip),
            "ping → pong → ping"
        )
    );
    drop(replies);
    drop(bus);
    let left = Bus::sweep(&domain)?;
    if !left.is_empty() {
        bail!("stale files left: {left:?}");
    }
    Ok(())
}

pub fn pong(domain: Option<&str>) -> Result<()> {
    // Exactly the ping's domain: HINT_DOMAIN (the lab's) must not win here.
    let domain = Domain::new(domain.context("pong needs --domain")?)?;
    let bus = Bus::open(&BusConfig::with_fixed_domain("floor-pong", &domain))?;
    let poses = bus.subscriber(&topics::POSE)?;
    let replies = bus.publisher(&topics::SETPOINT)?;
    loop {
        let events = poses.wait(Duration::from_secs(1))?;
        while let Some(p) = poses.receive()? {
            let mut s = Setpoint::new(SetpointMode::Streaming, [0.0; 3], 0.0, p.header.seq);
            s.header.source_stamp_ns = p.header.stamp_ns;
            replies.publish(s)?;
        }
        if events.publisher_left || (events.timed_out && poses.publisher_count() == 0) {
            return Ok(());
        }
    }
}
