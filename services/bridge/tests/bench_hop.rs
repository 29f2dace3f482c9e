//! Benchmark, not a test (ignored by default): the added latency and the
//! throughput limit of a bridged hop against a local hop, in the same run.
//!
//!   cargo test --release -p hint-bridge --test integration -- bench_hop --ignored --nocapture
//!
//! One publisher on domain B; one subscriber on B (the local hop) and one
//! on domain A behind two hint-bridges over Zenoh on loopback (TLS with
//! client certificates and the access control of deploy/bridge/zenoh.json5,
//! as deployed). Latency: receive time minus the publish stamp, both on
//! this process's monotonic clock (`source_stamp_ns` survives the bridge).
//! Prints Markdown rows for BENCHMARKS.md.

use crate::support;

use hint_bus::testing;
use hint_bus::{Bus, BusConfig, Domain};
use hint_msgs::{monotonic_ns, topics, Message, PushIncrement, Topic};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::*;

/// Latencies (ns) of every message a thread received on `topic` in `domain`.
fn receive_all<T: Message>(
    domain: Domain,
    topic: &'static Topic<T>,
    stop: Arc<AtomicBool>,
    ready: std::sync::mpsc::Sender<()>,
) -> std::thread::JoinHandle<Vec<u64>> {
    std::thread::spawn(move || {
        let bus = Bus::open(&BusConfig::with_fixed_domain("bench-sub", &domain)).unwrap();
        let sub = bus.subscriber(topic).unwrap();
        let _ = ready.send(());
        let mut lat = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            let _ = sub.wait(Duration::from_millis(20));
            while let Ok(Some(m)) = sub.receive() {
                let now = monotonic_ns();
                lat.push(now.saturating_sub(m.header().source_stamp_ns));
            }
        }
        lat
    })
}

fn pct(sorted: &[u64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i] as f64 / 1000.0
}

struct Run {
    local: Vec<u64>,
    bridged: Vec<u64>,
    sent: usize,
    seconds: f64,
}

/// Publishes `count` messages made by `make` on B, `gap` apart (zero: as
/// fast as possible), and collects both hops.
fn run<T: Message>(
    da: &Domain,
    db: &Domain,
    topic: &'static Topic<T>,
    count: usize,
    gap: Duration,
    make: impl Fn() -> T,
) -> Run {
    let stop = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let local = receive_all(db.clone(), topic, stop.clone(), ready_tx.clone());
    let bridged = receive_all(da.clone(), topic, stop.clone(), ready_tx);
    ready_rx.recv().unwrap();
    ready_rx.recv().unwrap();
    let bus = Bus::open(&BusConfig::with_fixed_domain("bench-pub", db)).unwrap();
    let publisher = bus.publisher(topic).unwrap();
    // Let the bridges see the new publisher's subscribers' interest settle.
    std::thread::sleep(Duration::from_millis(500));
    let start = Instant::now();
    for _ in 0..count {
        let mut m = make();
        m.header_mut().source_stamp_ns = monotonic_ns();
        publisher.publish(m).unwrap();
        if !gap.is_zero() {
            std::thread::sleep(gap);
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    std::thread::sleep(Duration::from_millis(1500));
    stop.store(true, Ordering::Relaxed);
    let mut local = local.join().unwrap();
    let mut bridged = bridged.join().unwrap();
    local.sort_unstable();
    bridged.sort_unstable();
    Run {
        local,
        bridged,
        sent: count,
        seconds,
    }
}

fn row(what: &str, r: &Run) {
    for (hop, lat) in [("local", &r.local), ("bridged", &r.bridged)] {
        println!(
            "| {what} | {hop} | {}/{} | {:.0} | {:.1} | {:.1} | {:.1} |",
            lat.len(),
            r.sent,
            lat.len() as f64 / r.seconds,
            pct(lat, 0.5),
            pct(lat, 0.9),
            pct(lat, 0.99),
        );
    }
}

#[test]
#[ignore = "a benchmark: run with --ignored --release"]
fn bridged_hop_against_a_local_hop() {
    let dir = run_dir("bench");
    let pki = dir.join("pki");
    let lo = || vec!["127.0.0.1".to_string()];
    make_pki(&pki, &[("lab-a", lo()), ("lab-b", lo())]);
    let head = "key_prefix = \"hint/bench\"\ninbound_queue = 4096\nsummary_s = 5.0";
    let topics = ["hint/mocap/pose", "hint/push/increment"];
    let config_a = loopback_config(&dir, "a.toml", "lab-a", head, &topics, "in");
    let config_b = loopback_config(&dir, "b.toml", "lab-b", head, &topics, "out");
    let (da, db) = (domain("bench-a"), domain("bench-b"));
    let port = 30_000 + (std::process::id() % 10_000) as u16;
    let (a, b) = loopback_pair(&dir, &pki, (&da, &config_a), (&db, &config_b), port);
    println!("| message | hop | received/sent | msg/s | p50 µs | p90 µs | p99 µs |");
    println!("|---|---|---|---|---|---|---|");
    for (label, n, period) in [
        ("Pose 120 B at 120 Hz", 1200, Duration::from_millis(8)),
        ("Pose 120 B, flat out", 100_000, Duration::ZERO),
    ] {
        row(
            label,
            &run(&da, &db, &topics::POSE, n, period, testing::pose),
        );
    }
    let r = run(
        &da,
        &db,
        &topics::PUSH_INCREMENT,
        20_000,
        Duration::ZERO,
        testing::push_increment,
    );
    row(
        &format!(
            "PushIncrement {} B, flat out",
            core::mem::size_of::<PushIncrement>()
        ),
        &r,
    );
    drop((a, b));
    for log in ["a.log", "b.log"] {
        let text = std::fs::read_to_string(dir.join(log)).unwrap_or_default();
        let summary = text.lines().rev().find(|l| l.contains("bridge summary"));
        eprintln!("{log}: {}", summary.unwrap_or("(no summary)"));
    }
    for d in [&da, &db] {
        assert!(sweep(d).is_empty());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
