//! `hint-filter run`: the live filter. Push increments and directional hints
//! in, the committed and provisional estimate out, a checkpoint after every
//! evidence step.

use crate::checkpoint::CheckpointFile;
use crate::evidence::{EvidenceGate, Verdict};
use crate::questions::{AnswerVerdict, QuestionDesk};
use crate::settings::{FilterSettings, Resolved};
use crate::task::{ArrivalWatch, TaskConfig, TaskState};
use anyhow::Result;
use hint_bus::{Bus, TopicPublisher, TopicSubscriber, Wakes};
use hint_intent::wire::PushSamples;
use hint_intent::{DirectionalHint, IntentFilter, NamedGoal};
use hint_msgs::{monotonic_ns, topics, Estimate, EvidenceKind, Pose};
use hint_service::{Clock, Service, ServiceArgs, SystemClock};
use std::path::PathBuf;
use tracing::{debug, info, warn};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub filter: FilterSettings,
    /// Where the belief is checkpointed after every evidence step.
    #[arg(long, default_value = "state/hint-filter.ckpt")]
    pub checkpoint: PathBuf,
    /// Start from the prior even if a matching checkpoint exists.
    #[arg(long)]
    pub fresh: bool,
    /// Never start a new task after an arrival, whatever the config's
    /// `[task] new_after_arrival` says (one belief for the whole session).
    #[arg(long)]
    pub no_new_task: bool,
    /// The estimate is republished at this rate without evidence, so the
    /// radio can tell a quiet filter from a dead one.
    #[arg(long, default_value_t = 10.0)]
    pub heartbeat_hz: f64,
    /// `--config` (the filter's parameters and a `[task]` table), `--domain`, `--blimp`.
    #[command(flatten)]
    pub service: ServiceArgs,
}

/// A push whose increments stop for this long is over: its detector died
/// mid-push (increments come every 100 ms while a push lasts).
const PUSH_ABANDONED_AFTER_NS: u64 = 1_000_000_000;

pub struct Live {
    filter: IntentFilter,
    /// When the push under way last sent an increment, ns.
    last_increment_ns: u64,
    gate: EvidenceGate,
    estimates: TopicPublisher<Estimate>,
    checkpoint: CheckpointFile,
    last_publish_ns: u64,
    heartbeat_ns: u64,
    /// The newest pose, read at the loop's pace only to see an arrival.
    pose: Option<Pose>,
    samples: PushSamples,
    task_config: TaskConfig,
    task: TaskState,
    arrival: ArrivalWatch,
    questions: QuestionDesk,
    question_out: TopicPublisher<hint_msgs::Question>,
}

impl Live {
    /// Publishes the estimate; returns its stamp.
    fn publish(
        &mut self,
        now_ns: u64,
        kind: EvidenceKind,
        evidence_stamp_ns: u64,
        source_stamp_ns: u64,
    ) -> Result<u64> {
        let f = &self.filter;
        let mut msg = Estimate::new(
            f.step(),
            f.committed().to_intent(f.scene()),
            f.provisional().to_intent(f.scene()),
            f.varsigma(),
            f.posterior(),
            kind,
            evidence_stamp_ns,
        )?;
        msg.header.source_stamp_ns = source_stamp_ns;
        msg.commitments = f.commitments();
        msg.task = self.task.task;
        let sent = self.estimates.publish(msg)?;
        self.last_publish_ns = now_ns;
        Ok(sent.header.stamp_ns)
    }

    /// The estimate of an evidence step, then the checkpoint; returns the
    /// estimate's stamp.
    fn stepped(&mut self, now_ns: u64, kind: EvidenceKind, stamp: u64, source: u64) -> Result<u64> {
        if kind != EvidenceKind::None {
            self.arrival.evidence();
        }
        let estimate_ns = self.publish(now_ns, kind, stamp, source)?;
        if let Err(e) = self.checkpoint.write(&self.filter.checkpoint(), &self.task) {
            // Flying on matters more than the file: log and go on.
            warn!(error = %format!("{e:#}"), "could not write the checkpoint");
        }
        Ok(estimate_ns)
    }

