//! `hint-radio`: at a fixed rate, fly the committed intent ẋ = A(x − x*),
//! yield to pushes, and zero the velocity when an input goes stale.

mod command;
mod link;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use command::{decide, ControlConfig, Inputs, IntentInput, PoseInput, Reason, ReasonLog};
use hint_bus::{Bus, BusConfig};
use hint_msgs::{monotonic_ns, topics, EStop, PushPhase, Setpoint, SetpointMode};
use link::{SetpointLink, SimLink};
use serde::Deserialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Streams the committed intent's velocity to the blimp, with a safety watchdog.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Config file (TOML: `link`, `[control]`); defaults apply without one.
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long, global = true)]
    domain: Option<String>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run the radio (the default).
    Run,
    /// Engage the emergency stop: every radio stops the blimp and refuses
    /// setpoints until `estop --reset`.
    Estop {
        /// Release the emergency stop instead.
        #[arg(long)]
        reset: bool,
        /// Why, for the logs.
        #[arg(long, default_value = "operator")]
        reason: String,
    },
}

#[derive(Debug, Clone, Copy, Default, Deserialize, ValueEnum, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum LinkKind {
    /// The simulated lab (`hint-sim` reads the setpoint topic).
    #[default]
    Sim,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    #[serde(default)]
    link: LinkKind,
    #[serde(default)]
    control: ControlConfig,
}

fn mode_of(reason: Reason) -> SetpointMode {
    match reason {
        Reason::Streaming | Reason::Holding => SetpointMode::Streaming,
        Reason::Yielding(_) => SetpointMode::Yielding,
        Reason::EStop => SetpointMode::EStop,
        _ => SetpointMode::Watchdog,
    }
}

fn send_estop(bus: &Bus, reset: bool, reason: &str) -> Result<()> {
    let msg = if reset {
        EStop::reset("hint-radio estop", reason)?
    } else {
        EStop::engage("hint-radio estop", reason)?
    };
    let publisher = bus.publisher(&topics::ESTOP)?;
    publisher.publish(msg)?;
    // Stay a moment so late subscribers get it from history, then leave.
    std::thread::sleep(Duration::from_millis(300));
    info!(reset, reason, "e-stop message sent");
    Ok(())
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let file: FileConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    let bus = Bus::open(&BusConfig::new("hint-radio", args.domain.as_deref()))
        .context("opening the bus")?;
    if let Some(Cmd::Estop { reset, reason }) = &args.command {
        return send_estop(&bus, *reset, reason);
    }
    file.control.validate()?;
    let cfg = file.control;
    info!(link = ?file.link, control = ?cfg, "hint-radio: configured");
    let mut link: Box<dyn SetpointLink> = match file.link {
        LinkKind::Sim => Box::new(SimLink),
    };
    let poses = bus.subscriber(&topics::POSE)?;
    let estimates = bus.subscriber(&topics::ESTIMATE)?;
    let push_states = bus.subscriber(&topics::PUSH_STATE)?;
    let estops = bus.subscriber(&topics::ESTOP)?;
    let setpoints = bus.publisher(&topics::SETPOINT)?;
    let period = Duration::from_secs_f64(1.0 / cfg.rate_hz);
    let mut inputs = Inputs::default();
    let mut reasons = ReasonLog::default();
    let mut next_tick = Instant::now();
    info!(
        domain = bus.domain().name(),
        link = link.name(),
        "hint-radio: streaming"
    );
    loop {
        next_tick += period;
        let now = Instant::now();
        if next_tick < now {
            next_tick = now; // fell behind: don't burst to catch up
        }
        // Sleeps without spinning and returns Err on SIGTERM/SIGINT.
        if bus.node().wait(next_tick - now).is_err() {
            break;
        }
        // A publisher found dead (by anyone's dead-node cleanup) is a dead
        // upstream: drop its last value now rather than wait for it to go stale.
        if poses.take_events()?.publisher_died {
            warn!("the pose source died");
            inputs.pose = None;
        }
        if estimates.take_events()?.publisher_died {
            warn!("the filter died");
            inputs.intent = None;
        }
        if let Some(p) = poses.latest()? {
            inputs.pose = Some(PoseInput {
                stamp_ns: p.header.stamp_ns,
                position: [p.position[0], p.position[1]],
                heading: p.heading,
                tracked: p.is_tracked(),
            });
        }
        if let Some(e) = estimates.latest()? {
            inputs.intent = Some(IntentInput {
                stamp_ns: e.header.stamp_ns,
                committed_on_evidence: e.commitments > 0,
                goal: e.committed.goal_position,
                a: e.committed.a,
                seq: e.header.seq,
            });
        }
        if let Some(s) = push_states.latest()? {
            inputs.pushing = s.phase() == Ok(PushPhase::InPush);
        }
        while let Some(e) = estops.receive()? {
            if e.is_engaged() != inputs.estop {
                warn!(
                    engaged = e.is_engaged(),
                    requester = e.requester.as_str().unwrap_or("?"),
                    reason = e.reason.as_str().unwrap_or("?"),
                    "e-stop changed"
                );
                if e.is_engaged() {
                    link.stop()?;
                }
            }
            inputs.estop = e.is_engaged();
        }
        let cmd = decide(&cfg, monotonic_ns(), &inputs);
        if let Some(previous) = reasons.changed(cmd.reason) {
            if cmd.reason.is_watchdog() {
                warn!(reason = ?cmd.reason, ?previous, "watchdog: commanding zero velocity");
            } else {
                info!(reason = ?cmd.reason, ?previous, "radio mode changed");
            }
        }
        let v = cmd.velocity.unwrap_or([0.0, 0.0]);
        let mut sp = Setpoint::new(
            mode_of(cmd.reason),
            [v[0], v[1], 0.0],
            cmd.yaw_rate,
            cmd.estimate_seq,
        );
        sp.header.source_stamp_ns = cmd.pose_stamp_ns;
        setpoints.publish(sp)?;
        if let Err(e) = link.send(&cmd) {
            warn!(link = link.name(), error = %format!("{e:#}"), "link send failed");
        }
        bus.maintain();
    }
    info!("hint-radio: stopping; zero velocity, then stop");
    let stop = Setpoint::stop(SetpointMode::Watchdog);
    let _ = setpoints.publish(stop);
    link.stop()?;
    Ok(())
}
