//! The first creator of a service fixes its QoS: a mismatch fails at once, clearly.

use crate::support;

use hint_bus::{Bus, BusError};
use hint_msgs::{topics, Message, Pose, Topic};
use iceoryx2::prelude::{ipc, ServiceName};
use iceoryx2::service::builder::Builder;
use support::*;

/// A builder for `topic`'s service (default blimp) straight from iceoryx2,
/// as a tool that did not go through hint-bus would make it.
fn foreign_builder<T: Message>(bus: &Bus, topic: &Topic<T>) -> Builder<ipc::Service> {
    let service = topic.service_name(&hint_msgs::BlimpId::default_blimp());
    let name: ServiceName = service.as_str().try_into().unwrap();
    bus.node().service_builder(&name)
}

#[test]
fn a_topic_created_with_a_smaller_qos_elsewhere_fails_at_once_with_the_reason() {
    with_bus("qos", "another-build", |bus| {
        // A tool that did not go through hint-bus created the pose service
        // with iceoryx2's defaults (fewer slots, smaller buffer).
        let _foreign = foreign_builder(bus, &topics::POSE)
            .publish_subscribe::<Pose>()
            .subscriber_max_buffer_size(2)
            .max_subscribers(2)
            .create()
            .unwrap();
        let err = match bus.subscriber(&topics::POSE) {
            Ok(_) => panic!("opened a service whose QoS cannot hold ours"),
            Err(e) => e,
        };
        match &err {
            BusError::OpenService {
                topic,
                attempts,
                cause,
                ..
            } => {
                assert_eq!(*topic, "hint/one/mocap/pose");
                assert_eq!(*attempts, 1, "a permanent mismatch was retried");
                assert!(cause.contains("another QoS"), "{cause}");
            }
            other => panic!("unexpected error {other}"),
        }
    });
}

#[test]
fn a_topic_created_with_another_payload_type_is_refused() {
    with_bus("type", "another-build", |bus| {
        let _foreign = foreign_builder(bus, &topics::ESTIMATE)
            .publish_subscribe::<u64>()
            .create()
            .unwrap();
        assert!(matches!(
            bus.publisher(&topics::ESTIMATE),
            Err(BusError::OpenService { attempts: 1, .. })
        ));
    });
}

#[test]
fn a_process_of_the_graph_may_open_only_the_ports_the_graph_lists_for_it() {
    in_private_domain("graph", |domain| {
        let push = bus(domain, "hint-push");
        assert!(push.subscriber(&topics::POSE).is_ok());
        assert!(push.publisher(&topics::PUSH_STATE).is_ok());
        let err = match push.publisher(&topics::ESTIMATE) {
            Ok(_) => panic!("hint-push published the filter's estimate"),
            Err(e) => e,
        };
        assert!(matches!(err, BusError::PortNotInGraph { .. }), "{err}");
        assert!(err.to_string().contains("hint/filter/estimate"), "{err}");
        // The radio's node is both `hint-radio run` and `hint-radio estop`.
        let radio = bus(domain, "hint-radio");
        assert!(radio.publisher(&topics::ESTOP).is_ok());
        assert!(radio.subscriber(&topics::ESTIMATE).is_ok());
        assert!(radio.publisher(&topics::ESTIMATE).is_err());
        // A node the table does not know (a test's, a benchmark's) is not checked.
        let other = bus(domain, "test-anything");
        assert!(other.publisher(&topics::ESTIMATE).is_ok());
    });
}