    fn on_increment(&mut self, m: &hint_msgs::PushIncrement, now_ns: u64) -> Result<()> {
        match self.gate.increment(m) {
            Verdict::Apply => {}
            Verdict::Drop(why) => {
                warn!(
                    push = m.push_id,
                    first = m.first_index,
                    why,
                    "push increment dropped"
                );
                return Ok(());
            }
        }
        self.last_increment_ns = now_ns;
        let inc = self.samples.load(m);
        match self.filter.push(&inc) {
            Ok(out) => {
                // The estimate first, the log line after: it is not the radio's wait.
                self.stepped(
                    now_ns,
                    EvidenceKind::Push,
                    m.header.stamp_ns,
                    m.header.source_stamp_ns,
                )?;
                if out.committed {
                    info!(push = m.push_id, goal = self.goal_name(), posterior = ?self.filter.posterior(), "push committed");
                    self.maybe_ask(now_ns);
                }
                Ok(())
            }
            Err(e) => {
                warn!(push = m.push_id, error = %e, "push increment refused");
                Ok(())
            }
        }
    }

    fn on_hint(&mut self, m: &hint_msgs::DirectionalHint, now_ns: u64) -> Result<()> {
        if let Verdict::Drop(why) = self.gate.hint(m) {
            warn!(hint = m.hint_id, why, "hint dropped");
            return Ok(());
        }
        let hint = match DirectionalHint::try_from(m) {
            Ok(h) => h,
            Err(e) => {
                warn!(error = %e, "hint dropped");
                return Ok(());
            }
        };
        let source = hint.source;
        let step_began_ns = monotonic_ns();
        let stepped = self.filter.direction(&hint);
        let step_ended_ns = monotonic_ns();
        match stepped {
            Ok(_) => {
                let estimate_ns = self.stepped(
                    now_ns,
                    EvidenceKind::Hint,
                    m.header.stamp_ns,
                    m.header.source_stamp_ns,
                )?;
                // hint → estimate, part by part (after the estimate, so not
                // in it): the cue's publish → this wake-up, → the step, the
                // step, → the estimate's publish stamp.
                let us = |from: u64, to: u64| to.saturating_sub(from) as f64 / 1e3;
                debug!(
                    hint = m.hint_id,
                    wake_us = us(m.header.stamp_ns, now_ns),
                    to_step_us = us(now_ns, step_began_ns),
                    step_us = us(step_began_ns, step_ended_ns),
                    to_estimate_us = us(step_ended_ns, estimate_ns),
                    "hint to estimate"
                );
                info!(hint = m.hint_id, decoder = m.decoder.as_str().unwrap_or("?"), ?source,
                    direction = ?m.direction, position = ?hint.position, heading_deg = hint.heading.to_degrees(),
                    goal = self.goal_name(), posterior = ?self.filter.posterior(), "hint committed");
                self.maybe_ask(now_ns);
                Ok(())
            }
            Err(e) => {
                warn!(hint = m.hint_id, error = %e, "hint refused");
                Ok(())
            }
        }
    }

    /// A goal named (an answer, or unprompted to this blimp): evidence
    /// through the named-goal likelihood; an estimate of kind Hint (it is
    /// a spoken or typed cue).
    fn on_named(&mut self, m: &hint_msgs::NamedGoal, now_ns: u64) -> Result<()> {
        let name = m.name.as_str().unwrap_or("?");
        let goal = match self.questions.answer(m, now_ns, &self.filter) {
            AnswerVerdict::Apply { goal, .. } => goal,
            AnswerVerdict::Drop(why) => {
                info!(name, answer = m.answer_id, why, "named goal not taken");
                return Ok(());
            }
        };
        let Ok(source) = m.source() else {
            warn!(answer = m.answer_id, "named goal dropped: unknown source");
            return Ok(());
        };
        let named = NamedGoal {
            goal,
            confusion: self.questions.config().name_confusion,
            source: source.into(),
        };
        match self.filter.named_goal(&named) {
            Ok(_) => {
                info!(name, answer = m.answer_id, question = m.question_id,
                    decoder = m.decoder.as_str().unwrap_or("?"), goal = self.goal_name(),
                    posterior = ?self.filter.posterior(), "named goal committed");
                self.stepped(now_ns, EvidenceKind::Hint, m.header.stamp_ns, 0)?;
                self.maybe_ask(now_ns);
            }
            Err(e) => warn!(name, error = %e, "named goal refused"),
        }
        Ok(())
    }

