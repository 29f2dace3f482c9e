//! The simulated participant: a step-able state machine. Each step it observes
//! the robot and the committed estimate at time t and may emit one action (a
//! push or a spoken word). It knows the target and the obstacles, and judges a
//! commitment only after watching the robot follow it for a while.
//!
//! Cycle: decide → (reaction delay) → act → wait for the commitment the cue
//! causes → watch → judge: satisfied, give up, or decide the next cue.

mod aim;
mod params;

pub use aim::{blocked, waypoint};
pub use params::{IntentPerception, ParticipantParams, Strategy};

use crate::obstacles::Circle;
use crate::speech::Word;
use hint_intent::frames::{bearing_right, wrap_pi};
use nalgebra::{Rotation2, Vector2};
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// What the participant sees at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    pub t: f64,
    pub position: Vector2<f64>,
    pub velocity: Vector2<f64>,
    pub heading: f64,
    /// The goal the robot is committed to (read exactly only with
    /// [`IntentPerception::Exact`]; otherwise the participant judges from the motion).
    pub committed_goal: usize,
    /// How many commitments the filter has made so far (ends of pushes, hints).
    pub commitments: u64,
}

/// A cue the participant gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Shove the blimp: its velocity jumps by `delta_v` (world frame, m/s).
    Push { delta_v: Vector2<f64> },
    /// Say a direction word.
    Say(Word),
    /// Point from the robot at the target: `direction` is the unit vector
    /// the arm shows, world frame (a way across the room, not the robot's left).
    Point { direction: Vector2<f64> },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParticipantPhase {
    /// Will act at `act_at`.
    Deciding { act_at: f64 },
    /// Gave a cue; waits for the commitment after `commitments_before`.
    AwaitingCommit { commitments_before: u64 },
    /// Watches the robot until `until`, then judges.
    Watching { until: f64 },
    /// The robot is going to the target.
    Satisfied,
    /// Used every allowed cue without success.
    GaveUp,
}

/// What the participant knows and is asked to do.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticipantTask {
    /// Every goal's position (the participant sees them all).
    pub goals: Vec<Vector2<f64>>,
    /// The goal the participant wants the robot to go to.
    pub target: usize,
    pub obstacles: Vec<Circle>,
    /// The participant gives at most this many cues.
    pub max_cues: u32,
}

#[derive(Debug, Clone)]
pub struct Participant {
    params: ParticipantParams,
    strategy: Strategy,
    goals: Vec<Vector2<f64>>,
    target: usize,
    obstacles: Vec<Circle>,
    max_cues: u32,
    rng: Xoshiro256PlusPlus,
    phase: ParticipantPhase,
    cues: u32,
    /// The last push went to a waypoint: the next word redirects left/right.
    redirect_pending: bool,
}

impl Participant {
    /// A participant with `task`, starting to act one reaction time after `t0`.
    pub fn new(
        params: ParticipantParams,
        strategy: Strategy,
        task: ParticipantTask,
        seed: u64,
        t0: f64,
    ) -> Self {
        let mut p = Self {
            params,
            strategy,
            goals: task.goals,
            target: task.target,
            obstacles: task.obstacles,
            max_cues: task.max_cues,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            phase: ParticipantPhase::Satisfied,
            cues: 0,
            redirect_pending: false,
        };
        p.phase = ParticipantPhase::Deciding {
            act_at: t0 + p.reaction(),
        };
        p
    }

    pub fn phase(&self) -> ParticipantPhase {
        self.phase
    }

    /// Cues given so far.
    pub fn cues(&self) -> u32 {
        self.cues
    }

    pub fn target(&self) -> usize {
        self.target
    }

    pub fn done(&self) -> bool {
        matches!(
            self.phase,
            ParticipantPhase::Satisfied | ParticipantPhase::GaveUp
        )
    }

    /// Another cue after a reaction time (or give up when none is left): for
    /// a caller that saw the last cue draw no reaction, or the robot head
    /// away after the participant was satisfied.
    pub fn cue_again(&mut self, t: f64) {
        self.phase = if self.cues >= self.max_cues {
            ParticipantPhase::GaveUp
        } else {
            ParticipantPhase::Deciding {
                act_at: t + self.reaction(),
            }
        };
    }

    /// Observe the world at `obs.t`; maybe act.
    pub fn step(&mut self, obs: &Observation) -> Option<Action> {
        match self.phase {
            ParticipantPhase::Deciding { act_at } if obs.t >= act_at => {
                let action = self.cue(obs);
                self.cues += 1;
                self.phase = ParticipantPhase::AwaitingCommit {
                    commitments_before: obs.commitments,
                };
                Some(action)
            }
            ParticipantPhase::AwaitingCommit { commitments_before }
                if obs.commitments > commitments_before =>
            {
                self.phase = ParticipantPhase::Watching {
                    until: obs.t + self.params.watch_s,
                };
                None
            }
            ParticipantPhase::Watching { until } if obs.t >= until => {
                self.phase = if self.perceived_goal(obs) == self.target {
                    ParticipantPhase::Satisfied
                } else if self.cues >= self.max_cues {
                    ParticipantPhase::GaveUp
                } else {
                    ParticipantPhase::Deciding {
                        act_at: obs.t + self.reaction(),
                    }
                };
                None
            }
            _ => None,
        }
    }

