//! A topic: its name, its message type and its QoS, defined together once.

use crate::Message;
use core::marker::PhantomData;

/// The QoS of one topic's iceoryx2 service.
///
/// In iceoryx2 whoever creates a service first fixes these numbers, and a
/// later opener that asks for more (a bigger buffer, more subscribers) fails
/// to open it. So each topic's QoS is a constant here and `hint-bus` opens
/// every topic with exactly it; no service chooses its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicQos {
    /// Samples a late-joining subscriber gets on connecting (kept by the
    /// publisher, delivered when the publisher next updates its connections).
    pub history: usize,
    /// Samples queued per subscriber before the oldest is overwritten.
    pub subscriber_buffer: usize,
    /// Samples a subscriber may hold at once (received but not yet dropped).
    pub subscriber_max_borrowed: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// Processes (iceoryx2 nodes) that may have the service open at once,
    /// counting tools and `iox2` taps.
    pub max_nodes: usize,
}

impl TopicQos {
    /// Always on: with safe overflow a full subscriber buffer loses its
    /// oldest sample; without it a publisher waits (or fails) on the slowest
    /// subscriber, and one SIGKILLed subscriber that never reads again stalls
    /// the whole topic.
    pub const SAFE_OVERFLOW: bool = true;

    /// The companion event service (wake-ups) has one notifier per publisher
    /// and one listener per subscriber, so its limits follow from these.
    pub const fn event_max_notifiers(&self) -> usize {
        self.max_publishers
    }

    pub const fn event_max_listeners(&self) -> usize {
        self.max_subscribers
    }
}

/// Whether a topic exists once per lab or once per blimp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// One stream for the whole lab: what people say, the e-stop, the cue
    /// router's attention. Its service name is the topic's name.
    Lab,
    /// One stream per blimp: its poses, pushes, estimate, setpoints. The
    /// service name puts the blimp id after `hint/`: `hint/two/mocap/pose`.
    Blimp,
}

/// A topic carrying messages of type `T`. Typed, so a service cannot open
/// `hint/filter/estimate` as anything but an [`Estimate`](crate::Estimate).
pub struct Topic<T: Message> {
    /// `hint/<service>/<stream>`; for a [`Scope::Blimp`] topic the blimp id
    /// is inserted after `hint/` (see [`Topic::service_name`]).
    pub name: &'static str,
    pub scope: Scope,
    pub qos: TopicQos,
    _message: PhantomData<fn() -> T>,
}

impl<T: Message> Topic<T> {
    /// A lab-wide topic.
    pub const fn new(name: &'static str, qos: TopicQos) -> Self {
        Self {
            name,
            scope: Scope::Lab,
            qos,
            _message: PhantomData,
        }
    }

    /// A topic of which every blimp has its own.
    pub const fn per_blimp(name: &'static str, qos: TopicQos) -> Self {
        Self {
            name,
            scope: Scope::Blimp,
            qos,
            _message: PhantomData,
        }
    }

    /// The iceoryx2 service name of this topic for `blimp` (ignored for a
    /// lab-wide topic): `hint/mocap/pose` → `hint/two/mocap/pose`.
    pub fn service_name(&self, blimp: &crate::BlimpId) -> String {
        match self.scope {
            Scope::Lab => self.name.to_string(),
            Scope::Blimp => match self.name.strip_prefix("hint/") {
                Some(rest) => format!("hint/{blimp}/{rest}"),
                None => format!("hint/{blimp}/{}", self.name),
            },
        }
    }
}

impl<T: Message> Clone for Topic<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T: Message> Copy for Topic<T> {}

impl<T: Message> core::fmt::Debug for Topic<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Topic")
            .field("name", &self.name)
            .field("scope", &self.scope)
            .field("message", &T::KIND)
            .field("qos", &self.qos)
            .finish()
    }
}
