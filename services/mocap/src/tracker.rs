//! From NatNet frames to poses of one tracked body: selection, axes,
//! velocity, tracking loss, frame gaps and drop counting, and the pose
//! contract (a pose the bus would refuse is published as lost). Pure:
//! frames in, poses out; the sockets live in `session`.

use crate::axes::{heading, orientation_to_world, position_to_world, UpAxis};
use crate::natnet::frame::FrameOfData;
use crate::throttle::LogThrottle;
use crate::velocity::LineFitVelocity;
use hint_msgs::{Message, Pose};
use std::time::Duration;
use tracing::{info, warn};

/// A frame number this far behind the last one is not a late datagram but
/// a new numbering (Motive restarted, or a corrupt number that went
/// ahead): taken as the new last frame, or one bad number would make every
/// later frame stale. 1 s at 120 Hz; reordering on a LAN is a few frames.
pub const RENUMBERED_AFTER_FRAMES: i64 = 120;
/// Refused poses and renumberings: at most one log line per this.
const LOG_EVERY: Duration = Duration::from_secs(1);

/// What happened to one frame, for the service's counters and logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameVerdict {
    /// The body was tracked: a valid pose.
    Tracked,
    /// In the frame but not tracked (valid bit clear, or not finite).
    Lost,
    /// Tracked by Motive, but outside the pose contract
    /// (`hint_msgs::Pose::validate`: a coordinate beyond `MAX_POSITION_M`,
    /// a speed beyond `MAX_SPEED_M_S`, as a marker swap or a jump gives):
    /// published as lost, so nobody steers on it.
    Refused,
    /// The selected body is not in this frame at all.
    Missing,
    /// Not newer than the last frame: a duplicate or reordered datagram,
    /// dropped without a pose.
    Stale,
}

#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct TrackStats {
    /// Frames taken (every verdict but `Stale`).
    pub frames: u64,
    /// Frames the frame numbers say never arrived.
    pub dropped: u64,
    pub stale: u64,
    /// Frames of the tracked body without a tracked pose: lost, refused, or
    /// the body not in the frame.
    pub lost: u64,
    /// Of `lost`: poses outside the pose contract.
    pub refused: u64,
    /// Frames the body was not in (with or without an id to look for).
    pub missing: u64,
    /// Frame numbers that started again (see [`RENUMBERED_AFTER_FRAMES`]).
    pub renumbered: u64,
}

#[derive(Debug, Clone)]
pub struct PoseTracker {
    up: UpAxis,
    body_id: Option<i32>,
    /// A jump of more than this many missing frames restarts the velocity fit.
    max_gap_frames: u32,
    clock_hz: Option<u64>,
    velocity: LineFitVelocity,
    last_frame: Option<i32>,
    tracked: bool,
    refusals: LogThrottle,
    renumberings: LogThrottle,
    pub stats: TrackStats,
}

impl PoseTracker {
    pub fn new(up: UpAxis, velocity_window: usize, max_gap_frames: u32) -> Self {
        Self {
            up,
            body_id: None,
            max_gap_frames,
            clock_hz: None,
            velocity: LineFitVelocity::new(velocity_window),
            last_frame: None,
            tracked: false,
            refusals: LogThrottle::new(LOG_EVERY),
            renumberings: LogThrottle::new(LOG_EVERY),
            stats: TrackStats::default(),
        }
    }

    pub fn body_id(&self) -> Option<i32> {
        self.body_id
    }

    pub fn set_body_id(&mut self, id: i32) {
        if self.body_id != Some(id) {
            self.body_id = Some(id);
            self.velocity.reset();
        }
    }

    /// Tracks nothing until told an id again (a body refused by the session).
    pub fn clear_body_id(&mut self) {
        self.body_id = None;
        self.velocity.reset();
    }

    /// The server's camera clock (SERVERINFO), for latency and timestamps.
    pub fn set_clock_hz(&mut self, hz: Option<u64>) {
        self.clock_hz = hz.filter(|&f| f > 0);
    }

    fn ticks_to_ns(&self, ticks: u64) -> u64 {
        match self.clock_hz {
            Some(hz) => (u128::from(ticks) * 1_000_000_000 / u128::from(hz)) as u64,
            None => 0,
        }
    }

    /// The frame's time in seconds: the camera mid-exposure clock when the
    /// server has one (NatNet 3+), else Motive's software timestamp.
    fn frame_time_s(&self, frame: &FrameOfData) -> f64 {
        match (frame.camera, self.clock_hz) {
            (Some(c), Some(hz)) => c.mid_exposure as f64 / hz as f64,
            _ => frame.timestamp,
        }
    }

