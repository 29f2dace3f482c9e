//! The router as a service: wake on a push state or a cue, route at once,
//! republish who holds the attention on every change and at the heartbeat.
//! The loop is `hint_service::serve`; the tests run it on a mock clock.

use crate::config::AttentionConfig;
use crate::saved::{AttentionFile, Held};
use crate::{for_blimp, Policy, Restamped};
use hint_bus::{Bus, BusError, TopicPublisher, TopicSubscriber, Wakes};
use hint_msgs::{topics, Attention, BlimpId, DirectionalHint, Pose, PushState};
use hint_runtime::Roster;
use hint_service::Service;
use tracing::{info, warn};

/// One blimp's ports.
pub struct Lane {
    id: BlimpId,
    poses: TopicSubscriber<Pose>,
    pushes: TopicSubscriber<PushState>,
    routed: TopicPublisher<DirectionalHint>,
}

/// The router's ports: the lab's cues and every blimp's lane (the WaitSet's
/// guards borrow them, so they live apart from the router's state).
pub struct Lanes {
    hints: TopicSubscriber<DirectionalHint>,
    lanes: Vec<Lane>,
}

impl Lanes {
    /// The cue subscriber and one lane per blimp of `roster`.
    pub fn open(bus: &Bus, roster: &Roster) -> Result<Self, BusError> {
        let mut lanes = Vec::new();
        for b in &roster.blimps {
            lanes.push(Lane {
                poses: bus.subscriber_for(&topics::POSE, &b.id)?,
                pushes: bus.subscriber_for(&topics::PUSH_STATE, &b.id)?,
                routed: bus.publisher_for(&topics::ROUTED_HINT, &b.id)?,
                id: b.id.clone(),
            });
        }
        Ok(Self {
            hints: bus.subscriber(&topics::DIRECTIONAL_HINT)?,
            lanes,
        })
    }
}

impl hint_service::Ports for Lanes {
    /// A cue or a push state wakes the router; poses are read when a cue
    /// needs one.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        let pushes = self.lanes.iter().map(|lane| &lane.pushes as &dyn Wakes);
        std::iter::once(&self.hints as &dyn Wakes)
            .chain(pushes)
            .collect()
    }
}

/// Everything the router holds besides its ports.
pub struct Router {
    policy: Policy,
    /// The newest tracked pose of each lane's blimp, taken when a cue needs
    /// it (the subscriber's buffer keeps the newest; nothing older matters).
    poses: Vec<Option<Pose>>,
    attention: TopicPublisher<Attention>,
    last_publish_ns: u64,
    heartbeat_ns: u64,
    /// Where the attention is kept across restarts, and what it last held.
    file: Option<AttentionFile>,
    saved: Option<Held>,
}

impl Router {
    /// The router of `roster`'s blimps and its ports on `bus`, started at
    /// `now_ns`: it carries on with the attention `file` kept, and says who
    /// holds it at once.
    pub fn open(
        bus: &Bus,
        roster: Roster,
        cfg: &AttentionConfig,
        file: Option<AttentionFile>,
        now_ns: u64,
    ) -> anyhow::Result<(Self, Lanes)> {
        let lanes = Lanes::open(bus, &roster)?;
        let mut policy = Policy::new(roster);
        let saved = file.as_ref().and_then(|f| restore(&mut policy, f));
        let mut router = Router {
            policy,
            poses: vec![None; lanes.lanes.len()],
            attention: bus.publisher(&topics::ATTENTION)?,
            last_publish_ns: now_ns,
            heartbeat_ns: cfg.heartbeat_ns(),
            file,
            saved,
        };
        router.publish_attention(now_ns)?;
        info!(domain = bus.domain().name(), "hint-attention: routing cues");
        Ok((router, lanes))
    }

    fn publish_attention(&mut self, now_ns: u64) -> anyhow::Result<()> {
        self.attention.publish(self.policy.snapshot())?;
        self.last_publish_ns = now_ns;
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

    /// Every waiting push state; true if the attention moved.
    fn drain_pushes(&mut self, lanes: &Lanes, now_ns: u64) -> anyhow::Result<bool> {
        let mut moved = false;
        for lane in &lanes.lanes {
            while let Some(s) = lane.pushes.receive()? {
                if self.policy.on_push_state(&lane.id, &s, now_ns) {
                    info!(blimp = %lane.id, push = s.push_id, "attention: pushed");
                    moved = true;
                }
            }
        }
        Ok(moved)
    }

    fn on_hint(
        &mut self,
        lanes: &Lanes,
        hint: &DirectionalHint,
        now_ns: u64,
    ) -> anyhow::Result<()> {
        let before = self.policy.holder().cloned();
        let to = match self.policy.route(hint, now_ns) {
            Ok(b) => b,
            Err(why) => {
                warn!(hint = hint.hint_id, decoder = hint.decoder.as_str().unwrap_or("?"),
                    %why, "cue dropped");
                return self.publish_attention(now_ns);
            }
        };
        let i = lanes
            .lanes
            .iter()
            .position(|l| l.id == to)
            .expect("the policy routes only to the roster's blimps");
        let lane = &lanes.lanes[i];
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
        self.publish_attention(now_ns)
    }
}

/// The attention `file` kept, if the roster still lists its holder (else,
/// or with a garbled file, nobody: logged).
fn restore(policy: &mut Policy, file: &AttentionFile) -> Option<Held> {
    match file.load() {
        Ok(None) => None,
        Ok(Some(held)) => match policy.restore(&held) {
            Ok(()) => {
                info!(blimp = %held.blimp, reason = ?held.reason,
                    "attention: carried on from before the restart");
                Some(held)
            }
            Err(e) => {
                warn!(file = %file.path().display(), error = %e,
                    "attention: the saved holder is not in the roster; starting with nobody");
                None
            }
        },
        Err(e) => {
            warn!(error = %e, "attention: starting with nobody");
            None
        }
    }
}

impl Service for Router {
    type Ports = Lanes;

    /// The heartbeat: the attention republished when nothing changed it.
    fn deadline_ns(&self) -> u64 {
        self.last_publish_ns + self.heartbeat_ns
    }

    /// Pushes first: a push and a cue in one wake-up are taken in that
    /// order, so "push two, then say left" goes to two.
    fn on_wake(&mut self, lanes: &Lanes, now_ns: u64) -> anyhow::Result<()> {
        if self.drain_pushes(lanes, now_ns)? {
            self.publish_attention(now_ns)?;
        }
        while let Some(h) = lanes.hints.receive()? {
            self.on_hint(lanes, &h, now_ns)?;
        }
        Ok(())
    }

    fn on_tick(&mut self, _lanes: &Lanes, now_ns: u64) -> anyhow::Result<()> {
        self.publish_attention(now_ns)
    }

    fn on_stop(&mut self, _lanes: &Lanes) -> anyhow::Result<()> {
        info!("hint-attention: stopping");
        Ok(())
    }
}

#[cfg(test)]
mod tests;
