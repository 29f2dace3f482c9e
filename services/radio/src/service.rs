//! The radio's loop: wake on any input, decide at once, publish the
//! setpoint and hand it to the link. A new pose steers within the same
//! wake-up (no tick to wait for); the link keeps its own rate (the newest
//! command wins). The tick remains only as the watchdog's heartbeat: when
//! no input arrives for one period, the radio decides on what it has, so a
//! silent upstream still ends in zero velocity.

use crate::command::{decide, Command, ControlConfig, Inputs, Reason, ReasonLog};
use crate::estop_latch::{EStopLatch, Latched};
use crate::inputs::{Deaths, EStopOrder, InputPorts};
use crate::link::SetpointLink;
use hint_bus::{Bus, TopicPublisher};
use hint_msgs::{monotonic_ns, topics, Setpoint, SetpointMode};
use std::time::{Duration, Instant};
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
struct Radio {
    cfg: ControlConfig,
    link: Box<dyn SetpointLink>,
    latch: Option<EStopLatch>,
    setpoints: TopicPublisher<Setpoint>,
    inputs: Inputs,
    reasons: ReasonLog,
    last_decided: Instant,
}

impl Radio {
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

    /// Decide on the inputs held now, publish, and hand it to the link.
    fn steer(&mut self) -> anyhow::Result<()> {
        let cmd = decide(&self.cfg, monotonic_ns(), &self.inputs);
        self.last_decided = Instant::now();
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

/// Runs the radio until SIGTERM/SIGINT, then commands zero and closes the link.
pub fn run(
    bus: &Bus,
    cfg: ControlConfig,
    link: Box<dyn SetpointLink>,
    latch: Option<EStopLatch>,
) -> anyhow::Result<()> {
    let ports = InputPorts::open(bus)?;
    let heartbeat = Duration::from_secs_f64(1.0 / cfg.rate_hz);
    let mut radio = Radio {
        cfg,
        link,
        latch,
        setpoints: bus.publisher(&topics::SETPOINT)?,
        inputs: Inputs::default(),
        reasons: ReasonLog::default(),
        last_decided: Instant::now(),
    };
    radio.restore_latch();
    let waitset = bus.waitset()?;
    let _guards = ports.attach(&waitset)?;
    let mut deaths = Deaths::default();
    info!(
        domain = bus.domain().name(),
        link = radio.link.name(),
        "hint-radio: streaming"
    );
    loop {
        let timeout = (radio.last_decided + heartbeat).saturating_duration_since(Instant::now());
        let go_on = hint_bus::serve_once(&waitset, timeout, || ports.take_events(&mut deaths))?;
        if !go_on || bus.stop_requested() {
            break;
        }
        let link = &mut radio.link;
        let (changed, estop) = ports.drain(&mut radio.inputs, &mut deaths, |p| {
            if let Err(err) = link.forward_pose(p) {
                warn!(link = link.name(), error = %format!("{err:#}"), "link pose forward failed");
            }
        })?;
        if let Some(order) = &estop {
            radio.on_estop(order);
        }
        if changed.any() || radio.last_decided.elapsed() >= heartbeat {
            radio.steer()?;
        }
        bus.maintain();
    }
    info!("hint-radio: stopping; zero velocity, then stop");
    let _ = radio
        .setpoints
        .publish(Setpoint::stop(SetpointMode::Watchdog));
    radio.link.shutdown()
}