    /// The pose for one frame (`None` for a stale datagram, or when the body
    /// is not in the frame), stamped with its arrival time on our monotonic clock.
    pub fn on_frame(
        &mut self,
        frame: &FrameOfData,
        arrival_ns: u64,
    ) -> (Option<Pose>, FrameVerdict) {
        if let Some(last) = self.last_frame {
            let step = i64::from(frame.frame_number) - i64::from(last);
            if step < -RENUMBERED_AFTER_FRAMES {
                self.stats.renumbered += 1;
                self.velocity.reset();
                if let Some(times) = self.renumberings.note(arrival_ns) {
                    warn!(frame = frame.frame_number, last, body = self.body_id, times,
                        "mocap frame numbers started again (Motive restarted?): going on from this frame");
                }
            } else if step <= 0 {
                self.stats.stale += 1;
                return (None, FrameVerdict::Stale);
            }
            let missing = step.max(1) as u64 - 1;
            if missing > 0 {
                self.stats.dropped += missing;
                if missing > u64::from(self.max_gap_frames) {
                    self.velocity.reset();
                }
            }
        }
        self.last_frame = Some(frame.frame_number);
        self.stats.frames += 1;

        let mut pose = Pose::lost();
        pose.header.source_stamp_ns = arrival_ns;
        pose.mocap_frame_id = u64::from(frame.frame_number as u32);
        if let Some(c) = frame.camera {
            pose.mocap_latency_ns = self.ticks_to_ns(c.system_latency_ticks());
            pose.mocap_exposure_ns = self.ticks_to_ns(c.mid_exposure);
        }
        // Not in this frame (or not resolved yet): no pose. The session
        // publishes the body as lost once it has been away for
        // `stale_after_ms`, as when frames stop; other bodies go on.
        let Some(rb) = self.body_id.and_then(|id| frame.rigid_body(id)) else {
            self.stats.missing += 1;
            if self.body_id.is_some() {
                self.note(FrameVerdict::Missing, frame.frame_number);
            }
            return (None, FrameVerdict::Missing);
        };
        pose.rigid_body_id = rb.id;
        let finite = rb
            .position
            .iter()
            .chain(&rb.orientation)
            .all(|v| v.is_finite());
        let verdict = if rb.tracking_valid() && finite {
            let p = position_to_world(self.up, rb.position);
            let q = orientation_to_world(self.up, rb.orientation);
            let mut tracked = pose;
            tracked.velocity = self.velocity.push(self.frame_time_s(frame), p);
            tracked.position = p;
            tracked.heading = heading(q);
            tracked.valid = 1;
            // The same check the bus makes on publish: a pose it would
            // refuse goes out as lost instead (and never ends the service).
            match tracked.validate() {
                Ok(()) => {
                    pose = tracked;
                    FrameVerdict::Tracked
                }
                Err(why) => {
                    self.stats.refused += 1;
                    if let Some(refused) = self.refusals.note(arrival_ns) {
                        warn!(frame = frame.frame_number, body = self.body_id, error = %why,
                            refused, refused_total = self.stats.refused,
                            "pose outside the pose contract: published as lost");
                    }
                    FrameVerdict::Refused
                }
            }
        } else {
            FrameVerdict::Lost
        };
        self.note(verdict, frame.frame_number);
        (Some(pose), verdict)
    }

    /// No frame with this body for too long: an untracked pose, so nobody
    /// steers on the last good one; the velocity fit restarts.
    pub fn on_silence(&mut self, now_ns: u64) -> Pose {
        self.velocity.reset();
        if self.tracked {
            warn!(
                body = self.body_id,
                "no mocap frames with this body: publishing its pose as lost"
            );
        }
        self.tracked = false;
        let mut pose = Pose::lost();
        pose.header.source_stamp_ns = now_ns;
        pose.rigid_body_id = self.body_id.unwrap_or(0);
        pose
    }

    fn note(&mut self, verdict: FrameVerdict, frame: i32) {
        let tracked = verdict == FrameVerdict::Tracked;
        if !tracked {
            self.velocity.reset();
            self.stats.lost += 1;
        }
        // A refusal has its own log line, at most once a second: tracked,
        // refused, tracked… at the frame rate must not be a line per frame.
        if verdict == FrameVerdict::Refused {
            return;
        }
        if tracked != self.tracked {
            if tracked {
                info!(frame, body = self.body_id, "rigid body tracked");
            } else if verdict == FrameVerdict::Missing {
                warn!(
                    frame,
                    body = self.body_id,
                    "rigid body not in the frames: lost once away for stale_after_ms"
                );
            } else {
                warn!(
                    frame,
                    body = self.body_id,
                    ?verdict,
                    "rigid body lost: publishing untracked poses"
                );
            }
            self.tracked = tracked;
        }
    }
}