    /// After a committed cue: ask if the two leading goals are close.
    fn maybe_ask(&mut self, now_ns: u64) {
        let Some((_, msg)) = self.questions.after_cue(now_ns, &self.filter) else {
            return;
        };
        info!(
            question = msg.question_id,
            text = msg.text(),
            p_first = msg.p_first,
            p_second = msg.p_second,
            "question asked"
        );
        if let Err(e) = self.question_out.publish(msg) {
            warn!(error = %e, "could not publish the question");
        }
    }

    /// Ends a push whose increments stopped (a detector killed mid-push;
    /// its successor starts afresh): commit on what arrived rather than wait
    /// for a last increment that never comes.
    fn abandon_stale_push(&mut self, now_ns: u64) -> Result<()> {
        if !self.filter.push_active()
            || now_ns.saturating_sub(self.last_increment_ns) < PUSH_ABANDONED_AFTER_NS
        {
            return Ok(());
        }
        self.gate.abandon_push();
        if let Some(out) = self.filter.abandon_push() {
            warn!(committed = out.committed, goal = self.goal_name(), posterior = ?self.filter.posterior(),
                "push abandoned: no increment for 1 s (its detector stopped mid-push); committed on the samples that arrived");
            self.stepped(now_ns, EvidenceKind::Push, now_ns, 0)?;
        }
        Ok(())
    }

    /// A new task once the robot has settled at the goal it was last
    /// committed to on evidence (see `task`).
    fn watch_arrival(&mut self, now_ns: u64) -> Result<()> {
        if !self.task_config.new_after_arrival {
            return Ok(());
        }
        let Some(pose) = self.pose else {
            return Ok(());
        };
        let f = &self.filter;
        let may_begin = f.commitments() > self.task.commitments_at_start && !f.push_active();
        let goal = f.scene().position(f.committed().goal);
        let position = pose
            .is_tracked()
            .then(|| [pose.position[0], pose.position[1]]);
        if !self
            .arrival
            .settled(pose.header.stamp_ns, position, [goal.x, goal.y], may_begin)
        {
            return Ok(());
        }
        let before = self.filter.posterior().to_vec();
        if !self.filter.new_task(self.task_config.shapes) {
            return Ok(());
        }
        self.task = TaskState {
            task: self.task.task + 1,
            commitments_at_start: self.filter.commitments(),
        };
        info!(task = self.task.task, at = self.goal_name(), shapes = ?self.task_config.shapes,
            posterior_before = ?before, "new task: the blimp settled at its goal; the goals are back to the scene prior");
        self.stepped(now_ns, EvidenceKind::None, 0, 0)?;
        Ok(())
    }

    fn goal_name(&self) -> &str {
        &self.filter.scene().goals[self.filter.committed().goal].name
    }
}

/// The filter's ports: evidence in (both wake the loop), the pose read at
/// the loop's pace, the estimate out.
pub struct FilterPorts {
    increments: TopicSubscriber<hint_msgs::PushIncrement>,
    /// Cues routed to this blimp by hint-attention, with its pose.
    hints: TopicSubscriber<hint_msgs::DirectionalHint>,
    /// Goals named by people (answers), lab-wide.
    named: TopicSubscriber<hint_msgs::NamedGoal>,
    poses: TopicSubscriber<Pose>,
}

impl hint_service::Ports for FilterPorts {
    /// Evidence wakes the filter; poses are read when a cue needs one.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        vec![&self.increments, &self.hints, &self.named]
    }
}

impl Service for Live {
    type Ports = FilterPorts;

    /// Without evidence, a heartbeat keeps the estimate fresh for the
    /// radio's watchdog (and a push that went silent is seen within it).
    fn deadline_ns(&self) -> u64 {
        self.last_publish_ns + self.heartbeat_ns
    }

    fn on_wake(&mut self, ports: &FilterPorts, now_ns: u64) -> Result<()> {
        while let Some(m) = ports.increments.receive()? {
            self.on_increment(&m, now_ns)?;
        }
        while let Some(m) = ports.hints.receive()? {
            self.on_hint(&m, now_ns)?;
        }
        while let Some(m) = ports.named.receive()? {
            self.on_named(&m, now_ns)?;
        }
        self.abandon_stale_push(now_ns)?;
        if let Some(p) = ports.poses.latest()? {
            self.pose = Some(p);
        }
        self.watch_arrival(now_ns)
    }

