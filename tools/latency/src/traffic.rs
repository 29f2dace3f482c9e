//! Per topic: how many messages, at what rate and regularity, delivered how
//! fast, and how many each publisher's sequence numbers say were lost.

use crate::histogram::{Durations, Quantiles};
use hint_msgs::Header;
use serde::Serialize;
use std::collections::BTreeMap;

/// One publisher's sequence, as seen here.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct PublisherCount {
    pub received: u64,
    /// Sequence gaps: sent but never received here (overwritten in a full
    /// buffer, or sent before this process connected to it).
    pub lost: u64,
    /// Times the sequence went back (the publisher's seq restarted).
    pub restarts: u64,
    #[serde(skip)]
    next_seq: u64,
    #[serde(skip)]
    last_stamp_ns: u64,
}

/// Publishers remembered per topic: a restarted service gets a new id, so
/// after many restarts the oldest ids are dropped from the live view.
const MAX_PUBLISHERS: usize = 64;

/// Everything about one topic's traffic.
#[derive(Debug, Default)]
pub struct TopicTraffic {
    pub received: u64,
    first_received_ns: u64,
    last_received_ns: u64,
    /// Publish-stamp intervals, per publisher: the topic's rhythm as sent.
    intervals: Durations,
    /// Publish → receipt here: the bus's part, as a waiting subscriber sees it.
    delivery: Durations,
    publishers: BTreeMap<u64, PublisherCount>,
    /// Received since the last [`Self::take_window`].
    window: u64,
}

/// What a table row shows of a topic.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicSummary {
    pub received: u64,
    /// Messages per second over the whole run (first to last receipt).
    pub rate_hz: f64,
    pub interval_mean_ms: Option<f64>,
    /// Standard deviation of the publish intervals.
    pub jitter_ms: Option<f64>,
    pub interval_max_ms: Option<f64>,
    pub delivery: Option<Quantiles>,
    pub lost: u64,
    pub publishers: usize,
}

impl TopicTraffic {
    pub fn observe(&mut self, header: &Header, received_ns: u64) {
        self.received += 1;
        self.window += 1;
        if self.first_received_ns == 0 {
            self.first_received_ns = received_ns;
        }
        self.last_received_ns = received_ns;
        if let Some(ns) = crate::hops::delivery_ns(header, received_ns) {
            self.delivery.record(ns);
        }
        if !self.publishers.contains_key(&header.publisher_id)
            && self.publishers.len() >= MAX_PUBLISHERS
        {
            if let Some(&oldest) = self.publishers.keys().next() {
                self.publishers.remove(&oldest);
            }
        }
        let p = self.publishers.entry(header.publisher_id).or_default();
        if p.received > 0 {
            if header.seq >= p.next_seq {
                p.lost += header.seq - p.next_seq;
            } else {
                p.restarts += 1;
            }
            if header.stamp_ns > p.last_stamp_ns {
                self.intervals.record(header.stamp_ns - p.last_stamp_ns);
            }
        }
        p.received += 1;
        p.next_seq = header.seq.saturating_add(1);
        p.last_stamp_ns = header.stamp_ns;
    }

    /// Messages since the last call: the live table's rate over its second.
    pub fn take_window(&mut self) -> u64 {
        std::mem::take(&mut self.window)
    }

    pub fn lost(&self) -> u64 {
        self.publishers.values().map(|p| p.lost).sum()
    }

    pub fn publishers(&self) -> impl Iterator<Item = (u64, &PublisherCount)> {
        self.publishers.iter().map(|(id, p)| (*id, p))
    }

    /// Messages per second between the first and the last receipt.
    pub fn rate_hz(&self) -> f64 {
        let span = self.last_received_ns.saturating_sub(self.first_received_ns);
        if self.received < 2 || span == 0 {
            return 0.0;
        }
        (self.received - 1) as f64 / (span as f64 * 1e-9)
    }

    pub fn summary(&self) -> TopicSummary {
        let ms = |ns: f64| ns / 1e6;
        let has = !self.intervals.is_empty();
        TopicSummary {
            received: self.received,
            rate_hz: self.rate_hz(),
            interval_mean_ms: has.then(|| ms(self.intervals.mean_ns())),
            jitter_ms: has.then(|| ms(self.intervals.stdev_ns())),
            interval_max_ms: self.intervals.quantiles().map(|q| q.max_us / 1e3),
            delivery: self.delivery.quantiles(),
            lost: self.lost(),
            publishers: self.publishers.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(publisher_id: u64, seq: u64, stamp_ns: u64) -> Header {
        Header {
            seq,
            stamp_ns,
            source_stamp_ns: 0,
            publisher_id,
        }
    }

    #[test]
    fn gaps_are_counted_per_publisher_and_a_second_publisher_is_not_a_gap() {
        let mut t = TopicTraffic::default();
        for (i, seq) in [0u64, 1, 2, 5, 6].into_iter().enumerate() {
            t.observe(
                &header(1, seq, 1_000 + i as u64 * 10),
                2_000 + i as u64 * 10,
            );
        }
        // Another publisher joining at seq 40 (connected late): not a gap of its own.
        t.observe(&header(2, 40, 1_100), 2_100);
        t.observe(&header(2, 42, 1_120), 2_120);
        let lost: Vec<u64> = t.publishers().map(|(_, p)| p.lost).collect();
        assert_eq!(lost, [2, 1]);
        assert_eq!(t.lost(), 3);
        assert_eq!(t.received, 7);
    }

    #[test]
    fn a_restarted_sequence_counts_as_a_restart_not_a_loss() {
        let mut t = TopicTraffic::default();
        t.observe(&header(1, 10, 100), 200);
        t.observe(&header(1, 0, 300), 400);
        t.observe(&header(1, 1, 500), 600);
        let (_, p) = t.publishers().next().unwrap();
        assert_eq!((p.lost, p.restarts, p.received), (0, 1, 3));
    }

    #[test]
    fn rate_and_jitter_of_a_steady_hundred_hertz_topic() {
        let mut t = TopicTraffic::default();
        let period = 10_000_000;
        for i in 0..101u64 {
            // ±0.5 ms around the period, alternating.
            let wobble = if i % 2 == 0 { 0 } else { 500_000 };
            let stamp = 1_000_000_000 + i * period + wobble;
            t.observe(&header(9, i, stamp), stamp + 50_000);
        }
        let s = t.summary();
        assert!((s.rate_hz - 100.0).abs() < 1.0, "{s:?}");
        assert!((s.interval_mean_ms.unwrap() - 10.0).abs() < 0.05, "{s:?}");
        assert!((s.jitter_ms.unwrap() - 0.5).abs() < 0.05, "{s:?}");
        assert!((s.delivery.unwrap().p50_us - 50.0).abs() < 0.5, "{s:?}");
        assert_eq!(t.take_window(), 101);
        assert_eq!(t.take_window(), 0);
    }
}
