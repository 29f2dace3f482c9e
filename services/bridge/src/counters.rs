//! What the bridge counts, per stream (one topic, of one blimp if per blimp),
//! shared by its two threads and Zenoh's callbacks, and the summary lines
//! that report it.

use std::sync::atomic::{AtomicU64, Ordering};

/// Log the first of a kind of refusal, then every this-many, so a peer gone
/// mad cannot flood the log.
pub const LOG_EVERY: u64 = 100;

/// One counter.
#[derive(Debug, Default)]
pub struct Count(AtomicU64);

impl Count {
    /// Adds one; returns whether this one should be logged (the first, then every [`LOG_EVERY`]).
    pub fn bump(&self) -> bool {
        let n = self.0.fetch_add(1, Ordering::Relaxed) + 1;
        n == 1 || n.is_multiple_of(LOG_EVERY)
    }

    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// What happened to one stream's messages (one topic, of one blimp if per blimp).
#[derive(Debug, Default)]
pub struct StreamCounters {
    /// Local messages put on Zenoh.
    pub sent: Count,
    /// Local messages dropped because no remote peer subscribes (link down, peer gone).
    pub dropped_no_peer: Count,
    /// Zenoh refused a put (session closing).
    pub send_failed: Count,
    /// Local messages this bridge itself published (from Zenoh): never sent back.
    pub not_echoed: Count,
    /// Envelopes that arrived from Zenoh.
    pub received: Count,
    /// Envelopes refused: another format version, type, size, or garbage.
    pub refused_envelope: Count,
    /// Messages that decoded but failed `Message::validate`.
    pub refused_invalid: Count,
    /// Arrived while the local side's queue was full.
    pub dropped_queue_full: Count,
    /// Published on the local bus.
    pub published: Count,
}

impl StreamCounters {
    /// Whether a message of this stream was lost or refused.
    fn lost_any(&self) -> bool {
        [
            &self.dropped_no_peer,
            &self.send_failed,
            &self.refused_envelope,
            &self.refused_invalid,
            &self.dropped_queue_full,
        ]
        .iter()
        .any(|c| c.get() > 0)
    }
}

/// Every stream's counters, in the order of the bridge's routes.
#[derive(Debug)]
pub struct BridgeCounters {
    /// (stream name, its counters)
    streams: Vec<(String, StreamCounters)>,
}

impl BridgeCounters {
    /// One set of counters per stream, named as given (`hint/two/mocap/pose`).
    pub fn new(streams: impl IntoIterator<Item = String>) -> Self {
        Self {
            streams: streams
                .into_iter()
                .map(|s| (s, StreamCounters::default()))
                .collect(),
        }
    }

    /// The counters of stream (route) `index`.
    pub fn stream(&self, index: usize) -> &StreamCounters {
        &self.streams[index].1
    }

    /// One line with the totals, then one per stream that lost or refused
    /// anything (the rest at debug level): the losses of a link show per
    /// blimp and topic without a line per stream every time.
    pub fn log_summary(&self, peers: usize) {
        let total = |count: &dyn Fn(&StreamCounters) -> &Count| -> u64 {
            self.streams.iter().map(|(_, c)| count(c).get()).sum()
        };
        log_counts(None, peers, &total);
        for (name, c) in &self.streams {
            let one = |count: &dyn Fn(&StreamCounters) -> &Count| count(c).get();
            if c.lost_any() {
                log_counts(Some(name), peers, &one);
            } else if tracing::enabled!(tracing::Level::DEBUG) {
                tracing::debug!(stream = %name, sent = c.sent.get(), published = c.published.get(),
                    not_echoed = c.not_echoed.get(), "stream summary");
            }
        }
    }
}

/// The summary line of every stream (`stream` `None`) or of one, with each
/// count taken by `get`.
fn log_counts(
    stream: Option<&str>,
    peers: usize,
    get: &dyn Fn(&dyn Fn(&StreamCounters) -> &Count) -> u64,
) {
    tracing::info!(
        stream = stream.unwrap_or("all"),
        peers,
        sent = get(&|c| &c.sent),
        dropped_no_peer = get(&|c| &c.dropped_no_peer),
        send_failed = get(&|c| &c.send_failed),
        not_echoed = get(&|c| &c.not_echoed),
        received = get(&|c| &c.received),
        published = get(&|c| &c.published),
        refused_envelope = get(&|c| &c.refused_envelope),
        refused_invalid = get(&|c| &c.refused_invalid),
        dropped_queue_full = get(&|c| &c.dropped_queue_full),
        "{}",
        if stream.is_some() {
            "stream summary"
        } else {
            "bridge summary"
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_and_every_hundredth_are_logged() {
        let c = Count::default();
        let logged: Vec<u64> = (1..=250).filter(|_| c.bump()).collect::<Vec<_>>();
        assert_eq!(logged.len(), 3);
        assert_eq!(c.get(), 250);
    }

    #[test]
    fn each_stream_counts_its_own() {
        let c = BridgeCounters::new(["hint/one/mocap/pose".into(), "hint/two/mocap/pose".into()]);
        // The first drop of each stream is logged, not only the bridge's first.
        assert!(c.stream(0).dropped_no_peer.bump());
        assert!(c.stream(1).dropped_no_peer.bump());
        assert!(!c.stream(1).dropped_no_peer.bump());
        assert_eq!(c.stream(0).dropped_no_peer.get(), 1);
        assert_eq!(c.stream(1).dropped_no_peer.get(), 2);
        assert!(c.stream(1).lost_any());
        c.stream(0).sent.bump();
        assert_eq!(c.stream(1).sent.get(), 0);
    }
}
