//! The running bridge: one Zenoh session, two threads, each with its own
//! iceoryx2 node (iceoryx2's ports belong to the thread that made them).
//!
//! - **Inbound** (Zenoh → local): Zenoh's callbacks put each envelope in a
//!   bounded queue (full: dropped and counted, never waited on); the inbound
//!   thread decodes, validates and publishes it locally.
//! - **Outbound** (local → Zenoh, this thread): `outbound::Outbound` on the
//!   `hint-service` runtime, woken by the local subscribers; every message is wrapped and put on Zenoh, unless this
//!   bridge published it on that stream (it came from Zenoh: no echo), or
//!   no remote peer subscribes its key (link down: dropped and counted).
//!
//! Everything is per stream (a route: one topic, of one blimp if per
//! blimp): its local port, its Zenoh key, its own-publisher id for the
//! no-echo rule, its counters. Puts use
//!   congestion control `Drop`, so a stalled link never stalls the bridge,
//!   and local publishers never wait on the bridge (safe overflow).
//!
//! Zenoh reconnects by itself: `connect` endpoints are retried forever and
//! scouting finds peers again.

use crate::config::Route;
use crate::counters::{BridgeCounters, StreamCounters};
use crate::outbound::{Outbound, Outlet, Sources, TICK};
use crate::ports::{open_ports, Side};
use anyhow::{anyhow, Context, Result};
use hint_bus::{Bus, BusConfig};
use hint_service::{Clock, SystemClock};
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tracing::{info, warn};
use zenoh::matching::MatchingListener;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Locality;
use zenoh::Wait;

pub struct BridgeOptions {
    pub routes: Vec<Route>,
    pub zenoh: zenoh::Config,
    pub domain: Option<String>,
    pub inbound_queue: usize,
    pub summary_every: Duration,
}

/// An envelope from Zenoh and the index of its route (stream).
type Arrival = (usize, Vec<u8>);

/// One key this bridge puts on, and whether a remote peer subscribes it.
struct KeyOut {
    publisher: Publisher<'static>,
    peer_listening: Arc<AtomicBool>,
    _matching: MatchingListener<()>,
}

/// Runs until SIGTERM/SIGINT (or a thread fails).
pub fn run(opts: BridgeOptions) -> Result<()> {
    let BridgeOptions {
        routes,
        zenoh,
        domain,
        inbound_queue,
        summary_every,
    } = opts;
    let session = zenoh::open(zenoh)
        .wait()
        .map_err(|e| anyhow!("{e}"))
        .context("opening the Zenoh session")?;
    let origin = origin_id(&session.zid().to_string());
    info!(zid = %session.zid(), origin, "hint-bridge: Zenoh session open");
    let counters = Arc::new(BridgeCounters::new(routes.iter().map(|r| r.stream.clone())));
    let stop = Arc::new(AtomicBool::new(false));

    let (queue, arrivals) = sync_channel::<Arrival>(inbound_queue);
    let mut zenoh_subscribers: Vec<Subscriber<()>> = Vec::new();
    for (index, route) in routes.iter().enumerate() {
        if !route.direction.receives() {
            continue;
        }
        let (queue, counters) = (queue.clone(), counters.clone());
        let stream = route.stream.clone();
        let subscriber = session
            .declare_subscriber(route.key.clone())
            // Our own puts are delivered to our own session too: never take them.
            .allowed_origin(Locality::Remote)
            .callback(move |sample| {
                let counts = counters.stream(index);
                counts.received.bump();
                let bytes = sample.payload().to_bytes().into_owned();
                if queue.try_send((index, bytes)).is_err() && counts.dropped_queue_full.bump() {
                    warn!(
                        stream = %stream,
                        dropped_so_far = counts.dropped_queue_full.get(),
                        "local side behind: dropped a message from Zenoh"
                    );
                }
            })
            .wait()
            .map_err(|e| anyhow!("{e}"))
            .with_context(|| format!("subscribing to {}", route.key))?;
        zenoh_subscribers.push(subscriber);
    }
    drop(queue);

    // The inbound thread opens its publishers first: their ids (one per
    // stream that comes in) are what the outbound side must never send back.
    let (ids_tx, ids_rx) = sync_channel::<Result<Vec<Option<u64>>>>(1);
    let inbound = {
        let (routes, domain) = (routes.clone(), domain.clone());
        let (counters, stop) = (counters.clone(), stop.clone());
        std::thread::Builder::new()
            .name("inbound".into())
            .spawn(move || {
                let result = inbound_loop(&routes, domain, arrivals, &counters, &stop, &ids_tx);
                stop.store(true, Ordering::Relaxed);
                if let Err(e) = &result {
                    let _ = ids_tx.try_send(Err(anyhow!("{e:#}")));
                }
                result
            })
            .context("starting the inbound thread")?
    };
    let own = ids_rx
        .recv()
        .context("the inbound thread ended before opening its ports")??;

    let mut keys: Vec<Option<KeyOut>> = Vec::new();
    for route in &routes {
        keys.push(if route.direction.sends() {
            Some(declare_key(&session, route)?)
        } else {
            None
        });
    }
    let outlet = ZenohOutlet {
        session: &session,
        keys: &keys,
    };
    let outbound = Outbound::new(
        &routes,
        outlet,
        &own,
        origin,
        &counters,
        &stop,
        summary_every,
        SystemClock.now_ns(),
    );
    let outcome = run_outbound(outbound, domain.as_deref());
    stop.store(true, Ordering::Relaxed);
    let inbound_outcome = inbound
        .join()
        .map_err(|_| anyhow!("the inbound thread panicked"))?;
    counters.log_summary(peers(&session).len());
    drop(zenoh_subscribers);
    let _ = session.close().wait();
    info!("hint-bridge: stopped");
    // The inbound side's error first: it is why the outbound side stopped.
    inbound_outcome.and(outcome)
}

