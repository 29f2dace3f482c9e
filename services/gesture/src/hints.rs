//! The bus side: the robot's recent poses (to find the one at a frame's
//! time) and the hint a held gesture becomes. The ports are opened once and
//! kept apart from what is remembered between frames (`Hints`), as
//! `hint_service` wants them.

use crate::calibration::world_to_command;
use crate::hold::Held;
use anyhow::{Context, Result};
use hint_bus::{Bus, TopicPublisher, TopicSubscriber};
use hint_msgs::{topics, BlimpId, DirectionalHint, HintSource, Label, Pose};
use std::collections::VecDeque;
use tracing::{info, warn};

/// Poses kept: 2 s at 120 Hz.
const KEEP_NS: u64 = 2_000_000_000;
/// A pose further than this from the frame's time is no pose for it.
const MAX_POSE_GAP_NS: u64 = 500_000_000;

/// Tracked poses of the last two seconds, by their mocap stamp.
#[derive(Debug, Default)]
pub struct PoseHistory {
    poses: VecDeque<Pose>,
}

impl PoseHistory {
    pub fn push(&mut self, p: Pose) {
        if !p.is_tracked() {
            return;
        }
        let t = p.header.source_stamp_ns;
        while self
            .poses
            .front()
            .is_some_and(|q| q.header.source_stamp_ns + KEEP_NS < t)
        {
            self.poses.pop_front();
        }
        self.poses.push_back(p);
    }

    /// The pose nearest `t_ns`, if one is within half a second of it.
    pub fn at(&self, t_ns: u64) -> Option<Pose> {
        self.poses
            .iter()
            .min_by_key(|p| p.header.source_stamp_ns.abs_diff(t_ns))
            .filter(|p| p.header.source_stamp_ns.abs_diff(t_ns) <= MAX_POSE_GAP_NS)
            .copied()
    }
}

/// The ports: the hints out, the robot's poses in.
pub struct HintPorts {
    hints: TopicPublisher<DirectionalHint>,
    poses: TopicSubscriber<Pose>,
}

impl HintPorts {
    pub fn open(bus: &Bus) -> Result<Self> {
        Ok(Self {
            hints: bus.publisher(&topics::DIRECTIONAL_HINT)?,
            poses: bus.subscriber(&topics::POSE)?,
        })
    }
}

/// Nothing wakes the loop: the frames pace it, and the poses that came
/// meanwhile are taken on each turn.
impl hint_service::Ports for HintPorts {}

/// What the hints need remembered: the label, the poses, the next id.
pub struct Hints {
    label: Label,
    history: PoseHistory,
    /// The blimp whose pose turns a pointed way into a command direction.
    blimp: BlimpId,
    next_id: u64,
    pub published: u64,
}

impl Hints {
    pub fn new(bus: &Bus, decoder_id: &str) -> Result<Self> {
        Ok(Self {
            label: Label::new("decoder id", decoder_id).context("the decoder id")?,
            history: PoseHistory::default(),
            blimp: bus.blimp().clone(),
            next_id: 1,
            published: 0,
        })
    }

    /// Take the poses that arrived.
    pub fn take_poses(&mut self, ports: &HintPorts) -> Result<()> {
        while let Some(p) = ports.poses.receive()? {
            self.history.push(p);
        }
        Ok(())
    }

    /// The hint for a held gesture, with the pose at the frame's time.
    pub fn publish(
        &mut self,
        ports: &HintPorts,
        held: &Held,
        frame_ns: u64,
        confidence: f32,
    ) -> Result<Option<DirectionalHint>> {
        self.take_poses(ports)?;
        let id = self.next_id;
        self.next_id += 1;
        let Some(pose) = self.history.at(frame_ns) else {
            warn!(
                gesture = held.gesture.name(),
                "no tracked pose at the frame's time: hint dropped"
            );
            return Ok(None);
        };
        let direction = world_to_command(held.direction, pose.heading);
        let mut hint = DirectionalHint::new(
            HintSource::Gesture,
            self.label,
            id,
            direction,
            [pose.position[0], pose.position[1]],
            pose.heading,
            confidence.clamp(0.0, 1.0),
        );
        hint.header.source_stamp_ns = pose.header.source_stamp_ns;
        let hint = hint.with_pose_of(&self.blimp);
        ports.hints.publish(hint)?;
        self.published += 1;
        info!(
            hint = id,
            gesture = held.gesture.name(),
            world_deg = format!(
                "{:.1}",
                held.direction[1].atan2(held.direction[0]).to_degrees()
            ),
            command = format!("[{:.3}, {:.3}]", direction[0], direction[1]),
            held_s = format!("{:.2}", held.held_s),
            spread_deg = format!("{:.1}", held.spread_deg),
            "hint published"
        );
        Ok(Some(hint))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose_at(t_ns: u64, heading: f64) -> Pose {
        let mut p = Pose::tracked([0.0; 3], [0.0; 3], heading);
        p.header.source_stamp_ns = t_ns;
        p
    }

    #[test]
    fn the_pose_nearest_the_frame_is_used_and_none_if_all_are_far() {
        let mut h = PoseHistory::default();
        for i in 0..10u64 {
            h.push(pose_at(1_000_000_000 + i * 100_000_000, i as f64));
        }
        assert_eq!(h.at(1_420_000_000).unwrap().heading, 4.0);
        assert_eq!(h.at(5_000_000_000), None);
        let mut lost = Pose::lost();
        lost.header.source_stamp_ns = 1_950_000_000;
        h.push(lost);
        assert_eq!(
            h.at(1_950_000_000).unwrap().heading,
            9.0,
            "an untracked pose is never used"
        );
    }

    #[test]
    fn old_poses_are_forgotten() {
        let mut h = PoseHistory::default();
        h.push(pose_at(1_000_000_000, 1.0));
        h.push(pose_at(4_000_000_000, 2.0));
        assert_eq!(h.poses.len(), 1);
    }
}
