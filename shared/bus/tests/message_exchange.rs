//! Every message type crosses between two real processes; history; isolation.

use crate::support;

use hint_bus::testing;
use hint_msgs::{topics, Message};
use std::collections::HashMap;
use std::time::Duration;
use support::*;

#[test]
fn every_message_type_crosses_from_this_process_to_another() {
    in_private_domain("exchange", |domain| {
        let mut receiver = Fixture::start(domain, "receive-all");
        let bus = bus(domain, "exchange-sender");
        let mut sent: HashMap<&str, String> = HashMap::new();
        // Publishers stay alive until the receiver is done (their samples live in them).
        let mut publishers: Vec<Box<dyn std::any::Any>> = Vec::new();
        fn send<T: Message>(
            bus: &hint_bus::Bus,
            topic: &hint_msgs::Topic<T>,
            msg: T,
            sent: &mut HashMap<&'static str, String>,
            publishers: &mut Vec<Box<dyn std::any::Any>>,
        ) {
            let p = bus.publisher(topic).unwrap();
            let as_sent = p.publish(msg).unwrap();
            assert_eq!(as_sent.header().seq, 0);
            assert!(as_sent.header().stamp_ns > 0);
            sent.insert(T::KIND, format!("{:?}", as_sent));
            publishers.push(Box::new(p));
        }
        let (s, p) = (&mut sent, &mut publishers);
        send(&bus, &topics::POSE, testing::pose(), s, p);
        send(
            &bus,
            &topics::PUSH_INCREMENT,
            testing::push_increment(),
            s,
            p,
        );
        send(&bus, &topics::PUSH_STATE, testing::push_state(), s, p);
        send(
            &bus,
            &topics::DIRECTIONAL_HINT,
            testing::directional_hint(),
            s,
            p,
        );
        send(&bus, &topics::TRANSCRIPT, testing::transcript(), s, p);
        send(&bus, &topics::ESTIMATE, testing::estimate(), s, p);
        send(&bus, &topics::SETPOINT, testing::setpoint(), s, p);
        send(&bus, &topics::ESTOP, testing::estop(), s, p);

        let mut received = HashMap::new();
        while received.len() < 8 {
            let line = receiver.next_line().expect("receiver went quiet");
            let (kind, debug) = line.split_once(' ').unwrap();
            received.insert(kind.to_string(), debug.to_string());
        }
        assert_eq!(receiver.wait_exit_code(), Some(0));
        for (kind, debug) in &sent {
            assert_eq!(
                received.get(*kind),
                Some(debug),
                "{kind} changed in transit"
            );
        }
    });
}

#[test]
fn a_late_joiner_gets_the_last_estimate_from_history() {
    with_bus("late", "late-filter", |bus| {
        let estimates = bus.publisher(&topics::ESTIMATE).unwrap();
        estimates.publish(testing::estimate()).unwrap();
        let mut last = testing::estimate();
        last.step = 10;
        let last = estimates.publish(last).unwrap();

        let mut joiner = Fixture::start(bus.domain(), "late-estimate");
        // The filter is idle (no new evidence): only its periodic tick serves history.
        let mut line = None;
        for _ in 0..200 {
            estimates.serve_late_joiners().unwrap();
            if let Ok(Some(_)) = joiner.child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        if let Some(l) = joiner.next_line() {
            line = Some(l);
        }
        assert_eq!(
            line,
            Some(format!("Estimate {last:?}")),
            "not the last estimate"
        );
        assert_eq!(joiner.wait_exit_code(), Some(0));
    });
}

#[test]
fn a_late_joiner_of_a_topic_without_history_gets_nothing_old() {
    with_bus("nohist", "nohist", |bus| {
        let poses = bus.publisher(&topics::POSE).unwrap();
        poses.publish(testing::pose()).unwrap();
        let late = bus.subscriber(&topics::POSE).unwrap();
        assert!(poses.serve_late_joiners().unwrap());
        assert_eq!(late.receive().unwrap(), None);
        let fresh = poses.publish(testing::pose()).unwrap();
        assert_eq!(late.receive().unwrap(), Some(fresh));
    });
}

#[test]
fn two_domains_do_not_see_each_other() {
    let a = private_domain("dom_a");
    let b = private_domain("dom_b");
    {
        let bus_a = bus(&a, "in-a");
        let bus_b = bus(&b, "in-b");
        let pub_a = bus_a.publisher(&topics::ESTIMATE).unwrap();
        let sub_a = bus_a.subscriber(&topics::ESTIMATE).unwrap();
        let sub_b = bus_b.subscriber(&topics::ESTIMATE).unwrap();
        let sent = pub_a.publish(testing::estimate()).unwrap();
        // Same domain: delivered (so the silence below means something).
        assert_eq!(sub_a.receive().unwrap(), Some(sent));
        let woke = sub_b.wait(Duration::from_millis(100)).unwrap();
        assert!(woke.timed_out, "domain b was woken by domain a: {woke:?}");
        assert_eq!(sub_b.receive().unwrap(), None);
        assert_eq!(sub_b.publisher_count(), 0);
        let names_in_b: Vec<_> = bus_b
            .list_nodes()
            .into_iter()
            .filter_map(|n| n.name)
            .collect();
        assert_eq!(names_in_b, ["in-b"]);
    }
    assert_no_leftovers(&a);
    assert_no_leftovers(&b);
}

#[test]
fn two_blimps_poses_stay_apart_and_the_lab_wide_topics_are_shared() {
    in_private_domain("blimps", |domain| {
        let (one, two) = (
            hint_msgs::BlimpId::new("one").unwrap(),
            hint_msgs::BlimpId::new("two").unwrap(),
        );
        let world = bus(domain, "world");
        let to_one = world.publisher_for(&topics::POSE, &one).unwrap();
        let to_two = world.publisher_for(&topics::POSE, &two).unwrap();
        // A service of blimp two opens its own topics with plain `subscriber`.
        let of_two = hint_bus::Bus::open(
            &hint_bus::BusConfig::with_fixed_domain("svc-two", domain).for_blimp(Some("two")),
        )
        .unwrap();
        assert_eq!(of_two.blimp(), &two);
        let poses_two = of_two.subscriber(&topics::POSE).unwrap();
        assert_eq!(poses_two.topic(), "hint/mocap/pose");
        assert_eq!(poses_two.service(), "hint/two/mocap/pose");
        let poses_one = world.subscriber_for(&topics::POSE, &one).unwrap();
        let sent_one = to_one.publish(testing::pose()).unwrap();
        assert_eq!(poses_one.receive().unwrap(), Some(sent_one));
        assert_eq!(poses_two.receive().unwrap(), None, "two got one's pose");
        let sent_two = to_two.publish(testing::pose()).unwrap();
        assert_eq!(poses_two.receive().unwrap(), Some(sent_two));
        assert_eq!(poses_one.receive().unwrap(), None, "one got two's pose");
        // The e-stop is the room's: blimp two's service hears the world's.
        let estops = of_two.subscriber(&topics::ESTOP).unwrap();
        let e = world.publisher(&topics::ESTOP).unwrap();
        let sent = e.publish(testing::estop()).unwrap();
        assert_eq!(estops.receive().unwrap(), Some(sent));
        assert!(hint_bus::Bus::open(
            &hint_bus::BusConfig::with_fixed_domain("bad", domain).for_blimp(Some("Two/3"))
        )
        .is_err());
    });
}
