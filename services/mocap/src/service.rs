//! The client as a service: datagrams from Motive and a 5 ms timer in, the
//! session's requests out to Motive and its poses onto the bus. Its input
//! is UDP, not the bus, so it keeps its own loop ([`run`]: block on the
//! sockets' channel until a datagram or the next tick), but its handlers are
//! a `hint_service::Service` given the time, so the tests drive it on a mock
//! clock through a [`Wire`] of their own.

use crate::config::{MocapConfig, StreamMode};
use crate::natnet;
use crate::session::{Datagram, Session, Step};
use crate::sockets::NatNetSockets;
use crate::throttle::LogThrottle;
use hint_bus::{Bus, TopicPublisher};
use hint_msgs::{topics, Pose};
use hint_service::{Clock, Service, ServiceConfig};
use std::net::SocketAddr;
use std::time::{Duration, Instant};
use tracing::{info, warn};

impl ServiceConfig for MocapConfig {
    fn validate(&self) -> anyhow::Result<()> {
        Ok(MocapConfig::validate(self)?)
    }
}

/// Timers run at least this often; a datagram wakes the loop at once.
pub const TICK_NS: u64 = 5_000_000;

/// Where datagrams come from and go to: the NatNet sockets, or a test's.
pub trait Wire {
    /// Block until a datagram waits or `timeout` passes. An error: the
    /// readers stopped.
    fn wait(&self, timeout: Duration) -> anyhow::Result<()>;
    /// The next datagram waiting, if any (never blocks).
    fn next(&self) -> anyhow::Result<Option<Datagram>>;
    fn send(&self, bytes: &[u8], to: SocketAddr) -> std::io::Result<usize>;
}

impl Wire for NatNetSockets {
    fn wait(&self, timeout: Duration) -> anyhow::Result<()> {
        self.wait_for_datagram(timeout)
    }

    fn next(&self) -> anyhow::Result<Option<Datagram>> {
        self.next_datagram()
    }

    fn send(&self, bytes: &[u8], to: SocketAddr) -> std::io::Result<usize> {
        NatNetSockets::send(self, bytes, to)
    }
}

/// The client's ports: the wire to Motive.
pub struct NatNet(pub Box<dyn Wire>);

/// Nothing on the bus wakes the client ([`run`] waits on the wire).
impl hint_service::Ports for NatNet {}

/// The session, with a pose publisher per tracked body.
pub struct Mocap {
    session: Session,
    /// One per body, on its blimp's topic, in the session's body order.
    poses: Vec<TopicPublisher<Pose>>,
    /// The tracker publishes only poses the contract allows; a publish the
    /// bus still refuses (a full or broken port) loses that pose, not the
    /// service: counted, logged at most once a second.
    refused_publishes: LogThrottle,
    /// Unicast: who to say goodbye to on SIGTERM.
    unicast_server: Option<SocketAddr>,
    next_tick_ns: u64,
    /// The session keeps `Instant`s: `now_ns` is turned into one from here.
    epoch: (Instant, u64),
}

impl Mocap {
    /// The session of `cfg` on `bus` (a top-level body is for the bus's
    /// blimp), started at `now_ns`, its first tick at once.
    pub fn open(bus: &Bus, cfg: MocapConfig, now_ns: u64) -> anyhow::Result<Self> {
        let epoch = (Instant::now(), now_ns);
        let unicast_server = match (cfg.mode, cfg.server_address) {
            (StreamMode::Unicast, Some(ip)) => Some(SocketAddr::from((ip, cfg.command_port))),
            _ => None,
        };
        let session = Session::new(cfg, bus.blimp(), epoch.0)?;
        let mut poses = Vec::new();
        for b in session.bodies() {
            info!(blimp = %b.blimp, body = %b.selector, topic = topics::POSE.service_name(&b.blimp),
                "hint-mocap: publishing");
            poses.push(bus.publisher_for(&topics::POSE, &b.blimp)?);
        }
        Ok(Self {
            session,
            poses,
            refused_publishes: LogThrottle::new(Duration::from_secs(1)),
            unicast_server,
            next_tick_ns: now_ns,
            epoch,
        })
    }

    pub fn session(&self) -> &Session {
        &self.session
    }

    fn instant(&self, now_ns: u64) -> Instant {
        self.epoch.0 + Duration::from_nanos(now_ns.saturating_sub(self.epoch.1))
    }

    /// Send what the session asks, publish its poses.
    fn apply(&mut self, wire: &NatNet, step: Step, now_ns: u64) {
        for (bytes, to) in &step.send {
            if let Err(e) = wire.0.send(bytes, *to) {
                tracing::debug!(%to, error = %e, "NatNet send failed");
            }
        }
        for p in step.poses {
            if let Err(e) = self.poses[p.body].publish(p.pose) {
                if let Some(n) = self.refused_publishes.note(now_ns) {
                    warn!(blimp = %self.session.bodies()[p.body].blimp, error = %e, refused = n,
                        refused_total = self.refused_publishes.total, "the bus refused a pose: dropped");
                }
            }
        }
    }
}

impl Service for Mocap {
    type Ports = NatNet;

    /// The session's timers (retries, keep-alives, lost poses).
    fn deadline_ns(&self) -> u64 {
        self.next_tick_ns
    }

    /// Every waiting datagram, in arrival order.
    fn on_wake(&mut self, wire: &NatNet, now_ns: u64) -> anyhow::Result<()> {
        while let Some(d) = wire.0.next()? {
            let step = self.session.on_datagram(&d, self.instant(now_ns));
            self.apply(wire, step, now_ns);
        }
        Ok(())
    }

    fn on_tick(&mut self, wire: &NatNet, now_ns: u64) -> anyhow::Result<()> {
        self.next_tick_ns = now_ns + TICK_NS;
        let step = self.session.on_tick(self.instant(now_ns), now_ns);
        self.apply(wire, step, now_ns);
        Ok(())
    }

    /// The counts of each body, and in unicast a goodbye to Motive.
    fn on_stop(&mut self, wire: &NatNet) -> anyhow::Result<()> {
        for b in self.session.bodies() {
            let s = &b.tracker.stats;
            info!(
                blimp = %b.blimp,
                frames = s.frames,
                dropped = s.dropped,
                lost = s.lost,
                refused = s.refused,
                renumbered = s.renumbered,
                malformed = self.session.counters.malformed,
                refused_publishes = self.refused_publishes.total,
                "hint-mocap: stopping"
            );
        }
        if let Some(server) = self.unicast_server {
            let _ = wire.0.send(&natnet::request::disconnect(), server);
        }
        Ok(())
    }
}

/// Run until SIGTERM or SIGINT: wait on the wire until a datagram arrives
/// or the next tick, take a turn, clean up after dead nodes; then `on_stop`.
pub fn run(bus: &Bus, mocap: &mut Mocap, wire: &NatNet, clock: &dyn Clock) -> anyhow::Result<()> {
    while !bus.stop_requested() {
        let wait = mocap.deadline_ns().saturating_sub(clock.now_ns());
        wire.0.wait(Duration::from_nanos(wait))?;
        hint_service::turn(mocap, wire, clock.now_ns())?;
        bus.maintain();
    }
    mocap.on_stop(wire)
}

#[cfg(test)]
mod tests;
