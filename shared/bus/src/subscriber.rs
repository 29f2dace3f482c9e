//! Receiving on a topic: block until woken, drop what is invalid.

use crate::events::TopicEvents;
use crate::open::TopicServices;
use crate::{BusError, Ipc};
use hint_msgs::{Message, Topic};
use iceoryx2::node::Node;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::PortFactory;
use iceoryx2::prelude::{
    FileDescriptor, FileDescriptorBased, SynchronousMultiplexing, WaitSet, WaitSetGuard,
};
use std::cell::Cell;
use std::time::Duration;
use tracing::warn;

/// Log the first invalid message and then every this-many, so a publisher
/// gone mad cannot flood the log.
const INVALID_LOG_EVERY: u64 = 100;

/// One subscriber on one topic, with the listener that wakes it.
///
/// Messages are copied out of shared memory on receipt: they are at most a
/// few KiB, a copy costs far less than the wake-up, and a copy frees the
/// sample at once, so a slow service can never exhaust the borrow slots.
pub struct TopicSubscriber<T: Message> {
    /// The topic's name (`hint/mocap/pose`), the same for every blimp.
    topic: &'static str,
    services: TopicServices<T>,
    subscriber: Subscriber<Ipc, T, ()>,
    listener: Listener<Ipc>,
    invalid_dropped: Cell<u64>,
    sequence: std::cell::RefCell<SequenceTracker>,
}

impl<T: Message> TopicSubscriber<T> {
    /// The port on `topic`'s opened `services`.
    pub(crate) fn open(
        node: &Node<Ipc>,
        topic: &Topic<T>,
        services: TopicServices<T>,
    ) -> Result<Self, BusError> {
        // The listener first: a sample sent between the two creations then
        // still wakes us.
        let listener = services.create_port(node, "listener", || {
            services.event.listener_builder().create()
        })?;
        let subscriber = services.create_port(node, "subscriber", || {
            let builder = services.pubsub.subscriber_builder();
            builder.history_request(topic.qos.history).create()
        })?;
        Ok(Self {
            topic: topic.name,
            services,
            subscriber,
            listener,
            invalid_dropped: Cell::new(0),
            sequence: Default::default(),
        })
    }

    /// Blocks (no spinning) until a publisher notifies or `timeout` passes,
    /// and reports what happened. Then call [`Self::receive`] until `None`.
    /// If samples are already waiting it returns at once.
    pub fn wait(&self, timeout: Duration) -> Result<TopicEvents, BusError> {
        let mut events = self.take_events()?;
        if !events.is_empty() || self.has_samples()? {
            return Ok(events);
        }
        match self
            .listener
            .timed_wait(|e| events.record(e.id, e.count), timeout)
        {
            Ok(_) => {}
            // SIGTERM/SIGINT cut the wait short: not a failure, the loop's
            // `bus.stop_requested()` ends the service cleanly.
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                events.interrupted = true;
                return Ok(events);
            }
            Err(e) => {
                return Err(BusError::Wait {
                    topic: self.services.name,
                    cause: format!("{e:?}"),
                })
            }
        }
        events.timed_out = events.is_empty();
        Ok(events)
    }

    /// Drains the pending wake-ups without blocking. After a WaitSet woke on
    /// this subscriber, call this *before* [`Self::receive`]: a WaitSet keeps
    /// waking while events are unread (100 % CPU), and draining events after
    /// the samples could swallow the wake-up of a sample that arrived in between.
    pub fn take_events(&self) -> Result<TopicEvents, BusError> {
        let mut events = TopicEvents::default();
        self.listener
            .try_wait(|e| events.record(e.id, e.count))
            .map_err(|e| BusError::Wait {
                topic: self.services.name,
                cause: format!("{e:?}"),
            })?;
        Ok(events)
    }

    /// The next valid message, oldest first. Invalid ones (NaN, out of range,
    /// unknown codes) are dropped, counted and logged, never returned.
    pub fn receive(&self) -> Result<Option<T>, BusError> {
        loop {
            let Some(msg) = self.receive_unchecked()? else {
                return Ok(None);
            };
            let checked = if msg.header().stamp_ns == 0 {
                // Every message sent through hint-bus is stamped: this one
                // came from elsewhere or was corrupted.
                Err(hint_msgs::InvalidMessage::Unstamped)
            } else {
                msg.validate()
            };
            match checked {
                Ok(()) => return Ok(Some(msg)),
                Err(cause) => {
                    let n = self.invalid_dropped.get() + 1;
                    self.invalid_dropped.set(n);
                    if n == 1 || n.is_multiple_of(INVALID_LOG_EVERY) {
                        warn!(topic = self.services.name, kind = T::KIND, %cause, dropped_so_far = n,
                            seq = msg.header().seq, publisher = msg.header().publisher_id,
                            "dropped an invalid message");
                    }
                }
            }
        }
    }

    /// The next message as it arrived, valid or not: for recorders and
    /// monitors that must see everything.
    pub fn receive_unchecked(&self) -> Result<Option<T>, BusError> {
        let msg = self
            .subscriber
            .receive()
            .map(|sample| sample.map(|s| *s.payload()))
            .map_err(|e| BusError::Receive {
                topic: self.services.name,
                cause: format!("{e:?}"),
            })?;
        if let Some(m) = &msg {
            self.sequence.borrow_mut().observe(m.header());
        }
        Ok(msg)
    }

    /// Messages lost so far (sequence gaps, per publisher): overwritten in a
    /// full buffer (safe overflow) or sent while this subscriber was not yet
    /// connected to that publisher. A service logs it; it never blocks anyone.
    pub fn lost(&self) -> u64 {
        self.sequence.borrow().lost
    }

    /// Drains the queue and returns the newest valid message: for consumers
    /// that only care about the current value (the radio's pose).
    pub fn latest(&self) -> Result<Option<T>, BusError> {
        let mut newest = None;
        while let Some(msg) = self.receive()? {
            newest = Some(msg);
        }
        Ok(newest)
    }

    pub fn has_samples(&self) -> Result<bool, BusError> {
        self.subscriber
            .has_samples()
            .map_err(|e| BusError::Receive {
                topic: self.services.name,
                cause: format!("{e:?}"),
            })
    }

    /// Invalid messages dropped so far.
    pub fn invalid_dropped(&self) -> u64 {
        self.invalid_dropped.get()
    }

    /// Publishers on the topic now (a dead one counts until someone cleans it up).
    pub fn publisher_count(&self) -> usize {
        self.services.pubsub.dynamic_config().number_of_publishers()
    }

    /// The topic's name, without the blimp (what tools compare with `topics::X.name`).
    pub fn topic(&self) -> &'static str {
        self.topic
    }

    /// The iceoryx2 service name, with the blimp for a per-blimp topic.
    pub fn service(&self) -> &'static str {
        self.services.name
    }

    /// Makes `waitset` wake when a publisher notifies this topic; the guard
    /// tells wake-ups apart (`attachment_id.has_event_from(&guard)`) and
    /// detaches on drop.
    pub fn attach_to<'w, 'a>(
        &'a self,
        waitset: &'w WaitSet<Ipc>,
    ) -> Result<WaitSetGuard<'w, 'a, Ipc>, BusError> {
        waitset
            .attach_notification(self)
            .map_err(|e| BusError::WaitSet {
                cause: format!("attaching {}: {e:?}", self.services.name),
            })
    }
}

