//! The gesture loop as a `hint_service::Service`: on each turn the poses
//! that arrived are taken, and once the deadline has come, the next frame
//! is read and looked at; a held gesture becomes a hint. The deadline is
//! "now" while frames flow; later while a camera is reopened (50 ms), while
//! the models are missing (retried every 10 s), or while a `--realtime`
//! video frame waits for its time. Every time comes from the caller, so the
//! tests run it on a `MockClock` with a scripted source and scripted eyes.
//!
//! `run` drives it instead of `hint_service::serve`: a video or an image
//! sequence ends, and the process then ends too (after a linger), which a
//! loop that stops only on SIGTERM cannot do.

use crate::capture::{Frame, FrameSource, Next, OpencvSource, SourceSpec};
use crate::config::GestureConfig;
use crate::debug;
use crate::hands::HandDetector;
use crate::hints::{HintPorts, Hints};
use crate::hold::HoldTracker;
use crate::report::{Disagreement, FrameCounts};
use crate::sight::{self, Sight};
use hint_bus::Bus;
use hint_service::{Clock, Service, SystemClock};
use opencv::core::Mat;
use std::time::Duration;
use tracing::{debug as trace_debug, error, warn};

const MODELS_RETRY_NS: u64 = 10_000_000_000;
const CAMERA_WAIT_NS: u64 = 50_000_000;
const REPORT_NS: u64 = 10_000_000_000;
/// The longest the loop waits before looking at SIGTERM again.
const STOP_CHECK: Duration = Duration::from_millis(200);

/// What finds and classifies the hands of a frame: the MediaPipe detector,
/// or in a test a script.
pub trait Eyes {
    fn look(&mut self, image: &Mat, cfg: &GestureConfig) -> anyhow::Result<Sight>;
}

impl Eyes for HandDetector {
    fn look(&mut self, image: &Mat, cfg: &GestureConfig) -> anyhow::Result<Sight> {
        sight::look(
            self,
            image,
            &cfg.classifier,
            &cfg.calibration,
            cfg.hold.spread_deg,
        )
    }
}

/// The hand models of `cfg` (backend, folders, threads).
pub fn open_detector(cfg: &GestureConfig) -> anyhow::Result<HandDetector> {
    HandDetector::open(
        cfg.backend,
        cfg.models_dir.as_deref(),
        cfg.onnxruntime.as_deref(),
        cfg.threads,
        cfg.detector,
    )
}

/// Opens the eyes; called again every 10 s while it fails (models missing).
pub type OpenEyes = Box<dyn FnMut(&GestureConfig) -> anyhow::Result<Box<dyn Eyes>>>;

/// The flags that change how the loop runs, not what it sees.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Pace a video file at its own frame rate.
    pub realtime: bool,
    /// After a video ends, stay this long so subscribers take the last hint.
    pub linger: Duration,
}

pub struct GestureService {
    cfg: GestureConfig,
    source: Box<dyn FrameSource>,
    open_eyes: OpenEyes,
    eyes: Option<Box<dyn Eyes>>,
    hints: Hints,
    hold: HoldTracker,
    counts: FrameCounts,
    disagreement: Disagreement,
    /// Video frames wait for `started_ns + t_s` (`--realtime` on a file).
    paced: bool,
    /// A paced frame read before its time.
    pending: Option<Frame>,
    next_ns: u64,
    /// When the eyes opened: the pacing's and the frame rate's start.
    started_ns: u64,
    last_report_ns: u64,
    ended: bool,
}

impl GestureService {
    /// The loop's state and ports on `bus` at `now_ns`; the first turn opens
    /// the eyes and reads the first frame.
    pub fn open(
        bus: &Bus,
        cfg: GestureConfig,
        source: Box<dyn FrameSource>,
        open_eyes: OpenEyes,
        realtime: bool,
        now_ns: u64,
    ) -> anyhow::Result<(Self, HintPorts)> {
        let ports = HintPorts::open(bus)?;
        let paced = realtime && matches!(SourceSpec::parse(&cfg.source), SourceSpec::Path(_));
        let service = Self {
            hints: Hints::new(bus, &cfg.decoder_id)?,
            hold: HoldTracker::new(cfg.hold),
            cfg,
            source,
            open_eyes,
            eyes: None,
            counts: FrameCounts::default(),
            disagreement: Disagreement::default(),
            paced,
            pending: None,
            next_ns: now_ns,
            started_ns: now_ns,
            last_report_ns: now_ns,
            ended: false,
        };
        Ok((service, ports))
    }

    /// The source is over (a video or an image sequence).
    pub fn ended(&self) -> bool {
        self.ended
    }

    pub fn counts(&self) -> FrameCounts {
        self.counts
    }

    pub fn hints_published(&self) -> u64 {
        self.hints.published
    }

    fn due_ns(&self, frame: &Frame) -> u64 {
        self.started_ns + (frame.t_s.max(0.0) * 1e9) as u64
    }

    /// Models missing (or the runtime) is no crash: log what to do, retry.
    fn open_eyes(&mut self, now_ns: u64) -> bool {
        match (self.open_eyes)(&self.cfg) {
            Ok(eyes) => {
                self.eyes = Some(eyes);
                self.started_ns = now_ns;
                self.last_report_ns = now_ns;
                true
            }
            Err(e) => {
                error!(error = %e, "cannot load the hand models; retrying in 10 s");
                self.next_ns = now_ns + MODELS_RETRY_NS;
                false
            }
        }
    }

