//! One trial in-process: blimp, mocap, participant, recognizer and the intent
//! filter stepped together on the mocap clock, the filter fed exactly as the
//! live system feeds it — a push window's mocap samples in increments at the
//! filter's step rate (the last one marked), a spoken hint at its decode time
//! with the pose the mocap reports then.

mod record;

pub use record::{CueKind, CueRecord, ShapeRecord, TrialRecord};

use crate::autopilot;
use crate::blimp::{Blimp, Drive};
use crate::config::SimConfig;
use crate::mocap::{Mocap, MocapSample};
use crate::obstacles::{Circle, ContactTracker};
use crate::participant::{
    Action, Observation, Participant, ParticipantPhase, ParticipantTask, Strategy,
};
use crate::pointing::GestureReader;
use crate::seeds::{derive, stream};
use crate::speech::{Recognizer, Word};
use hint_intent::{
    DirectionalHint, EvidenceError, FilterError, FilterParams, HintSource, IntentFilter, NamedGoal,
    PushIncrement, Question, QuestionAsker, QuestionPolicy, Scene, NAME_CONFUSION,
};
use nalgebra::Vector2;
use thiserror::Error;

/// Everything one trial needs.
#[derive(Debug, Clone)]
pub struct TrialSetup {
    /// The filter's scene: goal positions and the prior.
    pub scene: Scene,
    pub obstacles: Vec<Circle>,
    pub start_position: Vector2<f64>,
    /// Radians, CCW from +x.
    pub start_heading: f64,
    pub filter: FilterParams,
    /// Mocap rate f_m, Hz; the filter's `window_samples` is τ·f_m at this rate.
    pub mocap_rate_hz: f64,
    /// The filter's step rate, Hz (a push increment every f_m / rate samples).
    pub filter_rate_hz: f64,
    pub sim: SimConfig,
    pub strategy: Strategy,
    pub target: usize,
    /// The participant gives at most this many cues.
    pub max_cues: u32,
    /// The trial's own seed; filter, participant, mocap and recognizer streams derive from it.
    pub seed: u64,
    pub time_limit_s: f64,
    /// Once satisfied, keep flying until the blimp reaches the target (Experiment 2).
    pub fly_to_arrival: bool,
    /// Record the true position every this many mocap samples (0: none).
    pub trajectory_every: usize,
    /// The robot asks "shelf or lamp?" when two goals are close (None: never).
    pub questions: Option<QuestionPolicy>,
}

