//! `hint-filter run`: the live filter. Push increments and directional hints
//! in, the committed and provisional estimate out, a checkpoint after every
//! evidence step.

use crate::checkpoint::CheckpointFile;
use crate::evidence::{EvidenceGate, Verdict};
use crate::settings::{FilterSettings, Resolved};
use crate::task::{ArrivalWatch, TaskConfig, TaskState};
use anyhow::{Context, Result};
use hint_bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
use hint_intent::wire::PushSamples;
use hint_intent::{DirectionalHint, IntentFilter};
use hint_msgs::{topics, Estimate, EvidenceKind, Pose};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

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
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    pub domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    pub blimp: Option<String>,
}

/// A push whose increments stop for this long is over: its detector died
/// mid-push (increments come every 100 ms while a push lasts).
const PUSH_ABANDONED_AFTER: Duration = Duration::from_secs(1);

struct Live {
    filter: IntentFilter,
    /// When the push under way last sent an increment.
    last_increment: Instant,
    gate: EvidenceGate,
    estimates: TopicPublisher<Estimate>,
    checkpoint: CheckpointFile,
    last_publish: Instant,
    samples: PushSamples,
    task_config: TaskConfig,
    task: TaskState,
    arrival: ArrivalWatch,
}

impl Live {
    fn publish(
        &mut self,
        kind: EvidenceKind,
        evidence_stamp_ns: u64,
        source_stamp_ns: u64,
    ) -> Result<()> {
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
        self.estimates.publish(msg)?;
        self.last_publish = Instant::now();
        Ok(())
    }

    fn stepped(&mut self, kind: EvidenceKind, stamp: u64, source: u64) -> Result<()> {
        self.publish(kind, stamp, source)?;
        if let Err(e) = self.checkpoint.write(&self.filter.checkpoint(), &self.task) {
            // Flying on matters more than the file: log and go on.
            warn!(error = %format!("{e:#}"), "could not write the checkpoint");
        }
        Ok(())
    }

    fn on_increment(&mut self, m: &hint_msgs::PushIncrement) -> Result<()> {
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
        self.last_increment = Instant::now();
        let inc = self.samples.load(m);
        match self.filter.push(&inc) {
            Ok(out) => {
                if out.committed {
                    info!(push = m.push_id, goal = self.goal_name(), posterior = ?self.filter.posterior(), "push committed");
                }
                self.stepped(
                    EvidenceKind::Push,
                    m.header.stamp_ns,
                    m.header.source_stamp_ns,
                )
            }
            Err(e) => {
                warn!(push = m.push_id, error = %e, "push increment refused");
                Ok(())
            }
        }
    }

    fn on_hint(&mut self, m: &hint_msgs::DirectionalHint) -> Result<()> {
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
        match self.filter.direction(&hint) {
            Ok(_) => {
                info!(hint = m.hint_id, decoder = m.decoder.as_str().unwrap_or("?"), ?source,
                    direction = ?m.direction, goal = self.goal_name(), "hint committed");
                self.stepped(
                    EvidenceKind::Hint,
                    m.header.stamp_ns,
                    m.header.source_stamp_ns,
                )
            }
            Err(e) => {
                warn!(hint = m.hint_id, error = %e, "hint refused");
                Ok(())
            }
        }
    }

    /// Ends a push whose increments stopped (a detector killed mid-push;
    /// its successor starts afresh): commit on what arrived rather than wait
    /// for a last increment that never comes.
    fn abandon_stale_push(&mut self) -> Result<()> {
        if !self.filter.push_active() || self.last_increment.elapsed() < PUSH_ABANDONED_AFTER {
            return Ok(());
        }
        self.gate.abandon_push();
        if let Some(out) = self.filter.abandon_push() {
            warn!(committed = out.committed, goal = self.goal_name(), posterior = ?self.filter.posterior(),
                "push abandoned: no increment for 1 s (its detector stopped mid-push); committed on the samples that arrived");
            let now = hint_msgs::monotonic_ns();
            self.stepped(EvidenceKind::Push, now, 0)?;
        }
        Ok(())
    }