    /// The robot asked "first or second?" at `t`: the goal the participant
    /// names (always the target: a person names what they want, even when
    /// it is neither), or None if it is busy with a cue of its own, has no
    /// interaction left or is already satisfied. The answer counts as a cue; the participant then waits
    /// for its commitment like any other.
    pub fn answer(&mut self, obs: &Observation) -> Option<usize> {
        // Busy with a cue of its own (it acted since the question), done, or
        // out of interactions: no answer.
        let listening = matches!(
            self.phase,
            ParticipantPhase::Watching { .. } | ParticipantPhase::Deciding { .. }
        );
        if !listening || self.cues >= self.max_cues {
            return None;
        }
        self.cues += 1;
        self.phase = ParticipantPhase::AwaitingCommit {
            commitments_before: obs.commitments,
        };
        Some(self.target)
    }

    /// Which goal the robot seems to be going to.
    pub fn perceived_goal(&self, obs: &Observation) -> usize {
        if self.params.perception == IntentPerception::Exact {
            return obs.committed_goal;
        }
        let by = |key: &dyn Fn(&Vector2<f64>) -> f64| {
            (0..self.goals.len())
                .min_by(|&a, &b| key(&self.goals[a]).total_cmp(&key(&self.goals[b])))
                .expect("a scene has goals")
        };
        if obs.velocity.norm() < self.params.stopped_speed_mps {
            return by(&|g| (g - obs.position).norm());
        }
        let course = obs.velocity.y.atan2(obs.velocity.x);
        by(&|g| {
            let d = g - obs.position;
            wrap_pi(d.y.atan2(d.x) - course).abs()
        })
    }

    fn reaction(&mut self) -> f64 {
        let j = self.params.reaction_jitter_s;
        let spread = if j > 0.0 {
            self.rng.random_range(-j..=j)
        } else {
            0.0
        };
        (self.params.reaction_s + spread).max(0.0)
    }

    fn cue(&mut self, obs: &Observation) -> Action {
        let push = match self.strategy {
            Strategy::Push => true,
            Strategy::Voice | Strategy::Point => false,
            Strategy::Combined | Strategy::PushPoint => self.cues == 0,
        };
        if push {
            self.push(obs)
        } else if matches!(self.strategy, Strategy::PushPoint | Strategy::Point) {
            self.point(obs)
        } else {
            Action::Say(self.word(obs))
        }
    }

    /// A person points at what they want, obstacle or not: from the robot
    /// straight at the target (the reading's error is the camera's, see
    /// [`crate::pointing`]).
    fn point(&mut self, obs: &Observation) -> Action {
        self.redirect_pending = false;
        let to_target = self.goals[self.target] - obs.position;
        let direction = if to_target.norm() > 1e-9 {
            to_target.normalize()
        } else {
            Vector2::new(obs.heading.cos(), obs.heading.sin())
        };
        Action::Point { direction }
    }

    fn target_blocked(&self, from: Vector2<f64>) -> bool {
        blocked(
            &self.obstacles,
            from,
            self.goals[self.target],
            self.params.clearance_m,
        )
    }

    fn push(&mut self, obs: &Observation) -> Action {
        let p = self.params;
        let mut aim = self.goals[self.target];
        if self.target_blocked(obs.position) {
            let wp = waypoint(
                &mut self.rng,
                &self.goals,
                self.target,
                &self.obstacles,
                obs.position,
                p.clearance_m,
                p.waypoint_tie_fraction,
            );
            if let Some(w) = wp {
                aim = self.goals[w];
                self.redirect_pending = true;
            }
        }
        let to_aim = aim - obs.position;
        let dir = if to_aim.norm() > 1e-9 {
            to_aim.normalize()
        } else {
            Vector2::new(obs.heading.cos(), obs.heading.sin())
        };
        let sd = match self.strategy {
            Strategy::Combined | Strategy::PushPoint => p.coarse_push_sd_deg,
            Strategy::Push | Strategy::Voice | Strategy::Point => p.push_direction_sd_deg,
        };
        let noise = gaussian(&mut self.rng, sd.to_radians());
        let dir = Rotation2::new(noise) * dir;
        let s = p.push_speed_spread_mps;
        let speed = p.push_speed_mps
            + if s > 0.0 {
                self.rng.random_range(-s..=s)
            } else {
                0.0
            };
        Action::Push {
            delta_v: dir * speed.max(0.0) - obs.velocity * p.catch_fraction,
        }
    }

    fn word(&mut self, obs: &Observation) -> Word {
        let judged = bearing_right(obs.position, obs.heading, self.goals[self.target])
            + gaussian(
                &mut self.rng,
                self.params.bearing_judgement_sd_deg.to_radians(),
            );
        let judged = wrap_pi(judged);
        let word = if self.redirect_pending || self.target_blocked(obs.position) {
            self.redirect_pending = false;
            Word::side_of(judged)
        } else {
            Word::for_bearing(judged)
        };
        let slip = self.params.left_right_slip_rate;
        match word {
            Word::Left if slip > 0.0 && self.rng.random::<f64>() < slip => Word::Right,
            Word::Right if slip > 0.0 && self.rng.random::<f64>() < slip => Word::Left,
            w => w,
        }
    }
}

fn gaussian<R: Rng + ?Sized>(rng: &mut R, sd: f64) -> f64 {
    if sd > 0.0 {
        Normal::new(0.0, sd).expect("sd > 0").sample(rng)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests;