/// How long the robot takes to say "shelf or lamp?", s.
pub const QUESTION_SPEECH_S: f64 = 1.5;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrialError {
    #[error("building the filter: {0}")]
    Filter(#[from] FilterError),
    #[error("the filter refused simulated evidence: {0}")]
    Evidence(#[from] EvidenceError),
    #[error("target {target} is not a goal of a {goals}-goal scene")]
    BadTarget { target: usize, goals: usize },
    #[error("mocap rate {mocap_hz} Hz / filter rate {filter_hz} Hz must be a whole number of samples >= 1")]
    BadRates { mocap_hz: f64, filter_hz: f64 },
}

/// An open push window: the samples gathered since its start.
struct PushWindow {
    cue: usize,
    taken: usize,
    positions: Vec<Vector2<f64>>,
    velocities: Vec<Vector2<f64>>,
}

struct PendingHint {
    cue: usize,
    decode_at: f64,
    word: Word,
    /// The mocap pose when the word was said: the frame the person judged
    /// it in, as hint-voice stamps a cue with the pose at the utterance.
    said_from: MocapSample,
}

/// A pointing hand, read by the camera as `read` (world frame) once held.
struct PendingPoint {
    cue: usize,
    read_at: f64,
    read: Vector2<f64>,
}

/// A question asked, waiting for the participant to answer at `answer_at`.
struct PendingQuestion {
    answer_at: f64,
    question: Question,
}

/// The robot's questions in a trial: the policy, the one waiting for its
/// answer, and how many were asked.
struct Questions {
    asker: Option<QuestionAsker>,
    pending: Option<PendingQuestion>,
    asked: u32,
    /// From the decision to ask to the participant's answer: the robot says
    /// the question, the participant reacts.
    answer_delay_s: f64,
}

impl Questions {
    /// After a commitment at `t`: maybe ask.
    fn consider(&mut self, t: f64, filter: &IntentFilter) {
        if let Some(q) = self.asker.as_mut().and_then(|a| a.after_cue(t, filter)) {
            self.asked += 1;
            self.pending = Some(PendingQuestion {
                answer_at: t + self.answer_delay_s,
                question: q,
            });
        }
    }
}

/// An answer said, reaching the filter at `decode_at` as the goal heard.
struct PendingName {
    cue: usize,
    decode_at: f64,
    heard: usize,
}

/// What the participant sees at `t`.
fn observe(t: f64, blimp: &Blimp, filter: &IntentFilter, commitments: u64) -> Observation {
    Observation {
        t,
        position: blimp.position,
        velocity: blimp.velocity,
        heading: blimp.heading,
        committed_goal: filter.committed().goal,
        commitments,
    }
}

pub fn run_trial(setup: &TrialSetup) -> Result<TrialRecord, TrialError> {
    let mut world = World::new(setup)?;
    world.run_leg(setup, 0)
}

/// What lasts from one task to the next in a session: the filter's belief,
/// the blimp where it stopped, the mocap's and the recognizer's streams and
/// the mocap clock. A single trial is a session of one task.
pub(crate) struct World {
    pub(crate) filter: IntentFilter,
    pub(crate) blimp: Blimp,
    mocap: Mocap,
    recognizer: Recognizer,
    reader: GestureReader,
    tick: u64,
    pose: MocapSample,
    /// Commitments so far; a participant only counts those after its own cue.
    commitments: u64,
    /// Mocap samples per push increment, and per push window.
    per_increment: usize,
    window_len: usize,
}

impl World {
    pub(crate) fn new(setup: &TrialSetup) -> Result<Self, TrialError> {
        let per_step = setup.mocap_rate_hz / setup.filter_rate_hz;
        if !(per_step >= 1.0 && (per_step - per_step.round()).abs() < 1e-9) {
            return Err(TrialError::BadRates {
                mocap_hz: setup.mocap_rate_hz,
                filter_hz: setup.filter_rate_hz,
            });
        }
        let seed = |s| derive(setup.seed, 0, s);
        let filter = IntentFilter::new(setup.scene.clone(), setup.filter, seed(stream::FILTER))?;
        let mut mocap = Mocap::new(setup.sim.mocap, seed(stream::MOCAP));
        let recognizer = Recognizer::new(setup.sim.speech, seed(stream::SPEECH));
        let reader = GestureReader::new(setup.sim.pointing, seed(stream::POINTING));
        let blimp = Blimp::at_rest(setup.start_position, setup.start_heading);
        let pose = mocap.sample(0.0, &blimp);
        Ok(Self {
            filter,
            blimp,
            mocap,
            recognizer,
            reader,
            tick: 0,
            pose,
            commitments: 0,
            per_increment: per_step.round() as usize,
            window_len: setup.filter.window_samples.round().max(1.0) as usize,
        })
    }

    /// The mocap clock at `mocap_rate_hz`, s.
    pub(crate) fn t(&self, mocap_rate_hz: f64) -> f64 {
        self.tick as f64 * (1.0 / mocap_rate_hz)
    }

    /// One task: `setup.target` with a participant of its own (seeded by
    /// `leg`), from wherever the blimp and the belief are, until the
    /// participant is done (and, with `fly_to_arrival`, the blimp there) or
    /// `setup.time_limit_s` from the task's start. The record's durations
    /// (`duration_s`, `reached_target_at`) are from the task's start; its
    /// cue times are the mocap clock's.
    pub(crate) fn run_leg(
        &mut self,
        setup: &TrialSetup,
        leg: u64,
    ) -> Result<TrialRecord, TrialError> {
        let k = setup.scene.len();
        if setup.target >= k {
            return Err(TrialError::BadTarget {
                target: setup.target,
                goals: k,
            });
        }
        let (per_increment, window_len) = (self.per_increment, self.window_len);
        let sim = &setup.sim;
        let goals: Vec<Vector2<f64>> = setup.scene.goals.iter().map(|g| g.position).collect();
        let target_pos = goals[setup.target];
        let dt = 1.0 / setup.mocap_rate_hz;
        let t0 = self.tick as f64 * dt;

        let mut participant = Participant::new(
            sim.participant,
            setup.strategy,
            ParticipantTask {
                goals: goals.clone(),
                target: setup.target,
                obstacles: setup.obstacles.clone(),
                max_cues: setup.max_cues,
            },
            derive(setup.seed, leg, stream::PARTICIPANT),
            t0,
        );
        let mut contacts = ContactTracker::new(setup.obstacles.len());
        let Self {
            filter,
            blimp,
            mocap,
            recognizer,
            reader,
            tick,
            pose,
            commitments,
            ..
        } = self;
        let mut window: Option<PushWindow> = None;
        let mut hint: Option<PendingHint> = None;
        let mut point: Option<PendingPoint> = None;
        let mut cues: Vec<CueRecord> = Vec::new();
        let mut trajectory: Vec<[f64; 3]> = Vec::new();
        let mut since_recorded = 0usize;
        let mut reached_at: Option<f64> = None;
        let mut questions = Questions {
            asker: setup.questions.map(QuestionAsker::new),
            pending: None,
            asked: 0,
            answer_delay_s: QUESTION_SPEECH_S + sim.participant.reaction_s,
        };
        let mut name: Option<PendingName> = None;
        loop {
            let t = *tick as f64 * dt;
            let obs = observe(t, blimp, filter, *commitments);
            match participant.step(&obs) {
                Some(Action::Push { delta_v }) => {
                    blimp.push(delta_v);
                    cues.push(CueRecord::given(
                        t,
                        CueKind::Push {
                            delta_v: [delta_v.x, delta_v.y],
                        },
                    ));
                    window = Some(PushWindow {
                        cue: cues.len() - 1,
                        taken: 0,
                        positions: Vec::with_capacity(per_increment),
                        velocities: Vec::with_capacity(per_increment),
                    });
                }
                Some(Action::Say(said)) => {
                    let word = recognizer.decode(said);
                    cues.push(CueRecord::given(
                        t,
                        CueKind::Say {
                            said,
                            decoded: word,
                        },
                    ));
                    hint = Some(PendingHint {
                        cue: cues.len() - 1,
                        decode_at: t + recognizer.latency(),
                        word,
                        said_from: *pose,
                    });
                }
                Some(Action::Point { direction }) => {
                    let read = reader.read(direction);
                    cues.push(CueRecord::given(
                        t,
                        CueKind::Point {
                            pointed: [direction.x, direction.y],
                            read: [read.x, read.y],
                        },
                    ));
                    point = Some(PendingPoint {
                        cue: cues.len() - 1,
                        read_at: t + reader.latency(),
                        read,
                    });
                }
                None => {}
            }

            let drive = if window.is_some() {
                Drive::Yield(sim.radio_yield)
            } else if *commitments > 0 {
                let est = filter.committed();
                let v = autopilot::command(&sim.autopilot, est, goals[est.goal], pose.position);
                Drive::Track(if sim.autopilot.speed_by_posterior {
                    autopilot::scaled_by_belief(
                        v,
                        sim.blimp.speed_limit_mps,
                        filter.posterior()[est.goal],
                    )
                } else {
                    v
                })
            } else {
                // Before the first cue the robot holds station.
                Drive::Track(Vector2::zeros())
            };
            blimp.step(&sim.blimp, drive, dt);
            *tick += 1;
            let t = *tick as f64 * dt;
            contacts.update(t, &setup.obstacles, blimp.position, sim.blimp.body_radius_m);
            *pose = mocap.sample(t, blimp);

            if let Some(w) = window.as_mut() {
                w.positions.push(pose.position);
                w.velocities.push(pose.velocity);
                w.taken += 1;
                let last = w.taken >= window_len;
                if w.positions.len() == per_increment || last {
                    filter.push(&PushIncrement {
                        positions: &w.positions,
                        velocities: &w.velocities,
                        last,
                    })?;
                    w.positions.clear();
                    w.velocities.clear();
                }
                if last {
                    let cue = w.cue;
                    window = None;
                    *commitments += 1;
                    cues[cue].commit(pose, filter);
                    questions.consider(t, filter);
                }
            }
            // A word at its decode time, in the frame of the pose it was
            // said from; a pointing hand once held, as hint-gesture sends
            // it: in the command frame of the pose then.
            let heard = hint.take_if(|h| t >= h.decode_at).map(|h| {
                let d = h.word.command_direction();
                (h.cue, d, h.said_from, HintSource::Voice)
            });
            let seen = point.take_if(|p| t >= p.read_at).map(|p| {
                let d = hint_intent::frames::world_to_command(p.read, pose.heading);
                (p.cue, d, *pose, HintSource::Gesture)
            });
            for (cue, direction, from, source) in heard.into_iter().chain(seen) {
                filter.direction(&DirectionalHint {
                    direction,
                    position: from.position,
                    heading: from.heading,
                    source,
                })?;
                *commitments += 1;
                cues[cue].read_in = Some(record::pose_record(&from));
                cues[cue].commit(pose, filter);
                questions.consider(t, filter);
            }
            if questions.pending.as_ref().is_some_and(|q| t >= q.answer_at) {
                let q = questions.pending.take().expect("checked").question;
                let obs = observe(t, blimp, filter, *commitments);
                if let Some(said) = participant.answer(&obs) {
                    let heard = recognizer.decode_name(said, k);
                    cues.push(CueRecord::given(
                        t,
                        CueKind::Answer {
                            asked: [q.first, q.second],
                            said,
                            heard,
                        },
                    ));
                    name = Some(PendingName {
                        cue: cues.len() - 1,
                        decode_at: t + recognizer.latency(),
                        heard,
                    });
                }
            }
            if name.as_ref().is_some_and(|n| t >= n.decode_at) {
                let n = name.take().expect("checked");
                filter.named_goal(&NamedGoal {
                    goal: n.heard,
                    confusion: NAME_CONFUSION,
                    source: HintSource::Voice,
                })?;
                *commitments += 1;
                cues[n.cue].commit(pose, filter);
                questions.consider(t, filter);
            }

            if setup.trajectory_every > 0 {
                since_recorded += 1;
                if since_recorded == setup.trajectory_every {
                    since_recorded = 0;
                    trajectory.push([t, blimp.position.x, blimp.position.y]);
                }
            }
            if reached_at.is_none()
                && (blimp.position - target_pos).norm() <= sim.autopilot.arrival_radius_m
            {
                reached_at = Some(t - t0);
            }
            let finished = match participant.phase() {
                ParticipantPhase::GaveUp => true,
                ParticipantPhase::Satisfied => !setup.fly_to_arrival || reached_at.is_some(),
                _ => false,
            };
            if finished || t - t0 >= setup.time_limit_s {
                return Ok(TrialRecord::finish(
                    setup,
                    participant.phase(),
                    cues,
                    contacts.collisions,
                    reached_at,
                    t - t0,
                    filter,
                    trajectory,
                    questions.asked,
                ));
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
