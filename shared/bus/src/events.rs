//! The wake-up events that ride beside every topic.
//!
//! iceoryx2 0.10's publish-subscribe has no blocking receive: a subscriber
//! learns of new samples only by polling. Its recommended pattern (the
//! `event_based_communication` example) pairs each publish-subscribe service
//! with an event service of the same name: the publisher notifies after
//! sending, the subscriber's listener wakes a blocking wait or a WaitSet.
//! That is what `hint-bus` does for every topic, so no service spins.
//!
//! The event service also reports publisher lifecycle for free: iceoryx2
//! emits a configurable event when a notifier is created, dropped, or found
//! dead by a dead-node cleanup. Only publishers own notifiers here, so these
//! read as "a publisher joined / left / died".

use iceoryx2::prelude::EventId;

/// A publisher sent a sample.
pub(crate) const SAMPLE_SENT: usize = 1;
/// A publisher (its notifier) was created.
pub(crate) const PUBLISHER_JOINED: usize = 2;
/// A publisher was dropped cleanly.
pub(crate) const PUBLISHER_LEFT: usize = 3;
/// A dead-node cleanup found a publisher's process dead.
pub(crate) const PUBLISHER_DIED: usize = 4;
/// Event ids above this are refused by the service.
pub(crate) const MAX_EVENT_ID: usize = 7;

pub(crate) fn id(value: usize) -> EventId {
    EventId::new(value)
}

/// What happened on a topic since the last look.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TopicEvents {
    /// Notifications of sent samples (several sends may merge into one).
    pub samples_sent: u64,
    pub publisher_joined: bool,
    pub publisher_left: bool,
    /// A publisher's process died (seen once someone's dead-node cleanup ran):
    /// for a watchdog, "a dead upstream node".
    pub publisher_died: bool,
    /// The wait returned because of the timeout, not an event.
    pub timed_out: bool,
    /// A signal (SIGTERM, SIGINT) cut the wait short: check `Bus::stop_requested`.
    pub interrupted: bool,
}

impl TopicEvents {
    pub(crate) fn record(&mut self, event: EventId, count: u64) {
        match event.as_value() {
            SAMPLE_SENT => self.samples_sent += count,
            PUBLISHER_JOINED => self.publisher_joined = true,
            PUBLISHER_LEFT => self.publisher_left = true,
            PUBLISHER_DIED => self.publisher_died = true,
            _ => {}
        }
    }

    pub fn is_empty(&self) -> bool {
        self.samples_sent == 0
            && !self.publisher_joined
            && !self.publisher_left
            && !self.publisher_died
    }
}
