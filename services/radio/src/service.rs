//! The radio as a service: wake on any input, decide at once, publish the
//! setpoint and hand it to the link. A new pose steers within the same
//! wake-up (no tick to wait for); the link keeps its own rate (the newest
//! command wins). The tick remains only as the watchdog's heartbeat: when
//! no input arrives for one period, the radio decides on what it has, so a
//! silent upstream still ends in zero velocity. The loop itself is
//! `hint_service::serve`; the tests run it on a mock clock.

use crate::command::{decide, Command, ControlConfig, Inputs, Reason, ReasonLog};
use crate::estop_latch::{EStopLatch, Latched};
use crate::inputs::{Deaths, EStopOrder, InputPorts};
use crate::link::SetpointLink;
use hint_bus::{Bus, BusError, TopicPublisher};
use hint_msgs::{topics, Setpoint, SetpointMode};
use hint_service::{Cadence, Clock, Service, SystemClock};
use tracing::{info, warn};

fn mode_of(reason: Reason) -> SetpointMode {
    match reason {
        Reason::Streaming | Reason::Holding => SetpointMode::Streaming,
        Reason::Yielding(_) => SetpointMode::Yielding,
        Reason::EStop => SetpointMode::EStop,
        _ => SetpointMode::Watchdog,
    }
}

/// The setpoint message of a command.
pub fn setpoint_of(cmd: &Command) -> Setpoint {
    let v = cmd.velocity.unwrap_or([0.0, 0.0]);
    let mut sp = Setpoint::new(
        mode_of(cmd.reason),
        [v[0], v[1], 0.0],
        cmd.yaw_rate,
        cmd.estimate_seq,
    );
    sp.header.source_stamp_ns = cmd.pose_stamp_ns;
    sp.pose_received_ns = cmd.pose_received_ns;
    sp
}

/// Everything the loop holds besides its input ports.
pub struct Radio {
    cfg: ControlConfig,
    link: Box<dyn SetpointLink>,
    latch: Option<EStopLatch>,
    setpoints: TopicPublisher<Setpoint>,
    inputs: Inputs,
    reasons: ReasonLog,
    deaths: Deaths,
    /// When it last decided, and the longest it waits to decide again.
    last_decided_ns: u64,
    heartbeat_ns: u64,
    /// When the poses come (`control.pose_poll_us`): around the next one the
    /// loop polls instead of sleeping.
    poses: Cadence,
}

impl Radio {
    /// The radio and its input ports on `bus`, started at `now_ns`; an
    /// e-stop latched before this process engages at once.
    pub fn open(
        bus: &Bus,
        cfg: ControlConfig,
        link: Box<dyn SetpointLink>,
        latch: Option<EStopLatch>,
        now_ns: u64,
    ) -> anyhow::Result<(Self, InputPorts)> {
        let ports = InputPorts::open(bus)?;
        let mut radio = Radio {
            heartbeat_ns: (1e9 / cfg.rate_hz) as u64,
            poses: Cadence::new((cfg.pose_poll_us * 1e3) as u64),
            cfg,
            link,
            latch,
            setpoints: bus.publisher(&topics::SETPOINT)?,
            inputs: Inputs::default(),
            reasons: ReasonLog::default(),
            deaths: Deaths::default(),
            last_decided_ns: now_ns,
        };
        radio.restore_latch();
        info!(
            domain = bus.domain().name(),
            link = radio.link.name(),
            "hint-radio: streaming"
        );
        Ok((radio, ports))
    }

    fn link_failed(&self, what: &str, err: anyhow::Error) {
        warn!(link = self.link.name(), error = %format!("{err:#}"), "link {what} failed");
    }

    /// An engaged latch from before this process: start stopped.
    fn restore_latch(&mut self) {
        let Some(latch) = &self.latch else { return };
        if let Latched::Engaged { requester, reason } = latch.read() {
            warn!(file = %latch.path().display(), requester, reason,
                "e-stop engaged before this radio started: stopped until `hint-radio estop --reset`");
            self.inputs.estop = true;
            if let Err(err) = self.link.estop(true) {
                self.link_failed("e-stop", err);
            }
        }
    }

