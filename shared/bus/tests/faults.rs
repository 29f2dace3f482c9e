//! Crashes: a SIGKILLed subscriber, a SIGKILLed publisher restarted, bad input.

use crate::support;

use hint_bus::{testing, BusError};
use hint_msgs::topics;
use std::sync::mpsc::channel;
use std::time::Duration;
use support::*;

#[test]
fn a_sigkilled_subscriber_does_not_block_its_publisher() {
    in_private_domain("deadsub", |domain| {
        let mut stuck = Fixture::start(domain, "hang-subscriber");
        let bus = bus(domain, "radio");
        let live = bus.subscriber(&topics::SETPOINT).unwrap();
        stuck.sigkill();
        // Far more than the dead subscriber's buffer: without safe overflow
        // the publisher would wait for it forever. Run it on a thread so a
        // regression fails the test instead of hanging it.
        let (done_tx, done_rx) = channel();
        let domain2 = domain.clone();
        let publisher = std::thread::spawn(move || {
            let bus = support::bus(&domain2, "radio-publisher");
            let setpoints = bus.publisher(&topics::SETPOINT).unwrap();
            let n = topics::SETPOINT.qos.subscriber_buffer * 20;
            let mut last = None;
            for _ in 0..n {
                last = Some(setpoints.publish(testing::setpoint()).unwrap());
            }
            done_tx.send(last.unwrap().header.seq).unwrap();
            // Hold the publisher until the live subscriber has read.
            std::thread::sleep(Duration::from_millis(300));
        });
        let last_seq = done_rx
            .recv_timeout(Duration::from_secs(30))
            .expect("publisher blocked by a dead subscriber");
        // The live subscriber overflowed too, keeping the newest samples.
        let newest = live.latest().unwrap().expect("live subscriber got nothing");
        assert_eq!(newest.header.seq, last_seq);
        publisher.join().unwrap();
    });
}

#[test]
fn a_publisher_restarted_after_sigkill_opens_its_topic_again() {
    with_bus("restart", "push-detector", |bus| {
        let poses = bus.subscriber(&topics::POSE).unwrap();
        // More restarts than the topic has publisher slots: each dead
        // predecessor's slot must be reclaimed for the next to open.
        let rounds = topics::POSE.qos.max_publishers + 2;
        let mut publisher_ids = Vec::new();
        for round in 0..rounds {
            let mut mocap = Fixture::start(bus.domain(), "publish-poses");
            let first = loop {
                poses.wait(Duration::from_secs(5)).unwrap();
                if let Some(p) = poses.latest().unwrap() {
                    break p;
                }
            };
            publisher_ids.push(first.header.publisher_id);
            mocap.sigkill();
            // A dead node is found only when someone looks.
            let mut died = false;
            for _ in 0..100 {
                bus.cleanup_dead_nodes();
                let events = poses.wait(Duration::from_millis(50)).unwrap();
                while poses.receive().unwrap().is_some() {}
                if events.publisher_died {
                    died = true;
                    break;
                }
            }
            assert!(died, "round {round}: no publisher-died event after SIGKILL");
            assert_eq!(
                poses.publisher_count(),
                0,
                "round {round}: dead publisher still listed"
            );
        }
        publisher_ids.sort();
        publisher_ids.dedup();
        assert_eq!(
            publisher_ids.len(),
            rounds,
            "a restart reused a publisher id"
        );
        assert!(bus.list_nodes().iter().all(|n| n.alive));
    });
}

#[test]
fn an_invalid_message_is_refused_on_publish_and_dropped_on_receive() {
    with_bus("invalid", "mocap", |bus| {
        let poses = bus.publisher(&topics::POSE).unwrap();
        let radio = bus.subscriber(&topics::POSE).unwrap();
        let mut nan = testing::pose();
        nan.position[0] = f64::NAN;
        assert!(matches!(
            poses.publish(nan),
            Err(BusError::InvalidOutgoing { kind: "Pose", .. })
        ));
        // A faulty publisher that skips the check: the receiver drops it.
        poses.publish_unchecked(nan).unwrap();
        let good = poses.publish(testing::pose()).unwrap();
        assert_eq!(radio.receive().unwrap(), Some(good));
        assert_eq!(radio.invalid_dropped(), 1);
    });
}