    fn on_tick(&mut self, _ports: &FilterPorts, now_ns: u64) -> Result<()> {
        self.publish(now_ns, EvidenceKind::None, 0, 0)?;
        Ok(())
    }
}

/// Start from the checkpoint if it was made for this scene and these
/// parameters, else from the prior.
fn start_filter(
    args: &RunArgs,
    r: Resolved,
    file: &CheckpointFile,
) -> Result<(IntentFilter, TaskState)> {
    if !args.fresh {
        match file.read() {
            Ok(Some((c, task))) => match IntentFilter::restore(r.scene.clone(), r.params, c) {
                Ok(f) => {
                    info!(path = %file.path().display(), step = f.step(), task = task.task, posterior = ?f.posterior(),
                        "restored the belief from the checkpoint");
                    return Ok((f, task));
                }
                Err(e) => {
                    warn!(path = %file.path().display(), error = %e, "checkpoint not used; starting from the prior")
                }
            },
            Ok(None) => {
                info!(path = %file.path().display(), "no checkpoint; starting from the prior")
            }
            Err(e) => {
                warn!(error = %format!("{e:#}"), "checkpoint unreadable; starting from the prior")
            }
        }
    }
    Ok((
        IntentFilter::new(r.scene, r.params, args.filter.seed)?,
        TaskState::default(),
    ))
}

impl Live {
    /// The filter (from its checkpoint when it matches) and its ports on
    /// `bus`; its first estimate goes out at once.
    pub fn open(
        bus: &Bus,
        args: &RunArgs,
        resolved: Resolved,
        now_ns: u64,
    ) -> Result<(Self, FilterPorts)> {
        anyhow::ensure!(
            args.heartbeat_hz > 0.0 && args.heartbeat_hz.is_finite(),
            "--heartbeat-hz must be > 0"
        );
        let checkpoint = CheckpointFile::new(args.checkpoint.clone())?;
        let task_config = resolved.task;
        let questions = QuestionDesk::new(resolved.questions, bus.blimp().clone());
        let (filter, task) = start_filter(args, resolved, &checkpoint)?;
        let ports = FilterPorts {
            increments: bus.subscriber(&topics::PUSH_INCREMENT)?,
            hints: bus.subscriber(&topics::ROUTED_HINT)?,
            named: bus.subscriber(&topics::NAMED_GOAL)?,
            poses: bus.subscriber(&topics::POSE)?,
        };
        let mut live = Live {
            gate: EvidenceGate::default(),
            last_increment_ns: now_ns,
            filter,
            estimates: bus.publisher(&topics::ESTIMATE)?,
            checkpoint,
            last_publish_ns: now_ns,
            heartbeat_ns: (1e9 / args.heartbeat_hz) as u64,
            pose: None,
            samples: PushSamples::with_capacity(hint_msgs::MAX_PUSH_SAMPLES),
            arrival: ArrivalWatch::new(&task_config),
            task_config,
            task,
            questions,
            question_out: bus.publisher(&topics::QUESTION)?,
        };
        live.publish(now_ns, EvidenceKind::None, 0, 0)?;
        info!(
            domain = bus.domain().name(),
            "hint-filter run: waiting for evidence"
        );
        Ok((live, ports))
    }
}

/// `hint-filter run`: the scene and parameters resolved and checked before
/// the bus opens, then the runtime's loop.
pub fn run(args: RunArgs) -> Result<()> {
    let mut resolved = args.filter.resolve(args.service.config.as_deref())?;
    if args.no_new_task {
        resolved.task.new_after_arrival = false;
    }
    info!(scene = %args.filter.scene.display(), goals = resolved.scene.len(), seed = args.filter.seed,
        config = ?resolved.config, task = ?resolved.task, questions = ?resolved.questions, checkpoint = %args.checkpoint.display(), "hint-filter run: configured");
    let bus = args.service.open_bus("hint-filter")?;
    let (mut live, ports) = Live::open(&bus, &args, resolved, SystemClock.now_ns())?;
    hint_service::serve(&bus, &ports, &mut live, &SystemClock)
}

#[cfg(test)]
mod tests;
