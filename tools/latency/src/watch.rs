//! What hint-latency keeps of a run: every hop's histogram and every topic's
//! traffic, fed one observed message at a time.

use crate::hops::{Hop, HopLatencies};
use crate::traffic::TopicTraffic;
use hint_msgs::{topics, DirectionalHint, Estimate, Header, Pose, PushIncrement, Setpoint};
use hint_observe::Observed;
use std::any::Any;

/// One message as a tool receives it: the tap's [`Observed`], or built by a test.
#[derive(Clone, Copy)]
pub struct Seen<'a> {
    pub topic: &'static str,
    pub header: &'a Header,
    pub received_ns: u64,
    /// Whether it passed `validate()`.
    pub valid: bool,
    pub message: &'a dyn Any,
}

impl<'a> From<&'a Observed> for Seen<'a> {
    fn from(o: &'a Observed) -> Self {
        Self {
            topic: o.topic,
            header: o.header(),
            received_ns: o.received_ns,
            valid: o.valid,
            message: o.message.as_any(),
        }
    }
}

impl<'a> Seen<'a> {
    /// A valid message of any HINT type, received at `received_ns`.
    pub fn message<T: hint_msgs::Message>(
        topic: &'static str,
        received_ns: u64,
        msg: &'a T,
    ) -> Self {
        Self {
            topic,
            header: msg.header(),
            received_ns,
            valid: true,
            message: msg,
        }
    }
}

#[derive(Debug, Default)]
pub struct LabWatch {
    pub hops: HopLatencies,
    /// In `topics::ALL_NAMES` order, each topic once it has been seen.
    topics: Vec<(&'static str, TopicTraffic)>,
    pub invalid: u64,
}

impl LabWatch {
    /// A watch that lists every topic, seen or not (so a silent topic shows as 0 Hz).
    pub fn with_topics(names: impl IntoIterator<Item = &'static str>) -> Self {
        Self {
            topics: names
                .into_iter()
                .map(|n| (n, TopicTraffic::default()))
                .collect(),
            ..Self::default()
        }
    }

    pub fn observe(&mut self, seen: Seen<'_>) {
        let Seen {
            topic,
            header,
            received_ns,
            valid,
            message,
        } = seen;
        self.traffic_mut(topic).observe(header, received_ns);
        if !valid {
            // Bad input is counted, never timed: its stamps may be anything.
            self.invalid += 1;
            return;
        }
        if let Some(p) = message.downcast_ref::<Pose>() {
            self.hops.pose(p);
        } else if let Some(m) = message.downcast_ref::<PushIncrement>() {
            self.hops.increment(m);
        } else if let Some(e) = message.downcast_ref::<Estimate>() {
            self.hops.estimate(e);
        } else if let Some(s) = message.downcast_ref::<Setpoint>() {
            self.hops.setpoint(s);
        } else if let Some(h) = message.downcast_ref::<DirectionalHint>() {
            // One type on two topics: as said, and as given to a blimp.
            if topic == topics::DIRECTIONAL_HINT.name {
                self.hops.cue(h);
            } else if topic == topics::ROUTED_HINT.name {
                self.hops.routed(h);
            }
        }
    }

    fn traffic_mut(&mut self, topic: &'static str) -> &mut TopicTraffic {
        let i = match self.topics.iter().position(|(n, _)| *n == topic) {
            Some(i) => i,
            None => {
                self.topics.push((topic, TopicTraffic::default()));
                self.topics.len() - 1
            }
        };
        &mut self.topics[i].1
    }

    pub fn topics(&self) -> impl Iterator<Item = (&'static str, &TopicTraffic)> {
        self.topics.iter().map(|(n, t)| (*n, t))
    }

    pub fn topics_mut(&mut self) -> impl Iterator<Item = (&'static str, &mut TopicTraffic)> {
        self.topics.iter_mut().map(|(n, t)| (*n, t))
    }

    pub fn traffic(&self, topic: &str) -> Option<&TopicTraffic> {
        self.topics
            .iter()
            .find(|(n, _)| *n == topic)
            .map(|(_, t)| t)
    }

    pub fn hop(&self, hop: Hop) -> Option<crate::histogram::Quantiles> {
        self.hops.quantiles(hop)
    }
}