fn declare_key(session: &zenoh::Session, route: &Route) -> Result<KeyOut> {
    let publisher = session
        .declare_publisher(route.key.clone())
        .congestion_control(CongestionControl::Drop)
        .allowed_destination(Locality::Remote)
        .wait()
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("declaring a publisher on {}", route.key))?;
    let peer_listening = Arc::new(AtomicBool::new(false));
    let flag = peer_listening.clone();
    let (key, stream) = (route.key.clone(), route.stream.clone());
    let matching = publisher
        .matching_listener()
        .callback(move |status| {
            let now = status.matching();
            if flag.swap(now, Ordering::Relaxed) != now {
                info!(stream = %stream, key = %key, peer_listening = now, "remote subscribers changed");
            }
        })
        .wait()
        .map_err(|e| anyhow!("{e}"))
        .with_context(|| format!("watching subscribers of {}", route.key))?;
    Ok(KeyOut {
        publisher,
        peer_listening,
        _matching: matching,
    })
}

/// The Zenoh side of the outbound loop: one key per stream that goes out.
struct ZenohOutlet<'a> {
    session: &'a zenoh::Session,
    keys: &'a [Option<KeyOut>],
}

impl Outlet for ZenohOutlet<'_> {
    fn put(&self, index: usize, stream: &str, bytes: Vec<u8>, counters: &StreamCounters) {
        let key = self.keys[index].as_ref().expect("a source has a key");
        send(key, stream, bytes, counters);
    }

    fn peers(&self) -> BTreeSet<String> {
        peers(self.session)
    }
}

/// The outbound side on the runtime, on a node of its own (this thread's).
fn run_outbound(outbound: Outbound<'_, ZenohOutlet<'_>>, domain: Option<&str>) -> Result<()> {
    let bus = Bus::open(&BusConfig::new("hint-bridge-out", domain))
        .context("opening the bus (outbound)")?;
    let ports = Sources(open_ports(&bus, outbound.routes, Side::Sources)?);
    let mut outbound = outbound;
    hint_service::serve(&bus, &ports, &mut outbound, &SystemClock)
}

fn send(key: &KeyOut, stream: &str, bytes: Vec<u8>, counters: &StreamCounters) {
    if !key.peer_listening.load(Ordering::Relaxed) {
        if counters.dropped_no_peer.bump() {
            info!(
                stream,
                dropped_so_far = counters.dropped_no_peer.get(),
                "no remote subscriber: dropping (link down, or no peer wants it)"
            );
        }
        return;
    }
    match key.publisher.put(bytes).wait() {
        Ok(()) => {
            counters.sent.bump();
        }
        Err(e) => {
            if counters.send_failed.bump() {
                warn!(stream, cause = %e, "Zenoh refused a put");
            }
        }
    }
}

fn inbound_loop(
    routes: &[Route],
    domain: Option<String>,
    arrivals: Receiver<Arrival>,
    counters: &BridgeCounters,
    stop: &AtomicBool,
    ids: &std::sync::mpsc::SyncSender<Result<Vec<Option<u64>>>>,
) -> Result<()> {
    let bus = Bus::open(&BusConfig::new("hint-bridge-in", domain.as_deref()))
        .context("opening the bus (inbound)")?;
    let ports = open_ports(&bus, routes, Side::Sinks)?;
    let mut sinks: Vec<Option<&dyn crate::ports::LocalSink>> = vec![None; routes.len()];
    for (index, sink) in &ports.sinks {
        sinks[*index] = Some(sink.as_ref());
    }
    let _ = ids.send(Ok(sinks
        .iter()
        .map(|s| s.map(|s| s.publisher_id()))
        .collect()));
    let mut last_housekeeping = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        match arrivals.recv_timeout(TICK) {
            Ok((index, bytes)) => {
                if let Some(sink) = sinks[index] {
                    sink.publish_envelope(&bytes, counters.stream(index));
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            // No topic comes in on this host: nothing will ever arrive,
            // but the thread still owns the housekeeping below.
            Err(RecvTimeoutError::Disconnected) => std::thread::sleep(TICK),
        }
        if last_housekeeping.elapsed() >= TICK {
            last_housekeeping = Instant::now();
            if bus.stop_requested() {
                break;
            }
            for (_, sink) in &ports.sinks {
                sink.serve_late_joiners();
            }
            bus.maintain();
        }
    }
    Ok(())
}

fn peers(session: &zenoh::Session) -> BTreeSet<String> {
    session
        .info()
        .peers_zid()
        .wait()
        .map(|z| z.to_string())
        .collect()
}

/// A 64-bit id of this bridge for envelopes, from its Zenoh id (unique per
/// session, so a restarted bridge has a new one).
fn origin_id(zid: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    zid.hash(&mut h);
    h.finish()
}