#[test]
fn a_service_stopped_with_sigterm_leaves_nothing_in_shared_memory() {
    let domain = private_domain("sigterm");
    let mut subscriber = Fixture::start(&domain, "hang-subscriber");
    let mut publisher = Fixture::start(&domain, "publish-poses");
    // Blocked in a 10 s wait: the signal must cut it short, not fail it.
    let mut waiter = Fixture::start(&domain, "wait-estimates");
    for f in [&mut subscriber, &mut publisher, &mut waiter] {
        // SAFETY: plain kill(2) on our own child.
        assert_eq!(unsafe { libc::kill(f.child.id() as i32, libc::SIGTERM) }, 0);
        assert_eq!(
            f.wait_exit_code(),
            Some(0),
            "did not exit cleanly on SIGTERM"
        );
    }
    // No sweep first: a clean exit must remove its own resources. Only the
    // domain's node counter, which iceoryx2 keeps on purpose, may remain.
    let left: Vec<_> = hint_bus::stale_files(&domain)
        .into_iter()
        .filter(|p| !p.to_string_lossy().ends_with(".global_mgmt"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    assert_no_leftovers(&domain);
}

#[test]
fn publishers_starting_together_after_their_predecessors_were_killed_all_open() {
    in_private_domain("stampede", |domain| {
        let slots = topics::POSE.qos.max_publishers;
        // Fill every publisher slot, then kill them all: the slots are now
        // held by dead nodes nobody has cleaned up yet.
        let mut dead: Vec<Fixture> = (0..slots)
            .map(|_| Fixture::start(domain, "publish-poses"))
            .collect();
        for f in &mut dead {
            f.sigkill();
        }
        // A full set of successors at the same instant: each must clean up
        // (or wait for another's cleanup) and open, none may give up.
        let successors: Vec<Fixture> = (0..slots)
            .map(|_| Fixture::spawn(domain, "publish-poses"))
            .collect();
        for f in &successors {
            f.expect_ready("successor publisher");
        }
        let bus = bus(domain, "observer");
        let poses = bus.subscriber(&topics::POSE).unwrap();
        let mut from = std::collections::BTreeSet::new();
        for _ in 0..500 {
            poses.wait(Duration::from_millis(20)).unwrap();
            while let Some(p) = poses.receive().unwrap() {
                from.insert(p.header.publisher_id);
            }
            if from.len() == slots {
                break;
            }
        }
        assert_eq!(from.len(), slots, "not every successor is publishing");
    });
}

#[test]
fn a_subscriber_that_falls_behind_loses_the_oldest_and_counts_them() {
    with_bus("overflow", "slow-reader", |bus| {
        let poses = bus.publisher(&topics::POSE).unwrap();
        let slow = bus.subscriber(&topics::POSE).unwrap();
        let mut unstamped = testing::pose();
        unstamped.header.source_stamp_ns = 0;
        // The first message makes the publisher known (a late joiner's first
        // sequence number is not a gap).
        poses.publish(unstamped).unwrap();
        let first = slow.receive().unwrap().unwrap();
        // A pose is a latency chain's origin: left at 0, its source stamp is its own stamp.
        assert_eq!(first.header.source_stamp_ns, first.header.stamp_ns);

        let buffer = topics::POSE.qos.subscriber_buffer as u64;
        let extra = 10;
        let mut last = None;
        for _ in 0..buffer + extra {
            last = Some(poses.publish(unstamped).unwrap());
        }
        let mut seqs = Vec::new();
        while let Some(p) = slow.receive().unwrap() {
            seqs.push(p.header.seq);
        }
        assert_eq!(
            seqs.len() as u64,
            buffer,
            "buffer did not hold exactly its size"
        );
        assert_eq!(
            seqs.last(),
            Some(&last.unwrap().header.seq),
            "newest not kept"
        );
        assert_eq!(seqs[0], 1 + extra, "the oldest were not the ones dropped");
        assert_eq!(slow.lost(), extra);
    });
}
