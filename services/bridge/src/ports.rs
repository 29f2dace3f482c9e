//! One local port per forwarded stream, behind a trait so the bridge's loops
//! need not know each message type: `topics::visit_all` hands every typed
//! topic to [`open_ports`], which opens the ports the routes ask for (one
//! per blimp of a per-blimp topic).

use crate::config::Route;
use crate::counters::StreamCounters;
use crate::envelope;
use hint_bus::{Bus, BusError, TopicPublisher, TopicSubscriber, Wakes};
use hint_msgs::topics::{self, TopicVisitor};
use hint_msgs::{Message, Topic};
use tracing::warn;

/// A local subscriber whose messages go out over Zenoh. Logs name its
/// stream by the port's service (`hint/two/mocap/pose`).
pub trait LocalSource: Wakes {
    /// Takes every waiting message and hands each one's envelope to `send`,
    /// except those this bridge published itself on this stream (`own`, its
    /// inbound publisher's id): they came from Zenoh and must not go back.
    fn drain(
        &self,
        own: Option<u64>,
        origin: u64,
        counters: &StreamCounters,
        send: &mut dyn FnMut(Vec<u8>),
    );
}

/// A local publisher for what arrives over Zenoh (logs as for [`LocalSource`]).
pub trait LocalSink {
    fn publisher_id(&self) -> u64;
    /// Decodes, validates and publishes one envelope; refusals are counted and logged.
    fn publish_envelope(&self, bytes: &[u8], counters: &StreamCounters);
    /// State topics: history for subscribers that joined since.
    fn serve_late_joiners(&self);
}

impl<T: Message> LocalSource for TopicSubscriber<T> {
    fn drain(
        &self,
        own: Option<u64>,
        origin: u64,
        counters: &StreamCounters,
        send: &mut dyn FnMut(Vec<u8>),
    ) {
        // Events first, then samples (hint-bus NOTES, pitfall 2).
        let stream = self.service();
        if let Err(e) = self.take_events() {
            warn!(stream, cause = %e, "taking wake-ups failed");
        }
        loop {
            match self.receive() {
                Ok(Some(msg)) if own == Some(msg.header().publisher_id) => {
                    counters.not_echoed.bump();
                }
                Ok(Some(msg)) => send(envelope::encode(&msg, origin)),
                Ok(None) => break,
                Err(e) => {
                    warn!(stream, cause = %e, "receiving failed");
                    break;
                }
            }
        }
    }
}

impl<T: Message> LocalSink for TopicPublisher<T> {
    fn publisher_id(&self) -> u64 {
        TopicPublisher::publisher_id(self)
    }

    fn publish_envelope(&self, bytes: &[u8], counters: &StreamCounters) {
        let stream = self.service();
        let msg = match envelope::decode::<T>(bytes) {
            Ok(msg) => msg,
            Err(e) => {
                if counters.refused_envelope.bump() {
                    warn!(stream, kind = e.kind(), cause = %e,
                        from_bridge = envelope::origin(bytes).unwrap_or(0),
                        refused_so_far = counters.refused_envelope.get(),
                        "refused a message from Zenoh: not what this build reads");
                }
                return;
            }
        };
        if let Err(cause) = msg.validate() {
            if counters.refused_invalid.bump() {
                warn!(stream, kind = T::KIND, %cause,
                    refused_so_far = counters.refused_invalid.get(),
                    "refused an invalid message from Zenoh");
            }
            return;
        }
        match self.publish(msg) {
            Ok(_) => {
                counters.published.bump();
            }
            Err(e) => warn!(stream, cause = %e, "publishing locally failed"),
        }
    }

    fn serve_late_joiners(&self) {
        if let Err(e) = TopicPublisher::serve_late_joiners(self) {
            warn!(stream = self.service(), cause = %e, "serving late joiners failed");
        }
    }
}

/// Which side of the bridge a thread opens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Subscribers for the topics that go out.
    Sources,
    /// Publishers for the topics that come in.
    Sinks,
}

/// The ports one thread opened, each with the index of its route.
#[derive(Default)]
pub struct Ports {
    pub sources: Vec<(usize, Box<dyn LocalSource>)>,
    pub sinks: Vec<(usize, Box<dyn LocalSink>)>,
}

/// Opens, on `bus`, the ports of `side` for every route (stream) that needs one.
pub fn open_ports(bus: &Bus, routes: &[Route], side: Side) -> Result<Ports, BusError> {
    struct Opener<'a> {
        bus: &'a Bus,
        routes: &'a [Route],
        side: Side,
        ports: Ports,
        error: Option<BusError>,
    }
    impl TopicVisitor for Opener<'_> {
        fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
            if self.error.is_some() {
                return;
            }
            for (index, route) in self.routes.iter().enumerate() {
                if route.topic != topic.name {
                    continue;
                }
                // A lab-wide topic ignores the blimp.
                let blimp = route.blimp.as_ref().unwrap_or(self.bus.blimp());
                let opened = match self.side {
                    Side::Sources if route.direction.sends() => {
                        self.bus.subscriber_for(topic, blimp).map(|s| {
                            self.ports
                                .sources
                                .push((index, Box::new(s) as Box<dyn LocalSource>))
                        })
                    }
                    Side::Sinks if route.direction.receives() => {
                        self.bus.publisher_for(topic, blimp).map(|p| {
                            self.ports
                                .sinks
                                .push((index, Box::new(p) as Box<dyn LocalSink>))
                        })
                    }
                    _ => Ok(()),
                };
                if let Err(e) = opened {
                    self.error = Some(e);
                    return;
                }
            }
        }
    }
    let mut opener = Opener {
        bus,
        routes,
        side,
        ports: Ports::default(),
        error: None,
    };
    topics::visit_all(&mut opener);
    match opener.error {
        Some(e) => Err(e),
        None => Ok(opener.ports),
    }
}