    /// A new task once the robot has settled at the goal it was last
    /// committed to on evidence (see `task`).
    fn watch_arrival(&mut self, pose: Option<&Pose>) -> Result<()> {
        if !self.task_config.new_after_arrival {
            return Ok(());
        }
        let Some(pose) = pose else {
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
        self.stepped(EvidenceKind::None, 0, 0)
    }

    fn goal_name(&self) -> &str {
        &self.filter.scene().goals[self.filter.committed().goal].name
    }
}

fn drain_increments(
    live: &mut Live,
    sub: &TopicSubscriber<hint_msgs::PushIncrement>,
) -> Result<()> {
    sub.take_events()?;
    while let Some(m) = sub.receive()? {
        live.on_increment(&m)?;
    }
    Ok(())
}

fn drain_hints(live: &mut Live, sub: &TopicSubscriber<hint_msgs::DirectionalHint>) -> Result<()> {
    sub.take_events()?;
    while let Some(m) = sub.receive()? {
        live.on_hint(&m)?;
    }
    Ok(())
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

pub fn run(args: RunArgs) -> Result<()> {
    anyhow::ensure!(
        args.heartbeat_hz > 0.0 && args.heartbeat_hz.is_finite(),
        "--heartbeat-hz must be > 0"
    );
    let mut resolved = args.filter.resolve()?;
    if args.no_new_task {
        resolved.task.new_after_arrival = false;
    }
    let task_config = resolved.task;
    info!(scene = %args.filter.scene.display(), goals = resolved.scene.len(), seed = args.filter.seed,
        config = ?resolved.config, task = ?task_config, checkpoint = %args.checkpoint.display(), "hint-filter run: configured");
    let checkpoint = CheckpointFile::new(args.checkpoint.clone())?;
    let (filter, task) = start_filter(&args, resolved, &checkpoint)?;
    let bus = Bus::open(
        &BusConfig::new("hint-filter", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let increments = bus.subscriber(&topics::PUSH_INCREMENT)?;
    // Cues come routed to this blimp by hint-attention, with its pose.
    let hints = bus.subscriber(&topics::ROUTED_HINT)?;
    // Read at the loop's pace (10 Hz or on evidence), only to see an arrival.
    let poses = bus.subscriber(&topics::POSE)?;
    let estimates = bus.publisher(&topics::ESTIMATE)?;
    let mut live = Live {
        gate: EvidenceGate::default(),
        last_increment: Instant::now(),
        filter,
        estimates,
        checkpoint,
        last_publish: Instant::now(),
        samples: PushSamples::with_capacity(hint_msgs::MAX_PUSH_SAMPLES),
        arrival: ArrivalWatch::new(&task_config),
        task_config,
        task,
    };
    let mut pose = None;
    live.publish(EvidenceKind::None, 0, 0)?;
    let waitset = bus.waitset()?;
    let _guards = [increments.attach_to(&waitset)?, hints.attach_to(&waitset)?];
    let heartbeat = Duration::from_secs_f64(1.0 / args.heartbeat_hz);
    info!(
        domain = bus.domain().name(),
        "hint-filter run: waiting for evidence"
    );
    loop {
        let go_on = hint_bus::serve_once(&waitset, heartbeat, || {
            drain_increments(&mut live, &increments)?;
            drain_hints(&mut live, &hints)
        })?;
        if !go_on {
            info!("hint-filter run: stopping");
            return Ok(());
        }
        live.abandon_stale_push()?;
        if let Some(p) = poses.latest()? {
            pose = Some(p);
        }
        live.watch_arrival(pose.as_ref())?;
        // Without evidence, a heartbeat keeps the estimate fresh for the radio's watchdog.
        if live.last_publish.elapsed() >= heartbeat {
            live.publish(EvidenceKind::None, 0, 0)?;
        }
        bus.maintain();
    }
}