    fn on_estop(&mut self, order: &EStopOrder) {
        warn!(
            engaged = order.engaged,
            requester = order.requester,
            reason = order.reason,
            "e-stop changed"
        );
        if let Err(err) = self.link.estop(order.engaged) {
            self.link_failed("e-stop", err);
        }
        if let Some(latch) = &self.latch {
            let kept = if order.engaged {
                latch.engage(&order.requester, &order.reason)
            } else {
                latch.release()
            };
            // The radio stops the blimp either way; only a restart would
            // forget, so this is worth a loud line, not a crash.
            if let Err(err) = kept {
                warn!(error = %err, "e-stop not latched: a restarted radio will not know");
            }
        }
    }

    /// Decide on the inputs held at `now_ns`, publish, and hand it to the link.
    fn steer(&mut self, now_ns: u64) -> anyhow::Result<()> {
        let cmd = decide(&self.cfg, now_ns, &self.inputs);
        self.last_decided_ns = now_ns;
        self.setpoints.publish(setpoint_of(&cmd))?;
        if let Err(err) = self.link.send(&cmd) {
            self.link_failed("send", err);
        }
        if let Some(previous) = self.reasons.changed(cmd.reason) {
            if cmd.reason.is_watchdog() {
                warn!(reason = ?cmd.reason, ?previous, "watchdog: commanding zero velocity");
            } else {
                info!(reason = ?cmd.reason, ?previous, "radio mode changed");
            }
        }
        Ok(())
    }
}

impl Service for Radio {
    type Ports = InputPorts;

    /// The heartbeat: with no input for one period the radio decides on
    /// what it holds, so a silent upstream still ends in zero velocity.
    fn deadline_ns(&self) -> u64 {
        self.last_decided_ns + self.heartbeat_ns
    }

    fn poll_window_ns(&self) -> Option<(u64, u64)> {
        self.poses.window_ns()
    }

    fn take_events(&mut self, ports: &InputPorts) -> Result<(), BusError> {
        ports.take_events(&mut self.deaths)
    }

    /// Every input that changed something is decided on at once.
    fn on_wake(&mut self, ports: &InputPorts, now_ns: u64) -> anyhow::Result<()> {
        let link = &mut self.link;
        let mut pose_came = false;
        let (changed, estop) = ports.drain(&mut self.inputs, &mut self.deaths, now_ns, |p| {
            pose_came = true;
            if let Err(err) = link.forward_pose(p) {
                warn!(link = link.name(), error = %format!("{err:#}"), "link pose forward failed");
            }
        })?;
        if pose_came {
            self.poses.arrived(now_ns);
        }
        if let Some(order) = &estop {
            self.on_estop(order);
        }
        if changed.any() {
            self.steer(now_ns)?;
        }
        Ok(())
    }

    fn on_tick(&mut self, _ports: &InputPorts, now_ns: u64) -> anyhow::Result<()> {
        self.steer(now_ns)
    }

    /// Zero velocity, then stop the link.
    fn on_stop(&mut self, _ports: &InputPorts) -> anyhow::Result<()> {
        info!("hint-radio: stopping; zero velocity, then stop");
        let _ = self
            .setpoints
            .publish(Setpoint::stop(SetpointMode::Watchdog));
        self.link.shutdown()
    }
}

/// Runs the radio until SIGTERM/SIGINT, then commands zero and closes the link.
pub fn run(
    bus: &Bus,
    cfg: ControlConfig,
    link: Box<dyn SetpointLink>,
    latch: Option<EStopLatch>,
) -> anyhow::Result<()> {
    let (mut radio, ports) = Radio::open(bus, cfg, link, latch, SystemClock.now_ns())?;
    hint_service::serve(bus, &ports, &mut radio, &SystemClock)
}

#[cfg(test)]
mod tests;
