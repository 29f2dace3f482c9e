//! The radio's inputs off the bus: the subscribers it wakes on, and what
//! each wake-up changed in the [`Inputs`] a decision is made on.

use crate::command::{Inputs, IntentInput, PoseInput, PushInput};
use hint_bus::{Bus, BusError, TopicSubscriber, Wakes};
use hint_msgs::{topics, EStop, Estimate, Pose, PushPhase, PushState};
use tracing::warn;

/// The topics the radio reads.
pub struct InputPorts {
    poses: TopicSubscriber<Pose>,
    estimates: TopicSubscriber<Estimate>,
    push_states: TopicSubscriber<PushState>,
    estops: TopicSubscriber<EStop>,
}

/// Publishers found dead since the last drain (events, read before samples).
#[derive(Debug, Default, Clone, Copy)]
pub struct Deaths {
    pose: bool,
    estimate: bool,
    push: bool,
}

/// What one drain changed.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Changed {
    pub pose: bool,
    pub estimate: bool,
    pub push: bool,
    /// The newest e-stop message differs from the e-stop held.
    pub estop: bool,
}

impl Changed {
    pub fn any(self) -> bool {
        self.pose || self.estimate || self.push || self.estop
    }
}

/// The newest e-stop message of a drain, for the latch and the logs.
#[derive(Debug, Clone)]
pub struct EStopOrder {
    pub engaged: bool,
    pub requester: String,
    pub reason: String,
}

fn pose_input(p: &Pose, received_ns: u64) -> PoseInput {
    PoseInput {
        stamp_ns: p.header.stamp_ns,
        received_ns,
        position: [p.position[0], p.position[1]],
        heading: p.heading,
        tracked: p.is_tracked(),
    }
}

impl InputPorts {
    pub fn open(bus: &Bus) -> Result<Self, BusError> {
        Ok(Self {
            poses: bus.subscriber(&topics::POSE)?,
            estimates: bus.subscriber(&topics::ESTIMATE)?,
            push_states: bus.subscriber(&topics::PUSH_STATE)?,
            estops: bus.subscriber(&topics::ESTOP)?,
        })
    }

    /// Drains the wake-ups (before the samples, see `TopicSubscriber::take_events`).
    pub fn take_events(&self, deaths: &mut Deaths) -> Result<(), BusError> {
        deaths.pose |= self.poses.take_events()?.publisher_died;
        deaths.estimate |= self.estimates.take_events()?.publisher_died;
        deaths.push |= self.push_states.take_events()?.publisher_died;
        self.estops.take_events()?;
        Ok(())
    }

    /// Applies `deaths` and every waiting message to `inputs`; each new pose
    /// goes to `on_pose` too (the link's estimator wants every one). The
    /// newest e-stop message, if it changes the e-stop held, is returned.
    pub fn drain(
        &self,
        inputs: &mut Inputs,
        deaths: &mut Deaths,
        now_ns: u64,
        mut on_pose: impl FnMut(&Pose),
    ) -> Result<(Changed, Option<EStopOrder>), BusError> {
        let mut changed = Changed::default();
        let d = std::mem::take(deaths);
        // A publisher found dead (by anyone's dead-node cleanup) is a dead
        // upstream: drop its last value now rather than wait for it to go stale.
        if d.pose && inputs.pose.take().is_some() {
            warn!("the pose source died");
            changed.pose = true;
        }
        if d.estimate && inputs.intent.take().is_some() {
            warn!("the filter died");
            changed.estimate = true;
        }
        if d.push {
            if let Some(push) = inputs.push.as_mut().filter(|p| p.publisher_alive) {
                warn!("the push detector died");
                push.publisher_alive = false;
                changed.push = true;
            }
        }
        while let Some(p) = self.poses.receive()? {
            inputs.pose = Some(pose_input(&p, now_ns));
            on_pose(&p);
            changed.pose = true;
        }
        if let Some(e) = self.estimates.latest()? {
            inputs.intent = Some(IntentInput {
                stamp_ns: e.header.stamp_ns,
                commitments: e.commitments,
                goal: e.committed.goal_position,
                a: e.committed.a,
                seq: e.header.seq,
            });
            changed.estimate = true;
        }
        if let Some(s) = self.push_states.latest()? {
            inputs.push = Some(PushInput {
                in_push: s.phase() == Ok(PushPhase::InPush),
                stamp_ns: s.header.stamp_ns,
                publisher_alive: true,
                commitments_then: inputs.intent.map_or(0, |i| i.commitments),
            });
            changed.push = true;
        }
        let mut order = None;
        if let Some(e) = self.estops.latest()? {
            if e.is_engaged() != inputs.estop {
                inputs.estop = e.is_engaged();
                changed.estop = true;
                order = Some(EStopOrder {
                    engaged: e.is_engaged(),
                    requester: e.requester.as_str().unwrap_or("?").to_string(),
                    reason: e.reason.as_str().unwrap_or("?").to_string(),
                });
            }
        }
        Ok((changed, order))
    }
}

impl hint_service::Ports for InputPorts {
    /// Every input wakes the radio.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        vec![
            &self.poses,
            &self.estimates,
            &self.push_states,
            &self.estops,
        ]
    }
}
