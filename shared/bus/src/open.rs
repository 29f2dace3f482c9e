//! Opening a topic's two iceoryx2 services with its one QoS, retrying races.

use crate::events;
use crate::publisher::create_with_cleanup;
use crate::{BusError, Ipc};
use hint_msgs::{BlimpId, Message, Topic, TopicQos};
use iceoryx2::node::Node;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::builder::event::{EventCreateError, EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::{event, publish_subscribe};
use std::time::Duration;
use tracing::{debug, warn};

/// Tries before giving up on a transient failure. With the backoff below the
/// whole budget is about 1.5 s: longer than a concurrent cleanup or a racing
/// creator takes, short enough that a supervisor restart is not held up.
const OPEN_ATTEMPTS: u32 = 12;
const FIRST_BACKOFF: Duration = Duration::from_millis(2);
const MAX_BACKOFF: Duration = Duration::from_millis(250);

/// A topic's publish-subscribe service and its companion event service.
pub(crate) struct TopicServices<T: Message> {
    pub pubsub: publish_subscribe::PortFactory<Ipc, T, ()>,
    pub event: event::PortFactory<Ipc>,
    /// The service name (with the blimp id for a per-blimp topic).
    pub name: &'static str,
}

impl<T: Message> TopicServices<T> {
    /// Creates a `port` (publisher, listener, ...) on these services, freeing
    /// dead nodes' slots when they are full; a failure names the port.
    pub(crate) fn create_port<P, E: std::fmt::Debug>(
        &self,
        node: &Node<Ipc>,
        port: &'static str,
        create: impl FnMut() -> Result<P, E>,
    ) -> Result<P, BusError> {
        create_with_cleanup(node, create).map_err(|cause| BusError::CreatePort {
            topic: self.name,
            port,
            cause: format!("{cause:?}"),
        })
    }
}

/// The service name of `topic` for `blimp`, kept for the life of the
/// process: ports and errors hold names as `&'static str`, and a process
/// opens a bounded set of them (topics × blimps), each stored once.
pub(crate) fn service_name<T: Message>(topic: &Topic<T>, blimp: &BlimpId) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    if topic.scope == hint_msgs::Scope::Lab {
        return topic.name;
    }
    let name = topic.service_name(blimp);
    let mut names = NAMES
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|p| p.into_inner());
    if let Some(known) = names.get(name.as_str()) {
        return known;
    }
    let leaked: &'static str = Box::leak(name.into_boxed_str());
    names.insert(leaked);
    leaked
}

pub(crate) fn open_topic<T: Message>(
    node: &Node<Ipc>,
    topic: &Topic<T>,
    blimp: &BlimpId,
) -> Result<TopicServices<T>, BusError> {
    let service = service_name(topic, blimp);
    let name: ServiceName = service.try_into().map_err(|_| BusError::InvalidTopicName {
        name: service.to_string(),
    })?;
    let q = topic.qos;
    let pubsub = with_retry(node, service, "publish-subscribe", || {
        node.service_builder(&name)
            .publish_subscribe::<T>()
            .enable_safe_overflow(TopicQos::SAFE_OVERFLOW)
            .history_size(q.history)
            .subscriber_max_buffer_size(q.subscriber_buffer)
            .subscriber_max_borrowed_samples(q.subscriber_max_borrowed)
            .max_publishers(q.max_publishers)
            .max_subscribers(q.max_subscribers)
            .max_nodes(q.max_nodes)
            .open_or_create()
            .map_err(|e| (pubsub_is_transient(&e), format!("{e:?}")))
    })?;
    let event = with_retry(node, service, "event", || {
        node.service_builder(&name)
            .event()
            .max_notifiers(q.event_max_notifiers())
            .max_listeners(q.event_max_listeners())
            .max_nodes(q.max_nodes)
            .event_id_max_value(events::MAX_EVENT_ID)
            .notifier_created_event(events::id(events::PUBLISHER_JOINED))
            .notifier_dropped_event(events::id(events::PUBLISHER_LEFT))
            .notifier_dead_event(events::id(events::PUBLISHER_DIED))
            .open_or_create()
            .map_err(|e| (event_is_transient(&e), format!("{e:?}")))
    })?;
    Ok(TopicServices {
        pubsub,
        event,
        name: service,
    })
}

/// Runs `attempt` until it succeeds, fails permanently, or the budget is
/// spent. Before each retry it cleans up dead nodes: the usual cause of a
/// transient failure at start is a predecessor's stale resources (or another
/// process in the middle of removing them).
fn with_retry<R>(
    node: &Node<Ipc>,
    topic: &'static str,
    pattern: &'static str,
    mut attempt: impl FnMut() -> Result<R, (bool, String)>,
) -> Result<R, BusError> {
    let mut backoff = FIRST_BACKOFF;
    for n in 1..=OPEN_ATTEMPTS {
        match attempt() {
            Ok(r) => {
                if n > 1 {
                    debug!(topic, pattern, attempts = n, "opened after retrying");
                }
                return Ok(r);
            }
            Err((transient, cause)) if transient && n < OPEN_ATTEMPTS => {
                let cleaned = node.try_cleanup_dead_nodes();
                warn!(topic, pattern, attempt = n, %cause, cleaned_dead_nodes = cleaned.cleanups,
                    "opening a service failed transiently; retrying");
                std::thread::sleep(backoff);
                backoff = (backoff * 2).min(MAX_BACKOFF);
            }
            Err((_, cause)) => {
                return Err(BusError::OpenService {
                    topic,
                    pattern,
                    attempts: n,
                    cause: explain(&cause),
                })
            }
        }
    }
    unreachable!("the last attempt returns")
}

/// Adds the likely reason to iceoryx2's terse error names.
fn explain(cause: &str) -> String {
    if cause.contains("DoesNotSupportRequested") || cause.contains("Incompatible") {
        format!(
            "{cause} (the service was created with another QoS or type: a process of \
             another build, or a tool that did not open it through hint-bus, is running in this domain)"
        )
    } else {
        cause.to_string()
    }
}

fn pubsub_is_transient(e: &PublishSubscribeOpenOrCreateError) -> bool {
    use PublishSubscribeCreateError as C;
    use PublishSubscribeOpenError as O;
    match e {
        PublishSubscribeOpenOrCreateError::SystemInFlux => true,
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(o) => matches!(
            o,
            O::DoesNotExist
                | O::IsMarkedForDestruction
                | O::HangsInCreation
                | O::ServiceInCorruptedState
                | O::ExceedsMaxNumberOfNodes
                | O::InternalFailure
        ),
        PublishSubscribeOpenOrCreateError::PublishSubscribeCreateError(c) => matches!(
            c,
            C::AlreadyExists
                | C::IsBeingCreatedByAnotherInstance
                | C::HangsInCreation
                | C::ServiceInCorruptedState
                | C::InternalFailure
        ),
    }
}

fn event_is_transient(e: &EventOpenOrCreateError) -> bool {
    use EventCreateError as C;
    use EventOpenError as O;
    match e {
        EventOpenOrCreateError::SystemInFlux => true,
        EventOpenOrCreateError::EventOpenError(o) => matches!(
            o,
            O::DoesNotExist
                | O::IsMarkedForDestruction
                | O::HangsInCreation
                | O::ServiceInCorruptedState
                | O::ExceedsMaxNumberOfNodes
                | O::InternalFailure
        ),
        EventOpenOrCreateError::EventCreateError(c) => matches!(
            c,
            C::AlreadyExists
                | C::IsBeingCreatedByAnotherInstance
                | C::ServiceInCorruptedState
                | C::InternalFailure
        ),
    }
}
