//! Sending on a topic: stamp, validate, send, wake the subscribers.

use crate::events;
use crate::open::TopicServices;
use crate::{BusError, Ipc};
use hint_msgs::{monotonic_ns, Message, Topic};
use iceoryx2::node::Node;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::CallbackProgression;
use iceoryx2::prelude::PortFactory;
use std::cell::Cell;
use std::collections::BTreeSet;

/// One publisher on one topic. Methods take `&self` so a publisher can be
/// used from inside a WaitSet callback that also borrows other ports.
pub struct TopicPublisher<T: Message> {
    /// The topic's name (`hint/mocap/pose`), the same for every blimp.
    topic: &'static str,
    services: TopicServices<T>,
    publisher: Publisher<Ipc, T, ()>,
    notifier: Notifier<Ipc>,
    publisher_id: u64,
    next_seq: Cell<u64>,
    /// Subscriber ids at the last [`Self::serve_late_joiners`].
    known_subscribers: std::cell::RefCell<BTreeSet<u128>>,
}

impl<T: Message> TopicPublisher<T> {
    /// The port on `topic`'s opened `services`.
    pub(crate) fn open(
        node: &Node<Ipc>,
        topic: &Topic<T>,
        services: TopicServices<T>,
    ) -> Result<Self, BusError> {
        let publisher = services.create_port(node, "publisher", || {
            services.pubsub.publisher_builder().create()
        })?;
        let notifier = services.create_port(node, "notifier", || {
            services.event.notifier_builder().create()
        })?;
        Ok(Self {
            topic: topic.name,
            publisher_id: publisher_id(publisher.id().value()),
            services,
            publisher,
            notifier,
            next_seq: Cell::new(0),
            known_subscribers: Default::default(),
        })
    }

    /// Stamps the header (`seq`, `stamp_ns`, `publisher_id`; the caller's
    /// `source_stamp_ns` is kept), refuses an invalid message, sends it and
    /// wakes the subscribers. Returns the message as sent.
    pub fn publish(&self, msg: T) -> Result<T, BusError> {
        msg.validate().map_err(|cause| BusError::InvalidOutgoing {
            topic: self.services.name,
            kind: T::KIND,
            cause,
        })?;
        self.publish_unchecked(msg)
    }

    /// Publishes without validating: only for fault fixtures that must put
    /// bad input on a topic to test that receivers drop it.
    pub fn publish_unchecked(&self, msg: T) -> Result<T, BusError> {
        self.send(msg, monotonic_ns())
    }

    /// Publishes (validated) as made at `stamp_ns` instead of now: for a
    /// test that runs a service on a mock clock and so must stamp what it
    /// feeds it on that clock. Not for services.
    pub fn publish_stamped(&self, msg: T, stamp_ns: u64) -> Result<T, BusError> {
        msg.validate().map_err(|cause| BusError::InvalidOutgoing {
            topic: self.services.name,
            kind: T::KIND,
            cause,
        })?;
        self.send(msg, stamp_ns)
    }

    fn send(&self, mut msg: T, stamp_ns: u64) -> Result<T, BusError> {
        let header = msg.header_mut();
        header.seq = self.next_seq.get();
        header.publisher_id = self.publisher_id;
        header.stamp_ns = stamp_ns;
        if T::IS_SOURCE && header.source_stamp_ns == 0 {
            header.source_stamp_ns = header.stamp_ns;
        }
        let publish_err = |e: &dyn std::fmt::Debug| BusError::Publish {
            topic: self.services.name,
            cause: format!("{e:?}"),
        };
        let sample = self.publisher.loan_uninit().map_err(|e| publish_err(&e))?;
        sample
            .write_payload(msg)
            .send()
            .map_err(|e| publish_err(&e))?;
        self.next_seq.set(self.next_seq.get() + 1);
        self.notifier
            .notify_with_custom_event_id(events::id(events::SAMPLE_SENT))
            .map_err(|e| publish_err(&e))?;
        Ok(msg)
    }

    /// Delivers the history to subscribers that connected since the last
    /// send and wakes them.
    ///
    /// iceoryx2 hands a late joiner its history only when the publisher next
    /// updates its connections, which `send` does; a publisher of a state
    /// topic that may stay silent (the estimate between hints) calls this on
    /// its periodic tick, so a late joiner waits at most one tick. Cheap when
    /// nothing changed: it compares subscriber ids.
    pub fn serve_late_joiners(&self) -> Result<bool, BusError> {
        let mut now = BTreeSet::new();
        self.services
            .pubsub
            .dynamic_config()
            .list_subscribers(|details| {
                now.insert(details.subscriber_id.value());
                CallbackProgression::Continue
            });
        let mut known = self.known_subscribers.borrow_mut();
        let joined = now.difference(&known).next().is_some();
        *known = now;
        if !joined {
            return Ok(false);
        }
        let err = |e: &dyn std::fmt::Debug| BusError::Publish {
            topic: self.services.name,
            cause: format!("{e:?}"),
        };
        self.publisher.update_connections().map_err(|e| err(&e))?;
        self.notifier
            .notify_with_custom_event_id(events::id(events::SAMPLE_SENT))
            .map_err(|e| err(&e))?;
        Ok(true)
    }

    /// The topic's name, without the blimp (what tools compare with `topics::X.name`).
    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// The iceoryx2 service name, with the blimp for a per-blimp topic.
    pub fn service(&self) -> &'static str {
        self.services.name
    }

    /// The id every header from this publisher carries.
    pub fn publisher_id(&self) -> u64 {
        self.publisher_id
    }

    /// Subscribers connected now (taps and tools included).
    pub fn subscriber_count(&self) -> usize {
        self.services
            .pubsub
            .dynamic_config()
            .number_of_subscribers()
    }
}

/// A 64-bit id from iceoryx2's 128-bit unique port id (unique per port and
/// process start, so a restarted service gets a new one).
fn publisher_id(unique: u128) -> u64 {
    (unique as u64) ^ ((unique >> 64) as u64)
}

/// Creates a port; if its slots are full, dead predecessors may hold them:
/// clean up dead nodes and try again, a bounded number of times (another
/// process starting at the same moment may be in the middle of that cleanup).
pub(crate) fn create_with_cleanup<P, E: std::fmt::Debug>(
    node: &Node<Ipc>,
    mut create: impl FnMut() -> Result<P, E>,
) -> Result<P, E> {
    const ATTEMPTS: u32 = 12;
    let mut backoff = std::time::Duration::from_millis(2);
    let mut attempt = 1;
    loop {
        match create() {
            Ok(p) => return Ok(p),
            Err(e) if attempt < ATTEMPTS && format!("{e:?}").starts_with("ExceedsMax") => {
                let cleaned = node.try_cleanup_dead_nodes();
                tracing::warn!(cause = ?e, attempt, cleaned_dead_nodes = cleaned.cleanups,
                    "port slots full; cleaning up dead nodes and retrying");
                std::thread::sleep(backoff);
                backoff = (backoff * 2).min(std::time::Duration::from_millis(250));
                attempt += 1;
            }
            Err(e) => return Err(e),
        }
    }
}
