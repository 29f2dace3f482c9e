//! Crashes: a SIGKILLed subscriber, a SIGKILLed publisher restarted, bad input.

mod support;

use hint_bus::{testing, BusError};
use hint_msgs::topics;
use std::sync::mpsc::channel;
use std::time::Duration;
use support::*;

#[test]
fn a_sigkilled_subscriber_does_not_block_its_publisher() {
    let domain = private_domain("deadsub");
    {
        let mut stuck = Fixture::start(&domain, "hang-subscriber");
        let bus = bus(&domain, "radio");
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
    }
    assert_no_leftovers(&domain);
}

#[test]
fn a_publisher_restarted_after_sigkill_opens_its_topic_again() {
    let domain = private_domain("restart");
    {
        let bus = bus(&domain, "push-detector");
        let poses = bus.subscriber(&topics::POSE).unwrap();
        // More restarts than the topic has publisher slots: each dead
        // predecessor's slot must be reclaimed for the next to open.
        let rounds = topics::POSE.qos.max_publishers + 2;
        let mut publisher_ids = Vec::new();
        for round in 0..rounds {
            let mut mocap = Fixture::start(&domain, "publish-poses");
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
    }
    assert_no_leftovers(&domain);
}

#[test]
fn an_invalid_message_is_refused_on_publish_and_dropped_on_receive() {
    let domain = private_domain("invalid");
    {
        let bus = bus(&domain, "mocap");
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
    }
    assert_no_leftovers(&domain);
}
