//! iceoryx2's own ping-pong, redone: two threads, plain iceoryx2 services
//! (no hint-bus: no header stamping, no validation, no wake-up events),
//! busy-polling, buffer 1, a payload the size of a Pose. Reported like
//! iceoryx2's publish-subscribe benchmark: total time / (2 · iterations),
//! the mean one-way latency, plus the round trip's percentiles (a mean
//! hides the preemptions of a loaded 2-core machine). This is the floor
//! hint-bus adds its cost to.

use anyhow::{anyhow, Result};
use hint_bus::{Bus, BusConfig};
use iceoryx2::prelude::*;
use std::sync::Barrier;
use std::time::Instant;

/// 120 bytes, as `hint_msgs::Pose`.
type PosePayload = [u64; 15];

pub fn run(iterations: u64) -> Result<()> {
    let domain = crate::bench_domain()?;
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("bench-raw", &domain))?;
        let node = bus.node();
        let make = |name: &str| {
            let name: ServiceName = name.try_into().map_err(|e| anyhow!("{e:?}"))?;
            node.service_builder(&name)
                .publish_subscribe::<PosePayload>()
                .history_size(0)
                .subscriber_max_buffer_size(1)
                .enable_safe_overflow(true)
                .create()
                .map_err(|e| anyhow!("{e:?}"))
        };
        let a2b = make("raw/a2b")?;
        let b2a = make("raw/b2a")?;
        let ready = Barrier::new(3);
        let mut elapsed = None;
        let mut round_trips = Vec::with_capacity(iterations as usize);
        std::thread::scope(|s| {
            s.spawn(|| {
                let tx = a2b.publisher_builder().create().unwrap();
                let rx = b2a.subscriber_builder().create().unwrap();
                ready.wait();
                for i in 0..iterations {
                    let sent = Instant::now();
                    tx.send_copy([i; 15]).unwrap();
                    while rx.receive().unwrap().is_none() {}
                    round_trips.push(sent.elapsed().as_nanos() as u64);
                }
            });
            s.spawn(|| {
                let tx = b2a.publisher_builder().create().unwrap();
                let rx = a2b.subscriber_builder().create().unwrap();
                ready.wait();
                for _ in 0..iterations {
                    let got = loop {
                        if let Some(sample) = rx.receive().unwrap() {
                            break *sample;
                        }
                    };
                    tx.send_copy(got).unwrap();
                }
            });
            ready.wait();
            let start = Instant::now();
            // The scope joins both threads before returning.
            elapsed = Some(start);
        });
        let total = elapsed.expect("set in scope").elapsed();
        println!(
            "raw iceoryx2 (2 threads, busy-poll, 120 B): {iterations} round trips in {:.3} s, mean one-way latency {:.0} ns",
            total.as_secs_f64(),
            total.as_nanos() as f64 / (2.0 * iterations as f64)
        );
        println!(
            "raw iceoryx2: round trip {}",
            crate::stats::summarize(round_trips)
        );
    }
    let left = Bus::sweep(&domain)?;
    if !left.is_empty() {
        anyhow::bail!("stale files left: {left:?}");
    }
    Ok(())
}
