//! One participant session on the bus: trials one after another.

use crate::answer::{Answering, Reply};
use crate::camera::PointingHand;
use crate::person::{Person, PersonRules};
use crate::trial::{Deed, RestWatch, TrialRun};
use anyhow::Result;
use hint_bus::{Bus, TopicPublisher, TopicSubscriber};
use hint_msgs::{
    topics, BlimpId, DirectionalHint, Estimate, HintSource, Impulse, Label, NamedGoal, Pose,
    Question,
};
use hint_sim::participant::ParticipantTask;
use hint_sim::{LabScene, Observation, Participant, Recognizer, SimConfig, Strategy, Word};
use nalgebra::Vector2;
use serde::Serialize;
use std::collections::VecDeque;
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
    /// What the person does when a cue draws nothing.
    pub rules: PersonRules,
}

/// What one trial came to.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub trial: u64,
    pub blimp: String,
    pub target: String,
    pub interactions: u32,
    /// Of those, cues given again because one drew nothing or the blimp went elsewhere.
    pub retries: u32,
    pub committed: String,
    pub reached: bool,
    /// The blimp stood at the target, committed to it, before any cue.
    pub already_there: bool,
    /// Every allowed cue was used without the blimp going there.
    pub gave_up: bool,
    pub seconds: f64,
    /// When the trial began, s since the session opened.
    pub started_s: f64,
}

impl Outcome {
    pub fn line(&self) -> String {
        format!(
            "trial {}: blimp {} · target {} · {} interaction{} · committed {} · {} after {:.1} s",
            self.trial + 1,
            self.blimp,
            self.target,
            self.interactions,
            if self.interactions == 1 { "" } else { "s" },
            self.committed,
            if self.already_there {
                "already there (nothing to do)"
            } else if self.reached {
                "reached"
            } else if self.gave_up {
                "NOT reached (gave up)"
            } else {
                "NOT reached"
            },
            self.seconds
        )
    }
}

/// One blimp as the participant sees and touches it.
struct Lane {
    id: BlimpId,
    poses: TopicSubscriber<Pose>,
    estimates: TopicSubscriber<Estimate>,
    impulses: TopicPublisher<Impulse>,
    pose: Option<Pose>,
    /// The poses looked at over the last few seconds, with the session time
    /// of the look: a word is said in the frame of the pose seen then.
    seen: VecDeque<(f64, Pose)>,
    estimate: Option<Estimate>,
}

impl Lane {
    /// How long `seen` reaches back (s): past the recognizer's delay.
    const SEEN_S: f64 = 5.0;

    /// The pose last looked at by time `t`, else the oldest one kept.
    fn pose_seen_at(&self, t: f64) -> Option<Pose> {
        self.seen
            .iter()
            .rev()
            .find(|(at, _)| *at <= t)
            .or(self.seen.front())
            .map(|(_, p)| *p)
    }
}

pub struct Session {
    lab: LabScene,
    sim: SimConfig,
    plan: TrialPlan,
    bus: Bus,
    lanes: Vec<Lane>,
    /// Whether the lab has several blimps: then the participant names the
    /// blimp when it turns to speak to another one ("two, go left").
    several: bool,
    /// The blimp spoken to last: later cues to it need no name, as
    /// `hint-attention` keeps the named blimp.
    spoken_to: Option<usize>,
    /// Every blimp's questions (lab-wide), and the answers.
    questions: TopicSubscriber<Question>,
    answers: TopicPublisher<NamedGoal>,
    next_answer_id: u64,
    hints: TopicPublisher<DirectionalHint>,
    next_hint_id: u64,
    clock: Instant,
    /// The hand in front of the gesture camera (pointing strategies only).
    hand: Option<PointingHand>,
}

/// The participant looks and acts at this rate.
const TICK: Duration = Duration::from_millis(20);