    /// The frame to look at now, if there is one: a paced frame whose time
    /// has come, else the source's next (which may have to wait its time).
    fn next_frame(&mut self, now_ns: u64) -> Option<Frame> {
        let frame = match self.pending.take() {
            Some(f) => f,
            None => match self.source.next() {
                Next::Frame(f) => {
                    self.counts.frames += 1;
                    f
                }
                Next::Corrupt(why) => {
                    self.counts.corrupt += 1;
                    warn!(why, "corrupt frame dropped");
                    return None;
                }
                Next::Wait => {
                    self.next_ns = now_ns + CAMERA_WAIT_NS;
                    return None;
                }
                Next::End => {
                    self.ended = true;
                    return None;
                }
            },
        };
        let due = self.due_ns(&frame);
        if self.paced && due > now_ns {
            self.next_ns = due;
            self.pending = Some(frame);
            return None;
        }
        Some(frame)
    }

    fn handle(&mut self, ports: &HintPorts, frame: &Frame, now_ns: u64) -> anyhow::Result<()> {
        let eyes = self.eyes.as_mut().expect("opened before the first frame");
        match eyes.look(&frame.image, &self.cfg) {
            Ok(seen) => self.seen(ports, frame, &seen)?,
            Err(e) => warn!(error = %e, "frame dropped: the hand pipeline failed on it"),
        }
        if now_ns.saturating_sub(self.last_report_ns) > REPORT_NS {
            self.log_counts(now_ns, "running");
            self.last_report_ns = now_ns;
        }
        Ok(())
    }

    fn seen(&mut self, ports: &HintPorts, frame: &Frame, seen: &Sight) -> anyhow::Result<()> {
        self.counts.with_hand += u64::from(!seen.hands.is_empty());
        self.disagreement.observe(seen);
        trace_debug!(t_s = frame.t_s, hands = seen.hands.len(), caption = %seen.caption(), "frame");
        let held = self.hold.observe(frame.t_s, seen.directing());
        let every = self.cfg.debug.every_n_frames as u64;
        if let Some(dir) = &self.cfg.debug.dir {
            if every > 0 && self.counts.frames.is_multiple_of(every) {
                debug::write_seen(&dir.join("latest.jpg"), &frame.image, seen);
            }
        }
        let Some(held) = held else { return Ok(()) };
        let hint = self
            .hints
            .publish(ports, &held, frame.read_ns, seen.confidence)?;
        if let (Some(hint), Some(dir), true) = (hint, &self.cfg.debug.dir, self.cfg.debug.on_hint) {
            let path = dir.join(format!("hint-{:04}.jpg", hint.hint_id));
            debug::write_seen(&path, &frame.image, seen);
        }
        Ok(())
    }

    fn log_counts(&self, now_ns: u64, what: &str) {
        let elapsed_s = now_ns.saturating_sub(self.started_ns) as f64 / 1e9;
        self.counts.log(elapsed_s, self.hints.published, what);
    }
}

impl Service for GestureService {
    type Ports = HintPorts;

    fn deadline_ns(&self) -> u64 {
        self.next_ns
    }

    fn on_wake(&mut self, ports: &HintPorts, _now_ns: u64) -> anyhow::Result<()> {
        self.hints.take_poses(ports)
    }

    /// One frame: read (or its time awaited), looked at, held, published.
    fn on_tick(&mut self, ports: &HintPorts, now_ns: u64) -> anyhow::Result<()> {
        if self.ended || (self.eyes.is_none() && !self.open_eyes(now_ns)) {
            return Ok(());
        }
        self.next_ns = now_ns;
        if let Some(frame) = self.next_frame(now_ns) {
            self.handle(ports, &frame, now_ns)?;
        }
        Ok(())
    }
}

/// Runs the gesture loop on `cfg`'s source until SIGTERM/SIGINT or the end
/// of a video (then lingers, so subscribers take the last hint).
pub fn run(bus: &Bus, cfg: GestureConfig, opts: RunOptions) -> anyhow::Result<()> {
    let clock = SystemClock;
    let source = Box::new(OpencvSource::new(
        SourceSpec::parse(&cfg.source),
        cfg.camera,
    ));
    let open: OpenEyes =
        Box::new(|cfg: &GestureConfig| Ok(Box::new(open_detector(cfg)?) as Box<dyn Eyes>));
    let (mut gesture, ports) =
        GestureService::open(bus, cfg, source, open, opts.realtime, clock.now_ns())?;
    while !bus.stop_requested() && !gesture.ended() {
        let wait = gesture.deadline_ns().saturating_sub(clock.now_ns());
        if wait > 0 {
            let wait = Duration::from_nanos(wait).min(STOP_CHECK);
            if bus.node().wait(wait).is_err() {
                break;
            }
        }
        hint_service::turn(&mut gesture, &ports, clock.now_ns())?;
        bus.maintain();
    }
    gesture.log_counts(clock.now_ns(), "hint-gesture stopping");
    if gesture.ended() && !bus.stop_requested() {
        bus.node().wait(opts.linger).ok();
    }
    Ok(())
}

#[cfg(test)]
mod tests;
