//! Ping (this process) publishes a Pose; pong (a child) answers with a
//! Setpoint stamped from it. Both sides block in `TopicSubscriber::wait`, as
//! the services do, so the figure includes the wake-up, not a busy poll.
//!
//! With a period the next ping waits for it: at 120 Hz a service sleeps
//! 8 ms between samples, so each wake-up starts from an idle core (and cold
//! caches), which is what a hop in the lab pays; back to back, both
//! processes stay hot on their cores and the figure is the transfer's floor.

use crate::stats::summarize;
use anyhow::{bail, Context, Result};
use hint_bus::{Bus, BusConfig};
use hint_msgs::{monotonic_ns, topics, Pose, Setpoint, SetpointMode};
use std::time::{Duration, Instant};

pub fn ping(iterations: usize, warmup: usize, spin: bool, period: Duration) -> Result<()> {
    let domain = crate::bench_domain()?;
    let bus = Bus::open(&BusConfig::with_fixed_domain("bench-ping", &domain))?;
    let poses = bus.publisher(&topics::POSE)?;
    let replies = bus.subscriber(&topics::SETPOINT)?;
    let pong_args: &[&str] = if spin { &["pong", "--spin"] } else { &["pong"] };
    let mut child = crate::spawn_self(&domain, pong_args)?;
    let ready = Instant::now();
    while poses.subscriber_count() == 0 || replies.publisher_count() == 0 {
        if ready.elapsed() > Duration::from_secs(10) {
            bail!("pong did not start");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut round_trip = Vec::with_capacity(iterations);
    let mut one_way = Vec::with_capacity(iterations);
    for i in 0..warmup + iterations {
        if !period.is_zero() {
            std::thread::sleep(period);
        }
        let sent = poses.publish(Pose::tracked([i as f64 * 1e-6, 0.0, 1.0], [0.0; 3], 0.0))?;
        let reply = loop {
            if !spin {
                replies.wait(Duration::from_secs(1))?;
            }
            if let Some(r) = replies.receive()? {
                break r;
            }
        };
        let back = monotonic_ns();
        if reply.header.source_stamp_ns != sent.header.stamp_ns {
            bail!("reply {i} answers another ping");
        }
        if i >= warmup {
            round_trip.push(back - sent.header.stamp_ns);
            one_way.push(reply.header.stamp_ns - sent.header.stamp_ns);
        }
    }
    drop(poses); // pong exits when its publisher leaves
    let status = child.wait().context("waiting for pong")?;
    let how = match (spin, period.is_zero()) {
        (true, _) => "busy-poll".to_string(),
        (false, true) => "blocking wait".to_string(),
        (false, false) => format!(
            "blocking wait, a ping every {:.1} ms",
            period.as_secs_f64() * 1e3
        ),
    };
    println!(
        "{how}: round trip (ping → pong → ping): {}",
        summarize(round_trip)
    );
    println!(
        "{how}: one way (ping publish → pong publish): {}",
        summarize(one_way)
    );
    println!("pong exited: {status}");
    drop(replies);
    drop(bus);
    let left = Bus::sweep(&domain)?;
    if !left.is_empty() {
        bail!("stale files left: {left:?}");
    }
    Ok(())
}

pub fn pong(spin: bool) -> Result<()> {
    let bus = Bus::open(&BusConfig::new("bench-pong", None))?;
    let poses = bus.subscriber(&topics::POSE)?;
    let replies = bus.publisher(&topics::SETPOINT)?;
    let mut idle_since = Instant::now();
    loop {
        if spin {
            // Events still pile up in the listener: drain them now and then.
            let events = poses.take_events()?;
            let mut got = false;
            while let Some(p) = poses.receive()? {
                got = true;
                let mut s = Setpoint::new(SetpointMode::Streaming, [0.0; 3], 0.0, p.header.seq);
                s.header.source_stamp_ns = p.header.stamp_ns;
                replies.publish(s)?;
            }
            if got {
                idle_since = Instant::now();
            }
            if events.publisher_left || idle_since.elapsed() > Duration::from_secs(2) {
                return Ok(());
            }
            continue;
        }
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