impl Session {
    /// `blimps`: the lab's blimps in roster order; empty for the one blimp
    /// of the bus (`--blimp` / $HINT_BLIMP / "one").
    pub fn open(
        bus: Bus,
        lab: LabScene,
        sim: SimConfig,
        plan: TrialPlan,
        blimps: &[BlimpId],
        hand: Option<PointingHand>,
    ) -> Result<Self> {
        let ids = if blimps.is_empty() {
            vec![bus.blimp().clone()]
        } else {
            blimps.to_vec()
        };
        let mut lanes = Vec::new();
        for id in ids {
            lanes.push(Lane {
                poses: bus.subscriber_for(&topics::POSE, &id)?,
                estimates: bus.subscriber_for(&topics::ESTIMATE, &id)?,
                impulses: bus.publisher_for(&topics::SIM_IMPULSE, &id)?,
                id,
                pose: None,
                seen: VecDeque::new(),
                estimate: None,
            });
        }
        Ok(Self {
            hints: bus.publisher(&topics::DIRECTIONAL_HINT)?,
            questions: bus.subscriber(&topics::QUESTION)?,
            answers: bus.publisher(&topics::NAMED_GOAL)?,
            next_answer_id: 1,
            several: lanes.len() > 1,
            spoken_to: None,
            lanes,
            bus,
            lab,
            sim,
            plan,
            next_hint_id: 1,
            clock: Instant::now(),
            hand,
        })
    }

