//! The push detector as a service: every pose through the detector (with
//! the velocity the radio commanded then), increments out as the window
//! fills, and the detector's state on every change and at least every
//! [`STATE_PERIOD`], so a late joiner or the radio's watchdog sees it.

use crate::commanded::CommandHistory;
use crate::detector::{DetectorConfig, DetectorEvent, Observation, Phase, PushDetector};
use hint_bus::{Bus, TopicPublisher, TopicSubscriber, Wakes};
use hint_msgs::{topics, Pose, PushIncrement, PushPhase, PushState, Setpoint, SetpointMode};
use hint_service::{Service, ServiceConfig};
use serde::Deserialize;
use std::time::Duration;
use tracing::{info, warn};

/// The push state is republished at this period even without change.
pub const STATE_PERIOD: Duration = Duration::from_millis(100);

/// `--config`: the `[detector]` table.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushConfig {
    #[serde(default)]
    pub detector: DetectorConfig,
}

impl ServiceConfig for PushConfig {
    fn validate(&self) -> anyhow::Result<()> {
        Ok(self.detector.validate()?)
    }
}

pub struct PushPorts {
    poses: TopicSubscriber<Pose>,
    setpoints: TopicSubscriber<Setpoint>,
}

impl hint_service::Ports for PushPorts {
    /// Poses wake it; the setpoints are read on each wake-up.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        vec![&self.poses]
    }
}

pub struct Push {
    detector: PushDetector,
    threshold_m_s: f64,
    commanded: CommandHistory,
    increments: TopicPublisher<PushIncrement>,
    states: TopicPublisher<PushState>,
    events: Vec<DetectorEvent>,
    /// The state last published (phase, push id, weak shoves) and when.
    last_state: Option<(PushPhase, u64, u32)>,
    last_state_ns: u64,
}

fn phase_code(p: Phase) -> PushPhase {
    match p {
        Phase::Idle => PushPhase::Idle,
        Phase::InPush => PushPhase::InPush,
        Phase::Cooldown => PushPhase::Cooldown,
    }
}

impl Push {
    pub fn open(bus: &Bus, config: PushConfig, now_ns: u64) -> anyhow::Result<(Self, PushPorts)> {
        let detector = PushDetector::new(config.detector.clone())?;
        info!(config = ?config.detector, window_len = detector.window_len(), "hint-push: configured");
        let ports = PushPorts {
            poses: bus.subscriber(&topics::POSE)?,
            setpoints: bus.subscriber(&topics::SETPOINT)?,
        };
        let push = Self {
            detector,
            threshold_m_s: config.detector.threshold_m_s,
            commanded: CommandHistory::default(),
            increments: bus.publisher(&topics::PUSH_INCREMENT)?,
            states: bus.publisher(&topics::PUSH_STATE)?,
            events: Vec::new(),
            last_state: None,
            last_state_ns: now_ns,
        };
        info!(
            domain = bus.domain().name(),
            "hint-push: watching for pushes"
        );
        Ok((push, ports))
    }

    fn on_setpoint(&mut self, sp: &Setpoint) {
        // Only a streamed command is one the blimp tries to follow.
        let v = match sp.mode() {
            Ok(SetpointMode::Streaming) => [sp.velocity[0], sp.velocity[1]],
            _ => [0.0, 0.0],
        };
        self.commanded.push(sp.header.stamp_ns, v);
    }

    fn on_pose(&mut self, pose: &Pose) -> anyhow::Result<()> {
        let obs = Observation {
            stamp_ns: pose.header.stamp_ns,
            position: [pose.position[0], pose.position[1]],
            velocity: [pose.velocity[0], pose.velocity[1]],
            tracked: pose.is_tracked(),
        };
        let det = &mut self.detector;
        det.observe(obs, self.commanded.at(obs.stamp_ns), &mut self.events);
        // The buffer goes back after, so a pose costs no allocation.
        let mut events = std::mem::take(&mut self.events);
        for e in events.drain(..) {
            self.on_event(e)?;
        }
        self.events = events;
        Ok(())
    }

    fn on_event(&mut self, e: DetectorEvent) -> anyhow::Result<()> {
        let det = &self.detector;
        match e {
            DetectorEvent::Started { push_id } => info!(push = push_id, "push started"),
            DetectorEvent::Armed => info!("push detection armed again"),
            DetectorEvent::WeakShove {
                peak_m_s,
                duration_s,
            } => info!(
                peak_m_s = format!("{peak_m_s:.3}"),
                threshold_m_s = self.threshold_m_s,
                duration_s = format!("{duration_s:.2}"),
                seen = det.weak_shoves().0,
                "shove below the threshold: not a push"
            ),
            DetectorEvent::Increment {
                push_id,
                first_index,
                samples,
                last,
            } => {
                for m in
                    PushIncrement::split(push_id, det.window_len(), first_index, &samples, last)?
                {
                    self.increments.publish(m)?;
                }
                if last {
                    info!(
                        push = push_id,
                        samples = det.collected(),
                        peak_m_s = format!("{:.3}", det.push_peak()),
                        "push ended"
                    );
                }
            }
        }
        Ok(())
    }

    fn state(&self) -> (PushPhase, u64, u32) {
        let d = &self.detector;
        (phase_code(d.phase()), d.push_id(), d.weak_shoves().0)
    }

    fn publish_state(&mut self, now_ns: u64) {
        let d = &self.detector;
        let state = self.state();
        let window = if d.phase() == Phase::InPush {
            d.window_len()
        } else {
            0
        };
        let (weak, weak_peak) = d.weak_shoves();
        let msg = PushState::new(state.0, state.1, window, d.collected()).with_weak_shoves(
            weak,
            weak_peak as f32,
            self.threshold_m_s as f32,
        );
        if let Err(e) = self.states.publish(msg) {
            warn!(error = %e, "could not publish the push state");
        }
        self.last_state = Some(state);
        self.last_state_ns = now_ns;
    }
}

impl Service for Push {
    type Ports = PushPorts;

    fn deadline_ns(&self) -> u64 {
        self.last_state_ns + STATE_PERIOD.as_nanos() as u64
    }

    fn on_wake(&mut self, ports: &PushPorts, now_ns: u64) -> anyhow::Result<()> {
        while let Some(sp) = ports.setpoints.receive()? {
            self.on_setpoint(&sp);
        }
        while let Some(pose) = ports.poses.receive()? {
            self.on_pose(&pose)?;
        }
        if self.last_state != Some(self.state()) {
            self.publish_state(now_ns);
        }
        Ok(())
    }

    /// Nothing changed for a period: the same state again.
    fn on_tick(&mut self, _ports: &PushPorts, now_ns: u64) -> anyhow::Result<()> {
        self.publish_state(now_ns);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
