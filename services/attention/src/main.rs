//! `hint-attention`: the cue router. Every spoken or pointed cue of the lab
//! arrives on `hint/cue/direction`; this gives it to one blimp on
//! `hint/<blimp>/cue/routed` (named, else last interacted with; see the
//! policy in the library) with that blimp's pose, and publishes who holds
//! the attention on `hint/cue/attention` for the monitor.

use anyhow::{Context, Result};
use clap::Parser;
use hint_attention::saved::{AttentionFile, Held};
use hint_attention::{for_blimp, Policy, Restamped};
use hint_bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
use hint_msgs::{monotonic_ns, topics, Attention, BlimpId, DirectionalHint, Pose, PushState};
use hint_runtime::Roster;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Routes each cue to the blimp that was named, or else to the one the
/// person last pushed or named. One per lab.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// The lab's blimps (`deploy/lab/multi/blimps.toml`); without it the lab
    /// flies one blimp, "one", and every cue is for it.
    #[arg(long)]
    roster: Option<PathBuf>,
    /// The attention is republished at this rate when nothing changes.
    #[arg(long, default_value_t = 2.0)]
    heartbeat_hz: f64,
    /// Keep who holds the attention in this file, so a restarted router
    /// carries on with it (without: it starts with nobody).
    #[arg(long, value_name = "FILE")]
    state: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
}

/// One blimp's ports (the WaitSet's guards borrow them, so they live apart
/// from the router's state).
struct Lane {
    id: BlimpId,
    poses: TopicSubscriber<Pose>,
    pushes: TopicSubscriber<PushState>,
    routed: TopicPublisher<DirectionalHint>,
}

struct Router {
    policy: Policy,
    /// The newest tracked pose of each lane's blimp, taken when a cue needs
    /// it (the subscriber's buffer keeps the newest; nothing older matters).
    poses: Vec<Option<Pose>>,
    attention: TopicPublisher<Attention>,
    last_publish: Instant,
    /// Where the attention is kept across restarts, and what it last held.
    file: Option<AttentionFile>,
    saved: Option<Held>,
}

impl Router {
    fn publish_attention(&mut self) -> Result<()> {
        self.attention.publish(self.policy.snapshot())?;
        self.last_publish = Instant::now();
        self.save();
        Ok(())
    }

    /// Keep the attention in the file when it changed. A failure is logged
    /// and routing goes on: only a restart would forget.
    fn save(&mut self) {
        let Some(file) = &self.file else { return };
        let held = self.policy.held();
        if held == self.saved {
            return;
        }
        match file.save(held.as_ref()) {
            Ok(()) => self.saved = held,
            Err(e) => warn!(error = %e, "attention not saved: a restarted router will not know it"),
        }
    }

    fn drain_pushes(&mut self, lanes: &[Lane]) -> Result<bool> {
        let mut moved = false;
        for lane in lanes {
            lane.pushes.take_events()?;
            while let Some(s) = lane.pushes.receive()? {
                if self.policy.on_push_state(&lane.id, &s, monotonic_ns()) {
                    info!(blimp = %lane.id, push = s.push_id, "attention: pushed");
                    moved = true;
                }
            }
        }
        Ok(moved)
    }

    fn on_hint(&mut self, lanes: &[Lane], hint: &DirectionalHint) -> Result<()> {
        let before = self.policy.holder().cloned();
        let to = match self.policy.route(hint, monotonic_ns()) {
            Ok(b) => b,
            Err(why) => {
                warn!(hint = hint.hint_id, decoder = hint.decoder.as_str().unwrap_or("?"),
                    %why, "cue dropped");
                return self.publish_attention();
            }
        };
        let i = lanes
            .iter()
            .position(|l| l.id == to)
            .expect("the policy routes only to the roster's blimps");
        let lane = &lanes[i];
        if let Some(p) = lane.poses.latest()?.filter(|p| p.is_tracked()) {
            self.poses[i] = Some(p);
        }
        match for_blimp(hint, &to, self.poses[i].as_ref()) {
            Restamped::AsIs(h) | Restamped::Moved(h) => {
                lane.routed.publish(h)?;
                info!(hint = hint.hint_id, decoder = h.decoder.as_str().unwrap_or("?"),
                    blimp = %to, named = !hint.addressee.is_empty(), direction = ?h.direction,
                    "cue routed");
            }
            Restamped::NoPose => {
                self.policy.undelivered();
                warn!(hint = hint.hint_id, blimp = %to,
                    "cue dropped: no tracked pose of the blimp yet to express it in");
            }
        }
        if self.policy.holder() != before.as_ref() {
            info!(blimp = %to, "attention: named");
        }
        self.publish_attention()
    }
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    anyhow::ensure!(
        args.heartbeat_hz > 0.0 && args.heartbeat_hz.is_finite(),
        "--heartbeat-hz must be > 0"
    );
    let roster = Roster::load_or_single(args.roster.as_deref())?;
    let ids: Vec<&str> = roster.ids().map(BlimpId::as_str).collect();
    info!(blimps = ?ids, "hint-attention: configured");
    let bus = Bus::open(&BusConfig::new("hint-attention", args.domain.as_deref()))
        .context("opening the bus")?;
    let hints = bus.subscriber(&topics::DIRECTIONAL_HINT)?;
    let mut lanes = Vec::new();
    for b in &roster.blimps {
        lanes.push(Lane {
            poses: bus.subscriber_for(&topics::POSE, &b.id)?,
            pushes: bus.subscriber_for(&topics::PUSH_STATE, &b.id)?,
            routed: bus.publisher_for(&topics::ROUTED_HINT, &b.id)?,
            id: b.id.clone(),
        });
    }
    let mut policy = Policy::new(roster);
    let file = args.state.as_deref().map(AttentionFile::new);
    let mut saved = None;
    if let Some(file) = &file {
        match file.load() {
            Ok(None) => {}
            Ok(Some(held)) => match policy.restore(&held) {
                Ok(()) => {
                    info!(blimp = %held.blimp, reason = ?held.reason,
                        "attention: carried on from before the restart");
                    saved = Some(held);
                }
                Err(e) => warn!(file = %file.path().display(), error = %e,
                    "attention: the saved holder is not in the roster; starting with nobody"),
            },
            Err(e) => warn!(error = %e, "attention: starting with nobody"),
        }
    }
    let mut router = Router {
        policy,
        poses: vec![None; lanes.len()],
        attention: bus.publisher(&topics::ATTENTION)?,
        last_publish: Instant::now(),
        file,
        saved,
    };
    router.publish_attention()?;
    let waitset = bus.waitset()?;
    let mut guards = vec![hints.attach_to(&waitset)?];
    for lane in &lanes {
        guards.push(lane.pushes.attach_to(&waitset)?);
    }
    let heartbeat = Duration::from_secs_f64(1.0 / args.heartbeat_hz);
    info!(domain = bus.domain().name(), "hint-attention: routing cues");
    loop {
        // Pushes first: a push and a cue in one wake-up are taken in that
        // order, so "push two, then say left" goes to two.
        let go_on = hint_bus::serve_once(&waitset, heartbeat, || -> Result<()> {
            if router.drain_pushes(&lanes)? {
                router.publish_attention()?;
            }
            hints.take_events()?;
            while let Some(h) = hints.receive()? {
                router.on_hint(&lanes, &h)?;
            }
            Ok(())
        })?;
        if !go_on {
            info!("hint-attention: stopping");
            return Ok(());
        }
        if router.last_publish.elapsed() >= heartbeat {
            router.publish_attention()?;
        }
        bus.maintain();
    }
}