    fn now(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    /// Wait one tick and take each blimp's newest pose and estimate; false on SIGTERM.
    fn look(&mut self) -> Result<bool> {
        if self.bus.node().wait(TICK).is_err() {
            return Ok(false);
        }
        let now = self.now();
        for lane in &mut self.lanes {
            if let Some(p) = lane.poses.latest()? {
                lane.pose = Some(p);
                lane.seen.push_back((now, p));
                while lane
                    .seen
                    .front()
                    .is_some_and(|(at, _)| now - at > Lane::SEEN_S)
                {
                    lane.seen.pop_front();
                }
            }
            if let Some(e) = lane.estimates.latest()? {
                lane.estimate = Some(e);
            }
        }
        self.bus.maintain();
        if let Some(hand) = self.hand.as_mut() {
            hand.tick(now);
        }
        Ok(true)
    }

    fn observation(&self, lane: usize) -> Option<Observation> {
        let lane = &self.lanes[lane];
        let p = lane.pose.filter(|p| p.is_tracked())?;
        let e = lane.estimate?;
        Some(Observation {
            t: self.now(),
            position: Vector2::new(p.position[0], p.position[1]),
            velocity: Vector2::new(p.velocity[0], p.velocity[1]),
            heading: p.heading,
            committed_goal: e.committed.goal as usize,
            commitments: e.commitments,
        })
    }

    /// How the next trials are cued.
    pub fn set_strategy(&mut self, strategy: Strategy) {
        self.plan.strategy = strategy;
    }

    /// Where blimp `lane` is now, if tracked.
    pub fn position(&self, lane: usize) -> Option<Vector2<f64>> {
        let p = self.lanes[lane].pose.filter(|p| p.is_tracked())?;
        Some(Vector2::new(p.position[0], p.position[1]))
    }

    /// Watch for `seconds` (false on SIGTERM).
    pub fn watch(&mut self, seconds: f64) -> Result<bool> {
        let until = self.now() + seconds;
        while self.now() < until {
            if !self.look()? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn say(&mut self, lane: usize, word: Word, said_at: f64) -> Result<()> {
        let Some(p) = self.lanes[lane].pose_seen_at(said_at) else {
            return Ok(());
        };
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
        let id = &self.lanes[lane].id;
        hint = hint.with_pose_of(id);
        let named = self.several && self.spoken_to != Some(lane);
        if named {
            hint = hint.addressed_to(id);
        }
        self.spoken_to = Some(lane);
        self.next_hint_id += 1;
        self.hints.publish(hint)?;
        info!(?word, blimp = %id, named, "said");
        Ok(())
    }

    /// The newest question for blimp `lane` asked since the last look, if
    /// any (another blimp's, or one older than a few seconds, is not this
    /// trial's).
    fn question_for(&mut self, lane: usize) -> Result<Option<Question>> {
        let mut newest = None;
        while let Some(q) = self.questions.receive()? {
            let age_s = hint_msgs::monotonic_ns().saturating_sub(q.header.stamp_ns) as f64 * 1e-9;
            if q.blimp.as_str().ok() == Some(self.lanes[lane].id.as_str()) && age_s < 5.0 {
                newest = Some(q);
            }
        }
        Ok(newest)
    }

    /// Publish the answer, named by its scene name, addressed to the blimp
    /// that asked; one line for the run's output.
    fn reply(&mut self, reply: Reply) -> Result<()> {
        let goals = &self.lab.scene.goals;
        match reply {
            Reply::NoAnswer(q) => {
                println!(
                    "  asked {:?} · no answer (busy with a cue of its own)",
                    q.text()
                );
            }
            Reply::Answer(a) => {
                let heard = goals[a.heard].name.as_str();
                let msg = NamedGoal::new(
                    HintSource::Voice,
                    Label::new("decoder", "sim-voice")?,
                    self.next_answer_id,
                    heard,
                    1.0,
                )?
                .answering(&a.question);
                self.next_answer_id += 1;
                self.answers.publish(msg)?;
                let said = goals[a.said].name.as_str();
                let misheard = if a.heard == a.said {
                    String::new()
                } else {
                    format!(" (heard {heard})")
                };
                info!(question = a.question.question_id, said, heard, "answered");
                println!(
                    "  asked {:?} · answered {said}{misheard}",
                    a.question.text()
                );
            }
        }
        Ok(())
    }

    /// One trial: cue until satisfied (cueing again when a cue draws nothing
    /// or the blimp heads elsewhere, up to the limit), then watch the blimp
    /// arrive. None if asked to stop.
    pub fn run_trial(&mut self, trial: u64, lane: usize, target: usize) -> Result<Option<Outcome>> {
        // Wait for the lab to be up (a pose and an estimate), then for the
        // blimp to come to rest from the last trial, as a person would.
        let mut rest = RestWatch::new();
        loop {
            let at_rest = self
                .observation(lane)
                .is_some_and(|o| rest.done(o.t, o.velocity.norm()));
            if at_rest {
                break;
            }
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
        let inner = Participant::new(self.sim.participant, self.plan.strategy, task, seed, t0);
        let rules = PersonRules {
            reach_m: self.plan.reach_m,
            ..self.plan.rules
        };
        let person = Person::new(inner, rules, goals[target]);
        let recognizer = Recognizer::new(self.sim.speech, self.plan.seed ^ (trial << 32));
        let mut run = TrialRun::new(
            person,
            recognizer,
            target,
            goals[target],
            self.plan.reach_m,
            self.plan.timeout_s,
            t0,
        );
        let mut deeds = Vec::new();
        let mut answering = Answering::new(self.sim.participant.reaction_s, goals.len());
        self.question_for(lane)?; // asked before this trial began: not for it
        info!(trial = trial + 1, blimp = %self.lanes[lane].id,
            target = %self.lab.scene.goals[target].name, "trial started");
        loop {
            if !self.look()? {
                return Ok(None);
            }
            let Some(obs) = self.observation(lane) else {
                continue;
            };
            if let Some(q) = self.question_for(lane)? {
                answering.asked(obs.t, q);
            }
            if let Some(reply) = run.answer(&obs, &mut answering) {
                self.reply(reply)?;
            }
            let end = run.tick(&obs, &mut deeds);
            for deed in deeds.drain(..) {
                match deed {
                    Deed::Shove(delta_v) => {
                        info!(delta_v = ?delta_v, speed = delta_v.norm(), blimp = %self.lanes[lane].id, "shove");
                        self.lanes[lane]
                            .impulses
                            .publish(Impulse::new([delta_v.x, delta_v.y]))?;
                    }
                    Deed::Say { word, said_at } => self.say(lane, word, said_at)?,
                    Deed::Point(direction) => {
                        let now = self.now();
                        let hand = self.hand.as_mut().ok_or_else(|| {
                            anyhow::anyhow!("a pointing strategy without --camera")
                        })?;
                        hand.point(now, direction);
                    }
                }
            }
            if let Some(end) = end {
                return Ok(Some(Outcome {
                    trial,
                    blimp: self.lanes[lane].id.to_string(),
                    target: self.lab.scene.goals[target].name.clone(),
                    interactions: end.cues,
                    retries: end.retries,
                    committed: self.lab.scene.goals[end.committed_goal].name.clone(),
                    reached: end.reached,
                    already_there: end.already_there,
                    gave_up: end.gave_up,
                    seconds: end.seconds,
                    started_s: t0,
                }));
            }
        }
    }
}
