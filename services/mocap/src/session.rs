//! One NatNet client session: the handshake (discovery, connect, server
//! info, model definitions), keep-alives, and frames in, poses out. Sans
//! sockets: datagrams and clock ticks in, datagrams to send and poses out,
//! so it is tested without a network; `sockets` moves the bytes.

use crate::config::{MocapConfig, StreamMode};
use crate::natnet::{self, request, Message, ServerInfo, Version};
use crate::rate::RateMonitor;
use crate::tracker::{FrameVerdict, PoseTracker};
use hint_msgs::Pose;
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::time::{Duration, Instant};
use tracing::{debug, info, warn};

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

/// What one step asks for: datagrams to send, and poses to publish.
#[derive(Debug, Default)]
pub struct Step {
    pub send: Vec<(Vec<u8>, SocketAddr)>,
    pub poses: Vec<Pose>,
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
    models_resolved: bool,
    last_connect: Option<Instant>,
    last_model_request: Option<Instant>,
    last_keepalive: Option<Instant>,
    last_from_server: Option<Instant>,
    last_frame: Option<Instant>,
    last_lost_pose: Option<Instant>,
    last_rate_warn: Option<Instant>,
    rate_in_band: bool,
    last_summary: Instant,
    last_latency_ns: u64,
    last_hz: f64,
    pub tracker: PoseTracker,
    rate: RateMonitor,
    pub counters: Counters,
}

impl Session {
    pub fn new(cfg: MocapConfig, now: Instant) -> Self {
        let mut tracker = PoseTracker::new(cfg.up_axis, cfg.velocity_window, cfg.max_gap_frames);
        if let Some(id) = cfg.rigid_body_id {
            tracker.set_body_id(id);
        }
        Self {
            server: cfg.server_address,
            rate: RateMonitor::new(cfg.rate_band_hz, RATE_WINDOW),
            cfg,
            info: None,
            version: None,
            models_resolved: false,
            last_connect: None,
            last_model_request: None,
            last_keepalive: None,
            last_from_server: None,
            last_frame: None,
            last_lost_pose: None,
            last_rate_warn: None,
            rate_in_band: true,
            last_summary: now,
            last_latency_ns: 0,
            last_hz: 0.0,
            tracker,
            counters: Counters::default(),
        }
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
            if !self.models_resolved && due(self.last_model_request, MODEL_RETRY) {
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
        let stale = Duration::from_secs_f64(self.cfg.stale_after_ms / 1000.0);
        if let Some(last) = self.last_frame {
            if now - last >= stale && due(self.last_lost_pose, stale) {
                step.poses.push(self.tracker.on_silence(now_ns));
                self.rate.restart();
                self.last_lost_pose = Some(now);
            }
        }
        if now - self.last_summary >= SUMMARY_EVERY {
            self.last_summary = now;
            let s = &self.tracker.stats;
            info!(
                frames = s.frames,
                rate_hz = format!("{:.1}", self.last_hz),
                dropped = s.dropped,
                lost = s.lost,
                malformed = self.counters.malformed,
                latency_ms = format!("{:.2}", self.last_latency_ns as f64 / 1e6),
                "mocap summary"
            );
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
        self.tracker.set_clock_hz(info.high_res_clock_frequency);
        self.info = Some(info);
        self.last_from_server = Some(now);
        if first {
            self.last_model_request = None;
            step.send.extend(self.on_tick(now, 0).send);
        }
    }

    fn on_models(&mut self, models: &natnet::ModelDefinitions) {
        let Some(name) = self.cfg.rigid_body.clone() else {
            self.models_resolved = true;
            return;
        };
        match models.rigid_body_id(&name) {
            Some(id) => {
                if self.tracker.body_id() != Some(id) || !self.models_resolved {
                    info!(rigid_body = %name, id, "tracking rigid body");
                }
                self.tracker.set_body_id(id);
                self.models_resolved = true;
            }
            None => {
                let known: Vec<&str> = models.rigid_bodies().map(|rb| rb.name.as_str()).collect();
                warn!(rigid_body = %name, ?known, "Motive has no rigid body of that name (yet)");
            }
        }
    }

    fn on_frame(
        &mut self,
        frame: &natnet::FrameOfData,
        arrival_ns: u64,
        now: Instant,
        step: &mut Step,
    ) {
        if frame.tracked_models_changed() && self.cfg.rigid_body.is_some() {
            self.models_resolved = false;
        }
        let (pose, verdict) = self.tracker.on_frame(frame, arrival_ns);
        if verdict == FrameVerdict::Stale {
            return;
        }
        self.last_frame = Some(now);
        self.last_lost_pose = None;
        if let Some(p) = pose {
            self.last_latency_ns = p.mocap_latency_ns;
            step.poses.push(p);
        }
        if let Some(r) = self.rate.on_frame(now) {
            self.last_hz = r.hz;
            if !r.in_band {
                if self
                    .last_rate_warn
                    .is_none_or(|t| now - t >= RATE_WARN_EVERY)
                {
                    warn!(rate_hz = format!("{:.1}", r.hz), band = ?self.cfg.rate_band_hz,
                        dropped = self.tracker.stats.dropped, "mocap rate outside its band");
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
