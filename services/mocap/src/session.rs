//! One NatNet client session: the handshake (discovery, connect, server
//! info, model definitions), keep-alives, and frames in, poses out, one
//! stream per tracked body (each for its own blimp). Sans
//! sockets: datagrams and clock ticks in, datagrams to send and poses out,
//! so it is tested without a network; `sockets` moves the bytes.

use crate::config::{BodySelector, ConfigError, MocapConfig, StreamMode};
use crate::natnet::{self, request, Message, ServerInfo, Version};
use crate::rate::RateMonitor;
use crate::tracker::{FrameVerdict, PoseTracker};
use hint_msgs::{BlimpId, Pose};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::time::{Duration, Instant};
use tracing::{debug, info, info_span, warn};

/// The NatNet version we say we speak in connect requests.
pub const CLIENT_NATNET: Version = Version::new(3, 1);
/// No datagram from a connected server for this long: connect again.
const SERVER_SILENCE: Duration = Duration::from_secs(3);
const MODEL_RETRY: Duration = Duration::from_secs(2);
const RATE_WINDOW: Duration = Duration::from_secs(1);
const RATE_WARN_EVERY: Duration = Duration::from_secs(5);
const SUMMARY_EVERY: Duration = Duration::from_secs(30);
/// Malformed packets: the first few are logged one by one, then one in this many.
const MALFORMED_LOG_FIRST: u64 = 10;
const MALFORMED_LOG_EVERY: u64 = 100;

/// Where a datagram came from and when it arrived.
#[derive(Debug, Clone)]
pub struct Datagram {
    pub bytes: Vec<u8>,
    pub from: SocketAddr,
    pub arrival_ns: u64,
}

/// A pose for one tracked body: `body` indexes [`Session::bodies`].
#[derive(Debug, Clone)]
pub struct BodyPose {
    pub body: usize,
    pub pose: Pose,
}

/// What one step asks for: datagrams to send, and poses to publish.
#[derive(Debug, Default)]
pub struct Step {
    pub send: Vec<(Vec<u8>, SocketAddr)>,
    pub poses: Vec<BodyPose>,
}

/// One tracked rigid body: its blimp, how it is picked out of the frames,
/// and its own tracker (velocity fit, gaps, tracking loss) and silence timer.
#[derive(Debug, Clone)]
pub struct TrackedBody {
    pub blimp: BlimpId,
    pub selector: BodySelector,
    pub tracker: PoseTracker,
    /// Its Motive name is resolved to a streaming id (always, for an id).
    resolved: bool,
    /// When a frame last held this body.
    last_seen: Option<Instant>,
    last_lost_pose: Option<Instant>,
    /// Tags the tracker's log lines with the blimp; made once, entered per
    /// frame (making a span per frame would cost an allocation at 120 Hz).
    span: tracing::Span,
}

#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counters {
    pub malformed: u64,
    pub foreign: u64,
    pub frames_before_server_info: u64,
    pub connect_attempts: u64,
    pub keepalives: u64,
}

pub struct Session {
    cfg: MocapConfig,
    server: Option<Ipv4Addr>,
    info: Option<ServerInfo>,
    version: Option<Version>,
    last_connect: Option<Instant>,
    last_model_request: Option<Instant>,
    last_keepalive: Option<Instant>,
    last_from_server: Option<Instant>,
    /// The first and the latest frame of any body (a body never seen is
    /// silent since the first).
    first_frame: Option<Instant>,
    last_frame: Option<Instant>,
    last_rate_warn: Option<Instant>,
    rate_in_band: bool,
    last_summary: Instant,
    last_latency_ns: u64,
    last_hz: f64,
    bodies: Vec<TrackedBody>,
    rate: RateMonitor,
    pub counters: Counters,
}

