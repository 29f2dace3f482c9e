//! One participant session on the bus: trials one after another.

use anyhow::{Context, Result};
use hint_bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
use hint_msgs::{topics, DirectionalHint, Estimate, HintSource, Impulse, Label, Pose};
use hint_sim::participant::ParticipantTask;
use hint_sim::{
    Action, LabScene, Observation, Participant, ParticipantPhase, Recognizer, SimConfig, Strategy,
    Word,
};
use nalgebra::Vector2;
use serde::Serialize;
use std::time::{Duration, Instant};
use tracing::info;

/// How each trial is run.
#[derive(Debug, Clone, Copy)]
pub struct TrialPlan {
    pub strategy: Strategy,
    pub max_cues: u32,
    pub timeout_s: f64,
    pub reach_m: f64,
    pub seed: u64,
}

/// What one trial came to.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub trial: u64,
    pub target: String,
    pub interactions: u32,
    pub committed: String,
    pub reached: bool,
    pub seconds: f64,
}

impl Outcome {
    pub fn line(&self) -> String {
        format!(
            "trial {}: target {} · {} interactions · committed {} · {} after {:.1} s",
            self.trial + 1,
            self.target,
            self.interactions,
            self.committed,
            if self.reached {
                "reached"
            } else {
                "NOT reached"
            },
            self.seconds
        )
    }
}

pub struct Session {
    lab: LabScene,
    sim: SimConfig,
    plan: TrialPlan,
    bus: Bus,
    poses: TopicSubscriber<Pose>,
    estimates: TopicSubscriber<Estimate>,
    impulses: TopicPublisher<Impulse>,
    hints: TopicPublisher<DirectionalHint>,
    pose: Option<Pose>,
    estimate: Option<Estimate>,
    next_hint_id: u64,
    clock: Instant,
}

/// The participant looks and acts at this rate.
const TICK: Duration = Duration::from_millis(20);

impl Session {
    pub fn open(
        lab: LabScene,
        sim: SimConfig,
        plan: TrialPlan,
        domain: Option<&str>,
    ) -> Result<Self> {
        let bus =
            Bus::open(&BusConfig::new("hint-participant", domain)).context("opening the bus")?;
        Ok(Self {
            poses: bus.subscriber(&topics::POSE)?,
            estimates: bus.subscriber(&topics::ESTIMATE)?,
            impulses: bus.publisher(&topics::SIM_IMPULSE)?,
            hints: bus.publisher(&topics::DIRECTIONAL_HINT)?,
            bus,
            lab,
            sim,
            plan,
            pose: None,
            estimate: None,
            next_hint_id: 1,
            clock: Instant::now(),
        })
    }

    fn now(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    /// Wait one tick and take the newest pose and estimate; false on SIGTERM.
    fn look(&mut self) -> Result<bool> {
        if self.bus.node().wait(TICK).is_err() {
            return Ok(false);
        }
        if let Some(p) = self.poses.latest()? {
            self.pose = Some(p);
        }
        if let Some(e) = self.estimates.latest()? {
            self.estimate = Some(e);
        }
        self.bus.maintain();
        Ok(true)
    }

    fn observation(&self) -> Option<Observation> {
        let p = self.pose.filter(|p| p.is_tracked())?;
        let e = self.estimate?;
        Some(Observation {
            t: self.now(),
            position: Vector2::new(p.position[0], p.position[1]),
            velocity: Vector2::new(p.velocity[0], p.velocity[1]),
            heading: p.heading,
            committed_goal: e.committed.goal as usize,
            commitments: e.commitments,
        })
    }

    fn say(&mut self, word: Word) -> Result<()> {
        let Some(p) = self.pose else { return Ok(()) };
        let d = word.command_direction();
        let mut hint = DirectionalHint::new(
            HintSource::Voice,
            Label::new("decoder", "sim-voice")?,
            self.next_hint_id,
            [d.x, d.y],
            [p.position[0], p.position[1]],
            p.heading,
            1.0,
        );
        hint.header.source_stamp_ns = p.header.stamp_ns;
        self.next_hint_id += 1;
        self.hints.publish(hint)?;
        info!(?word, "said");
        Ok(())
    }

    /// One trial: cue until satisfied (or out of cues), then watch the blimp
    /// arrive. None if asked to stop.
    pub fn run_trial(&mut self, trial: u64, target: usize) -> Result<Option<Outcome>> {
        // Wait for the lab to be up: a pose and an estimate.
        while self.observation().is_none() {
            if !self.look()? {
                return Ok(None);
            }
        }
        let t0 = self.now();
        let goals = self.lab.goal_positions();
        let task = ParticipantTask {
            goals: goals.clone(),
            target,
            obstacles: self.lab.obstacles.clone(),
            max_cues: self.plan.max_cues,
        };
        let seed = self.plan.seed.wrapping_mul(1_000_003).wrapping_add(trial);
        let mut person = Participant::new(self.sim.participant, self.plan.strategy, task, seed, t0);
        let mut recognizer = Recognizer::new(self.sim.speech, self.plan.seed ^ (trial << 32));
        let mut pending: Option<(f64, Word)> = None;
        info!(trial = trial + 1, target = %self.lab.scene.goals[target].name, "trial started");
        loop {
            if !self.look()? {
                return Ok(None);
            }
            let Some(obs) = self.observation() else {
                continue;
            };
            let t = obs.t;
            if let Some(action) = person.step(&obs) {
                match action {
                    Action::Push { delta_v } => {
                        info!(delta_v = ?delta_v, "shove");
                        self.impulses
                            .publish(Impulse::new([delta_v.x, delta_v.y]))?;
                    }
                    Action::Say(word) => {
                        pending = Some((t + recognizer.latency(), recognizer.decode(word)));
                    }
                }
            }
            if let Some((at, word)) = pending {
                if t >= at {
                    self.say(word)?;
                    pending = None;
                }
            }
            let reached = (obs.position - goals[target]).norm() <= self.plan.reach_m;
            let timed_out = t - t0 > self.plan.timeout_s;
            let gave_up = person.phase() == ParticipantPhase::GaveUp;
            if reached || timed_out || gave_up {
                return Ok(Some(Outcome {
                    trial,
                    target: self.lab.scene.goals[target].name.clone(),
                    interactions: person.cues(),
                    committed: self.lab.scene.goals[obs.committed_goal].name.clone(),
                    reached,
                    seconds: t - t0,
                }));
            }
        }
    }
}