/// Something a WaitSet can wake on: a subscriber of any message type, so a
/// service lists its waking inputs in one `Vec<&dyn Wakes>`.
pub trait Wakes {
    /// As [`TopicSubscriber::attach_to`].
    fn attach_to<'w, 'a>(
        &'a self,
        waitset: &'w WaitSet<Ipc>,
    ) -> Result<WaitSetGuard<'w, 'a, Ipc>, BusError>;

    /// As [`TopicSubscriber::take_events`].
    fn take_events(&self) -> Result<TopicEvents, BusError>;
}

impl<T: Message> Wakes for TopicSubscriber<T> {
    fn attach_to<'w, 'a>(
        &'a self,
        waitset: &'w WaitSet<Ipc>,
    ) -> Result<WaitSetGuard<'w, 'a, Ipc>, BusError> {
        TopicSubscriber::attach_to(self, waitset)
    }

    fn take_events(&self) -> Result<TopicEvents, BusError> {
        TopicSubscriber::take_events(self)
    }
}

impl<T: Message> std::fmt::Debug for TopicSubscriber<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TopicSubscriber")
            .field("topic", &self.services.name)
            .field("kind", &T::KIND)
            .finish()
    }
}

/// Attachable to an iceoryx2 WaitSet: the listener's file descriptor.
impl<T: Message> FileDescriptorBased for TopicSubscriber<T> {
    fn file_descriptor(&self) -> &FileDescriptor {
        self.listener.file_descriptor()
    }
}

impl<T: Message> SynchronousMultiplexing for TopicSubscriber<T> {}

/// Per-publisher sequence numbers, to count what safe overflow dropped.
#[derive(Default)]
struct SequenceTracker {
    next_expected: std::collections::HashMap<u64, u64>,
    lost: u64,
}

/// Publishers remembered per subscriber; a restarted service gets a new id,
/// so old ids are forgotten beyond this many.
const MAX_TRACKED_PUBLISHERS: usize = 64;

impl SequenceTracker {
    fn observe(&mut self, header: &hint_msgs::Header) {
        if let Some(&expected) = self.next_expected.get(&header.publisher_id) {
            if header.seq > expected {
                self.lost += header.seq - expected;
            }
        } else if self.next_expected.len() >= MAX_TRACKED_PUBLISHERS {
            self.next_expected.clear();
        }
        self.next_expected
            .insert(header.publisher_id, header.seq.saturating_add(1));
    }
}
