//! The outbound side (local → Zenoh) as a `hint-service` service: the
//! runtime owns the WaitSet, the stop on SIGTERM and `maintain`; this module
//! says what a wake-up and the housekeeping tick do. Where the messages go
//! is an [`Outlet`] (Zenoh's keys in the bridge, a recorder in the tests),
//! so the loop is tested in-process on a mock clock.

use crate::counters::{BridgeCounters, StreamCounters};
use crate::ports::Ports;
use crate::routes::Route;
use anyhow::bail;
use hint_bus::Wakes;
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use tracing::{info, warn};

/// How often the loops look after housekeeping (stop, dead nodes, late
/// joiners, peers): the bound on how late a state topic's history reaches a
/// local late joiner.
pub const TICK: Duration = Duration::from_millis(50);

/// How often the set of Zenoh peers is looked at (a change is logged).
const PEER_CHECK: Duration = Duration::from_secs(1);

/// Where the wrapped local messages go.
pub trait Outlet {
    /// Put `bytes` (an envelope) on route `index`'s key, counting it in `counters`.
    fn put(&self, index: usize, stream: &str, bytes: Vec<u8>, counters: &StreamCounters);
    /// The remote peers connected now.
    fn peers(&self) -> BTreeSet<String>;
}

/// The outbound thread's local subscribers, one per stream that goes out.
pub struct Sources(pub Ports);

impl hint_service::Ports for Sources {
    fn wakers(&self) -> Vec<&dyn Wakes> {
        let sources = self.0.sources.iter();
        sources
            .map(|(_, source)| source.as_ref() as &dyn Wakes)
            .collect()
    }
}

/// What the outbound loop knows: the routes, this bridge's own inbound
/// publishers (never echoed), the shared counters and stop flag.
pub struct Outbound<'a, O: Outlet> {
    pub routes: &'a [Route],
    outlet: O,
    /// Per stream, this bridge's own inbound publisher on it.
    own: &'a [Option<u64>],
    /// This bridge's id in the envelopes.
    origin: u64,
    counters: &'a BridgeCounters,
    /// Set by the inbound thread when it ends.
    inbound_ended: &'a AtomicBool,
    summary_every: Duration,
    next_tick_ns: u64,
    next_peer_check_ns: u64,
    next_summary_ns: u64,
    peers: BTreeSet<String>,
}

impl<'a, O: Outlet> Outbound<'a, O> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        routes: &'a [Route],
        outlet: O,
        own: &'a [Option<u64>],
        origin: u64,
        counters: &'a BridgeCounters,
        inbound_ended: &'a AtomicBool,
        summary_every: Duration,
        now_ns: u64,
    ) -> Self {
        for r in routes {
            info!(stream = %r.stream, key = %r.key, direction = ?r.direction, "hint-bridge: forwarding");
        }
        Self {
            routes,
            outlet,
            own,
            origin,
            counters,
            inbound_ended,
            summary_every,
            next_tick_ns: now_ns,
            next_peer_check_ns: now_ns,
            next_summary_ns: now_ns + nanos(summary_every),
            peers: BTreeSet::new(),
        }
    }

    /// The peers seen at the last check.
    pub fn peer_count(&self) -> usize {
        self.peers.len()
    }
}

impl<O: Outlet> hint_service::Service for Outbound<'_, O> {
    type Ports = Sources;

    fn deadline_ns(&self) -> u64 {
        self.next_tick_ns
    }

    fn on_wake(&mut self, ports: &Sources, _now_ns: u64) -> anyhow::Result<()> {
        for (index, source) in &ports.0.sources {
            let (counts, stream) = (self.counters.stream(*index), &self.routes[*index].stream);
            let outlet = &self.outlet;
            source.drain(self.own[*index], self.origin, counts, &mut |bytes| {
                outlet.put(*index, stream, bytes, counts)
            });
        }
        Ok(())
    }

    fn on_tick(&mut self, _ports: &Sources, now_ns: u64) -> anyhow::Result<()> {
        self.next_tick_ns = now_ns + nanos(TICK);
        if self.inbound_ended.load(Ordering::Relaxed) {
            bail!("the inbound side ended");
        }
        if now_ns >= self.next_peer_check_ns {
            self.next_peer_check_ns = now_ns + nanos(PEER_CHECK);
            log_peer_changes(&mut self.peers, self.outlet.peers());
        }
        if now_ns >= self.next_summary_ns {
            self.next_summary_ns = now_ns + nanos(self.summary_every);
            self.counters.log_summary(self.peers.len());
        }
        Ok(())
    }
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

fn log_peer_changes(known: &mut BTreeSet<String>, now: BTreeSet<String>) {
    for joined in now.difference(known) {
        info!(peer = %joined, "peer connected");
    }
    for left in known.difference(&now) {
        warn!(peer = %left, "peer lost");
    }
    *known = now;
}

#[cfg(test)]
mod tests;
