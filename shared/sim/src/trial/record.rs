//! What a trial leaves behind: every cue and what the filter made of it.

use super::TrialSetup;
use crate::mocap::MocapSample;
use crate::obstacles::Collision;
use crate::participant::{ParticipantPhase, Strategy};
use crate::speech::Word;
use hint_intent::{IntentFilter, Shape};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum CueKind {
    Push {
        delta_v: [f64; 2],
    },
    Say {
        said: Word,
        decoded: Word,
    },
    /// A pointing hand: the direction pointed (world frame, from the robot
    /// at the target) and the one the camera read.
    Point {
        pointed: [f64; 2],
        read: [f64; 2],
    },
    /// The answer to the robot's question "`asked[0]` or `asked[1]`?": the
    /// goal named and the goal the recognizer heard.
    Answer {
        asked: [usize; 2],
        said: usize,
        heard: usize,
    },
}

/// A committed LDS shape in the units people read: degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShapeRecord {
    pub theta1_deg: f64,
    pub theta2_deg: f64,
    pub r: f64,
}

impl From<Shape> for ShapeRecord {
    fn from(s: Shape) -> Self {
        Self {
            theta1_deg: s.theta1.to_degrees(),
            theta2_deg: s.theta2.to_degrees(),
            r: s.r,
        }
    }
}

impl ShapeRecord {
    pub fn shape(&self) -> Shape {
        Shape {
            theta1: self.theta1_deg.to_radians(),
            theta2: self.theta2_deg.to_radians(),
            r: self.r,
        }
    }
}

/// One cue: when it was given and the commitment it led to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CueRecord {
    pub t_given: f64,
    pub cue: CueKind,
    /// When the filter committed after it (end of the push window, decode time of a word).
    pub t_committed: Option<f64>,
    /// Mocap pose at that time: x, y, heading (degrees).
    pub pose_at_commit: Option<[f64; 3]>,
    /// The pose a directional cue was read in, x, y, heading (degrees): a
    /// word's when it was said, a pointing hand's when it was read.
    #[serde(default)]
    pub read_in: Option<[f64; 3]>,
    pub committed_goal: Option<usize>,
    pub committed_shape: Option<ShapeRecord>,
    /// P(goal) after the cue.
    pub posterior: Vec<f64>,
    pub varsigma: Option<f64>,
}

impl CueRecord {
    pub(super) fn given(t: f64, cue: CueKind) -> Self {
        Self {
            t_given: t,
            cue,
            t_committed: None,
            pose_at_commit: None,
            read_in: None,
            committed_goal: None,
            committed_shape: None,
            posterior: Vec::new(),
            varsigma: None,
        }
    }

    pub(super) fn commit(&mut self, pose: &MocapSample, filter: &IntentFilter) {
        let e = filter.committed();
        self.t_committed = Some(pose.t);
        self.pose_at_commit = Some(pose_record(pose));
        self.committed_goal = Some(e.goal);
        self.committed_shape = Some(e.shape.into());
        self.posterior = filter.posterior().to_vec();
        self.varsigma = Some(filter.varsigma());
    }
}

/// x, y, heading (degrees).
pub(super) fn pose_record(pose: &MocapSample) -> [f64; 3] {
    [pose.position.x, pose.position.y, pose.heading.to_degrees()]
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub seed: u64,
    pub strategy: Strategy,
    pub target: usize,
    /// The filter committed to the target after cue number `cues_to_success` (1-based).
    pub success: bool,
    pub cues_to_success: Option<u32>,
    pub cues_given: u32,
    pub gave_up: bool,
    pub cues: Vec<CueRecord>,
    pub collisions: Vec<Collision>,
    /// First time the blimp was within the arrival radius of the target, s.
    pub reached_target_at: Option<f64>,
    pub duration_s: f64,
    pub final_goal: usize,
    pub final_shape: ShapeRecord,
    /// Questions the robot asked (the answers are among the cues).
    #[serde(default)]
    pub questions: u32,
    /// [t, x, y] of the true position, if recorded.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trajectory: Vec<[f64; 3]>,
}

impl TrialRecord {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn finish(
        setup: &TrialSetup,
        phase: ParticipantPhase,
        cues: Vec<CueRecord>,
        collisions: Vec<Collision>,
        reached_target_at: Option<f64>,
        t: f64,
        filter: &IntentFilter,
        trajectory: Vec<[f64; 3]>,
        questions: u32,
    ) -> Self {
        let first_hit = cues
            .iter()
            .position(|c| c.committed_goal == Some(setup.target))
            .map(|i| i as u32 + 1)
            .filter(|&n| n <= setup.max_cues);
        Self {
            seed: setup.seed,
            strategy: setup.strategy,
            target: setup.target,
            success: first_hit.is_some(),
            cues_to_success: first_hit,
            cues_given: cues.len() as u32,
            gave_up: phase == ParticipantPhase::GaveUp,
            cues,
            collisions,
            reached_target_at,
            duration_s: t,
            final_goal: filter.committed().goal,
            final_shape: filter.committed().shape.into(),
            questions,
            trajectory,
        }
    }

    /// Experiment 2's success: committed to the target, reached it, never touched an obstacle.
    pub fn reached_cleanly(&self) -> bool {
        self.success && self.reached_target_at.is_some() && self.collisions.is_empty()
    }
}
