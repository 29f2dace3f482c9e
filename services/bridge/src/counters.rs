//! What the bridge counts, shared by its two threads and Zenoh's callbacks,
//! and the summary line that reports it.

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

#[derive(Debug, Default)]
pub struct BridgeCounters {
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

impl BridgeCounters {
    pub fn log_summary(&self, peers: usize) {
        tracing::info!(
            peers,
            sent = self.sent.get(),
            dropped_no_peer = self.dropped_no_peer.get(),
            send_failed = self.send_failed.get(),
            not_echoed = self.not_echoed.get(),
            received = self.received.get(),
            published = self.published.get(),
            refused_envelope = self.refused_envelope.get(),
            refused_invalid = self.refused_invalid.get(),
            dropped_queue_full = self.dropped_queue_full.get(),
            "bridge summary"
        );
    }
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
}