impl Session {
    /// A session for the config's bodies; the top-level `rigid_body` /
    /// `rigid_body_id` is one body for `blimp` (the bus's).
    pub fn new(cfg: MocapConfig, blimp: &BlimpId, now: Instant) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let bodies = cfg
            .bodies(blimp)?
            .into_iter()
            .map(|b| {
                let mut tracker =
                    PoseTracker::new(cfg.up_axis, cfg.velocity_window, cfg.max_gap_frames);
                let resolved = match b.selector {
                    BodySelector::Id(id) => {
                        tracker.set_body_id(id);
                        true
                    }
                    BodySelector::Name(_) => false,
                };
                TrackedBody {
                    span: info_span!("body", blimp = %b.blimp),
                    blimp: b.blimp,
                    selector: b.selector,
                    tracker,
                    resolved,
                    last_seen: None,
                    last_lost_pose: None,
                }
            })
            .collect();
        Ok(Self {
            server: cfg.server_address,
            rate: RateMonitor::new(cfg.rate_band_hz, RATE_WINDOW),
            cfg,
            info: None,
            version: None,
            last_connect: None,
            last_model_request: None,
            last_keepalive: None,
            last_from_server: None,
            first_frame: None,
            last_frame: None,
            last_rate_warn: None,
            rate_in_band: true,
            last_summary: now,
            last_latency_ns: 0,
            last_hz: 0.0,
            bodies,
            counters: Counters::default(),
        })
    }

    /// The tracked bodies, in config order ([`BodyPose::body`] indexes them).
    pub fn bodies(&self) -> &[TrackedBody] {
        &self.bodies
    }

    /// The body tracked for `blimp`, if any.
    pub fn body(&self, blimp: &str) -> Option<&TrackedBody> {
        self.bodies.iter().find(|b| b.blimp.as_str() == blimp)
    }

    fn models_resolved(&self) -> bool {
        self.bodies.iter().all(|b| b.resolved)
    }

    pub fn server_info(&self) -> Option<&ServerInfo> {
        self.info.as_ref()
    }

    fn command_addr(&self) -> Option<SocketAddr> {
        self.server
            .map(|ip| SocketAddr::V4(SocketAddrV4::new(ip, self.cfg.command_port)))
    }

    /// Timers: connect/discovery retries, keep-alives, model requests, and
    /// the lost pose when frames stop.
    pub fn on_tick(&mut self, now: Instant, now_ns: u64) -> Step {
        let mut step = Step::default();
        let due = |last: Option<Instant>, every: Duration| last.is_none_or(|t| now - t >= every);
        let retry = Duration::from_millis(self.cfg.connect_retry_ms);
        if self.info.is_some()
            && self
                .last_from_server
                .is_some_and(|t| now - t > SERVER_SILENCE)
        {
            warn!(server = ?self.server, "nothing from Motive for 3 s: connecting again");
            self.info = None;
            self.last_from_server = None;
        }
        if self.info.is_none() && due(self.last_connect, retry) {
            self.counters.connect_attempts += 1;
            let n = self.counters.connect_attempts;
            if n == 3 || (n > 3 && n.is_multiple_of(30)) {
                warn!(server = ?self.server, attempts = n, "no answer from Motive yet; still trying");
            }
            match self.command_addr() {
                Some(addr) => step.send.push((request::connect(CLIENT_NATNET), addr)),
                None => step.send.push((
                    request::discovery(CLIENT_NATNET),
                    SocketAddr::V4(SocketAddrV4::new(
                        Ipv4Addr::BROADCAST,
                        self.cfg.command_port,
                    )),
                )),
            }
            self.last_connect = Some(now);
        }
        if let (Some(_), Some(addr)) = (&self.info, self.command_addr()) {
            if !self.models_resolved() && due(self.last_model_request, MODEL_RETRY) {
                step.send.push((request::request_model_definitions(), addr));
                self.last_model_request = Some(now);
            }
            if self.cfg.mode == StreamMode::Unicast
                && due(
                    self.last_keepalive,
                    Duration::from_millis(self.cfg.keepalive_ms),
                )
            {
                step.send.push((request::keep_alive(), addr));
                self.counters.keepalives += 1;
                self.last_keepalive = Some(now);
            }
        }
        // Each body on its own: one away from the frames for `stale_after_ms`
        // (or all of them, when frames stop) is published as lost, once per
        // period, while the others go on.
        let stale = Duration::from_secs_f64(self.cfg.stale_after_ms / 1000.0);
        if let Some(first) = self.first_frame {
            for (i, b) in self.bodies.iter_mut().enumerate() {
                let last = b.last_seen.unwrap_or(first);
                if now - last >= stale && due(b.last_lost_pose, stale) {
                    let _span = b.span.enter();
                    step.poses.push(BodyPose {
                        body: i,
                        pose: b.tracker.on_silence(now_ns),
                    });
                    b.last_lost_pose = Some(now);
                }
            }
        }
        if self.last_frame.is_some_and(|t| now - t >= stale) {
            self.rate.restart();
        }
        if now - self.last_summary >= SUMMARY_EVERY {
            self.last_summary = now;
            for b in &self.bodies {
                let s = &b.tracker.stats;
                info!(
                    blimp = %b.blimp,
                    body = b.tracker.body_id(),
                    frames = s.frames,
                    rate_hz = format!("{:.1}", self.last_hz),
                    dropped = s.dropped,
                    lost = s.lost,
                    refused = s.refused,
                    malformed = self.counters.malformed,
                    latency_ms = format!("{:.2}", self.last_latency_ns as f64 / 1e6),
                    "mocap summary"
                );
            }
        }
        step
    }

    pub fn on_datagram(&mut self, d: &Datagram, now: Instant) -> Step {
        let mut step = Step::default();
        let from_ip = match d.from {
            SocketAddr::V4(a) => *a.ip(),
            SocketAddr::V6(_) => Ipv4Addr::UNSPECIFIED,
        };
        if self.server.is_some_and(|s| s != from_ip) {
            self.counters.foreign += 1;
            if self.counters.foreign == 1 {
                warn!(from = %d.from, server = ?self.server, "ignoring NatNet packets from another host");
            }
            return step;
        }
        // Before the server info, frames cannot be decoded, but every other
        // message's layout is version-independent.
        let version = self.version.unwrap_or(CLIENT_NATNET);
        let message = match natnet::decode(&d.bytes, version) {
            Ok(m) => m,
            Err(e) => {
                let id = natnet::split_header(&d.bytes).map(|(id, _)| id).ok();
                if id == Some(natnet::id::FRAMEOFDATA) && self.version.is_none() {
                    self.counters.frames_before_server_info += 1;
                    return step;
                }
                self.counters.malformed += 1;
                let n = self.counters.malformed;
                if n <= MALFORMED_LOG_FIRST || n.is_multiple_of(MALFORMED_LOG_EVERY) {
                    warn!(from = %d.from, len = d.bytes.len(), message_id = ?id, error = %e,
                        malformed_so_far = n, "dropped a malformed NatNet packet");
                }
                return step;
            }
        };
        if self.server.is_some() {
            self.last_from_server = Some(now);
        }
        match message {
            Message::ServerInfo(info) => self.on_server_info(info, from_ip, now, &mut step),
            Message::ModelDef(models) => self.on_models(&models),
            Message::FrameOfData(frame) => {
                if self.version.is_none() {
                    self.counters.frames_before_server_info += 1;
                    return step;
                }
                self.on_frame(&frame, d.arrival_ns, now, &mut step)
            }
            Message::Response(r) => debug!(?r, "command response"),
            Message::MessageString(s) => info!(message = %s, "message from Motive"),
            Message::Disconnect | Message::DisconnectByTimeout => {
                warn!("Motive ended the session: connecting again");
                self.info = None;
            }
            other => debug!(kind = other.kind(), "ignored NatNet message"),
        }
        step
    }

    fn on_server_info(&mut self, info: ServerInfo, from: Ipv4Addr, now: Instant, step: &mut Step) {
        let first = self.info.is_none();
        if self.server.is_none() {
            info!(server = %from, application = %info.sender.application, "found Motive by discovery");
            self.server = Some(from);
            self.last_connect = None;
            // Connect to it now; this server info was a discovery reply.
            step.send.extend(self.on_tick(now, 0).send);
            return;
        }
        let version = info.sender.natnet_version;
        if first {
            info!(server = %from, application = %info.sender.application,
                application_version = %info.sender.application_version, natnet = %version,
                clock_hz = ?info.high_res_clock_frequency, stream = ?info.connection,
                "connected to Motive");
            if let Some(c) = info.connection {
                let motive_multicast = c.multicast;
                let ours = self.cfg.mode == StreamMode::Multicast;
                if motive_multicast != ours {
                    warn!(motive_multicast, mode = ?self.cfg.mode,
                        "Motive's streaming mode differs from ours: set `mode` to match Motive's Transmission Type");
                }
                if motive_multicast
                    && ours
                    && Ipv4Addr::from(c.multicast_group) != self.cfg.multicast_group
                {
                    warn!(motive = %Ipv4Addr::from(c.multicast_group), ours = %self.cfg.multicast_group,
                        "Motive streams to another multicast group");
                }
            }
        }
        if version.major < 2 || version.major > 4 {
            warn!(natnet = %version, "untested NatNet version; decoding as the nearest known one");
        }
        self.version = Some(version);
        for b in &mut self.bodies {
            b.tracker.set_clock_hz(info.high_res_clock_frequency);
        }
        self.info = Some(info);
        self.last_from_server = Some(now);
        if first {
            self.last_model_request = None;
            step.send.extend(self.on_tick(now, 0).send);
        }
    }

    /// Resolves the named bodies to streaming ids. A name that resolves to
    /// the id another body tracks is refused (two blimps cannot be one body).
    fn on_models(&mut self, models: &natnet::ModelDefinitions) {
        let wanted: Vec<Option<i32>> = self
            .bodies
            .iter()
            .map(|b| match &b.selector {
                BodySelector::Id(id) => Some(*id),
                BodySelector::Name(name) => models.rigid_body_id(name),
            })
            .collect();
        let blimps: Vec<BlimpId> = self.bodies.iter().map(|b| b.blimp.clone()).collect();
        for (i, b) in self.bodies.iter_mut().enumerate() {
            let BodySelector::Name(name) = &b.selector else {
                continue;
            };
            let Some(id) = wanted[i] else {
                let known: Vec<&str> = models.rigid_bodies().map(|rb| rb.name.as_str()).collect();
                warn!(blimp = %b.blimp, rigid_body = %name, ?known,
                    "Motive has no rigid body of that name (yet)");
                continue;
            };
            let others = (0..wanted.len()).filter(|&j| j != i && wanted[j] == Some(id));
            let others: Vec<&str> = others.map(|j| blimps[j].as_str()).collect();
            if !others.is_empty() {
                warn!(blimp = %b.blimp, rigid_body = %name, id, also_for = ?others,
                    "that rigid body is also another blimp's: not tracked; fix the `[[body]]` tables");
                b.tracker.clear_body_id();
                b.resolved = false;
                continue;
            }
            if b.tracker.body_id() != Some(id) || !b.resolved {
                info!(blimp = %b.blimp, rigid_body = %name, id, "tracking rigid body");
            }
            b.tracker.set_body_id(id);
            b.resolved = true;
        }
    }

    fn on_frame(
        &mut self,
        frame: &natnet::FrameOfData,
        arrival_ns: u64,
        now: Instant,
        step: &mut Step,
    ) {
        let mut fresh = false;
        for (i, b) in self.bodies.iter_mut().enumerate() {
            if frame.tracked_models_changed() && matches!(b.selector, BodySelector::Name(_)) {
                b.resolved = false;
            }
            let _span = b.span.enter();
            let (pose, verdict) = b.tracker.on_frame(frame, arrival_ns);
            match verdict {
                FrameVerdict::Stale => continue,
                FrameVerdict::Missing => {}
                FrameVerdict::Tracked | FrameVerdict::Lost | FrameVerdict::Refused => {
                    b.last_seen = Some(now);
                    b.last_lost_pose = None;
                }
            }
            fresh = true;
            if let Some(p) = pose {
                self.last_latency_ns = p.mocap_latency_ns;
                step.poses.push(BodyPose { body: i, pose: p });
            }
        }
        // Every tracker saw the same frame numbers: stale for all, or for none.
        if !fresh {
            return;
        }
        self.first_frame.get_or_insert(now);
        self.last_frame = Some(now);
        if let Some(r) = self.rate.on_frame(now) {
            self.last_hz = r.hz;
            if !r.in_band {
                if self
                    .last_rate_warn
                    .is_none_or(|t| now - t >= RATE_WARN_EVERY)
                {
                    let dropped = self.bodies[0].tracker.stats.dropped;
                    warn!(rate_hz = format!("{:.1}", r.hz), band = ?self.cfg.rate_band_hz,
                        dropped, "mocap rate outside its band");
                    self.last_rate_warn = Some(now);
                }
            } else if !self.rate_in_band {
                info!(
                    rate_hz = format!("{:.1}", r.hz),
                    "mocap rate back in its band"
                );
            }
            self.rate_in_band = r.in_band;
        }
    }
}
