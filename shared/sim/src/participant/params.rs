//! Every number of the participant model, with its default and why.

use serde::{Deserialize, Serialize};

/// How the participant cues the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Only pushes.
    Push,
    /// Only spoken directions.
    Voice,
    /// A push first for the coarse direction, then spoken directions to pick
    /// among the goals that way (the two-stage use the paper's participants reported).
    Combined,
    /// A push first for the coarse direction, then pointing from the blimp
    /// at the target (read by a camera and `hint-gesture`). Not in the paper.
    #[serde(rename = "push+point")]
    PushPoint,
    /// Only pointing. Not in the paper.
    Point,
}

impl Strategy {
    /// The paper's three.
    pub const ALL: [Strategy; 3] = [Strategy::Push, Strategy::Voice, Strategy::Combined];

    pub fn name(self) -> &'static str {
        match self {
            Strategy::Push => "push",
            Strategy::Voice => "voice",
            Strategy::Combined => "combined",
            Strategy::PushPoint => "push+point",
            Strategy::Point => "point",
        }
    }
}

/// How the participant tells which goal the robot is committed to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntentPerception {
    /// From the robot's motion at the end of the watch, as a person does: the
    /// goal its velocity points at most nearly (the goal it sits on, if stopped).
    #[default]
    Motion,
    /// The committed goal exactly (an upper bound: a display showing it).
    Exact,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticipantParams {
    /// Mean delay from deciding to act until the cue starts, s (a considered
    /// action, not a startle reflex: most of a second).
    pub reaction_s: f64,
    /// Half-width of the uniform spread around `reaction_s`, s.
    pub reaction_jitter_s: f64,
    /// How long the participant watches the robot follow a new commitment
    /// before judging it, s.
    pub watch_s: f64,
    /// Standard deviation of the push direction around the aim, degrees
    /// (a hand shove at a floating envelope is a coarse gesture: a few tens of degrees).
    pub push_direction_sd_deg: f64,
    /// Standard deviation of the push direction in the two-stage (combined)
    /// use, degrees: a person who means to name the goal next only shoves the
    /// blimp the right way, not at the goal.
    pub coarse_push_sd_deg: f64,
    /// Mean speed a push gives the blimp, m/s.
    pub push_speed_mps: f64,
    /// Half-width of the uniform spread of the push speed, m/s.
    pub push_speed_spread_mps: f64,
    /// Fraction of the blimp's own velocity the hand cancels before pushing
    /// (1: the person catches the blimp, then shoves it; 0: shoves on top of its motion).
    pub catch_fraction: f64,
    /// Standard deviation of the participant's judgement of the target's
    /// bearing from the robot's heading, degrees (a blimp's envelope is nearly
    /// symmetric, so its heading is hard to read; affects words near sector edges).
    pub bearing_judgement_sd_deg: f64,
    /// Probability that a spoken "left" or "right" comes out as the other side
    /// (the well-known left/right slip, worse when the robot faces the speaker).
    pub left_right_slip_rate: f64,
    /// The straight line to the target counts as blocked if it passes within
    /// this distance of an obstacle's edge, m (the blimp's size plus a margin).
    pub clearance_m: f64,
    /// How the robot's commitment is perceived: `motion` (default) or `exact`.
    pub perception: IntentPerception,
    /// Below this speed the robot counts as stopped, m/s.
    pub stopped_speed_mps: f64,
    /// Waypoints whose detour is within this fraction of the shortest are
    /// equally good, and one is picked at random.
    pub waypoint_tie_fraction: f64,
}

impl Default for ParticipantParams {
    fn default() -> Self {
        Self {
            reaction_s: 0.8,
            reaction_jitter_s: 0.3,
            watch_s: 3.0,
            push_direction_sd_deg: 30.0,
            coarse_push_sd_deg: 30.0,
            push_speed_mps: 0.4,
            push_speed_spread_mps: 0.15,
            catch_fraction: 1.0,
            bearing_judgement_sd_deg: 20.0,
            left_right_slip_rate: 0.05,
            clearance_m: 0.35,
            perception: IntentPerception::Motion,
            stopped_speed_mps: 0.05,
            waypoint_tie_fraction: 0.1,
        }
    }
}
