//! `hint-radio`: at a fixed rate, fly the committed intent ẋ = A(x − x*),
//! yield to pushes, and zero the velocity when an input goes stale.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hint_bus::{Bus, BusConfig};
use hint_msgs::{monotonic_ns, topics, EStop, Pose, PushPhase, Setpoint, SetpointMode};
use hint_radio::command::{decide, Inputs, IntentInput, PoseInput, Reason, ReasonLog};
use hint_radio::config::{LinkKind, RadioConfig};
use hint_radio::crazyflie::CrazyflieLink;
use hint_radio::estop_latch::{EStopLatch, Latched};
use hint_radio::link::{SetpointLink, SimLink};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Streams the committed intent's velocity to the blimp, with a safety watchdog.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Config file (TOML: `link`, `[control]`, `[crazyflie]`); defaults apply without one.
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long, global = true)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long, global = true)]
    blimp: Option<String>,
    /// Keep an engaged e-stop in this file (one per radio), so a radio
    /// restarted after a crash comes back stopped; `estop` given the same
    /// file engages or resets it even while the radio is down.
    #[arg(long, global = true, value_name = "FILE")]
    estop_latch: Option<PathBuf>,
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
    /// Serve a fake Crazyflie on UDP, to try `uri = "udp://…"` without
    /// hardware; logs what it received once a second (no bus).
    FakeCrazyflie {
        #[arg(long, default_value = "127.0.0.1:19850")]
        listen: std::net::SocketAddr,
    },
}

/// The fake Crazyflie of the tests, as a process.
fn serve_fake(listen: std::net::SocketAddr) -> Result<()> {
    use hint_radio::crazyflie::fake::{Event, FakeCrazyflie, Uplink};
    let fake = FakeCrazyflie::new();
    let addr = fake
        .serve_udp_in_background(listen)
        .with_context(|| format!("listening on {listen}"))?;
    info!(%addr, "fake Crazyflie listening (uri = \"udp://{addr}\")");
    let mut seen = 0;
    loop {
        std::thread::sleep(Duration::from_secs(1));
        let records = fake.records();
        let new = &records[seen..];
        seen = records.len();
        let count = |f: fn(&Uplink) -> bool| {
            new.iter()
                .filter(|r| matches!(r.event, Event::Received { uplink, .. } if f(&uplink)))
                .count()
        };
        let setpoints = count(|u| matches!(u, Uplink::VelocityWorld { .. }));
        let poses = count(|u| matches!(u, Uplink::ExternalPose { .. }));
        info!(setpoints, poses, state = ?fake.state(), "fake Crazyflie: last second");
    }
}

fn pose_input(p: &Pose) -> PoseInput {
    PoseInput {
        stamp_ns: p.header.stamp_ns,
        position: [p.position[0], p.position[1]],
        heading: p.heading,
        tracked: p.is_tracked(),
    }
}

fn mode_of(reason: Reason) -> SetpointMode {
    match reason {
        Reason::Streaming | Reason::Holding => SetpointMode::Streaming,
        Reason::Yielding(_) => SetpointMode::Yielding,
        Reason::EStop => SetpointMode::EStop,
        _ => SetpointMode::Watchdog,
    }
}

fn send_estop(bus: &Bus, reset: bool, reason: &str, latch: Option<&EStopLatch>) -> Result<()> {
    if let Some(latch) = latch {
        if reset {
            latch.release()?;
        } else {
            latch.engage("hint-radio estop", reason)?;
        }
    }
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
    if let Some(Cmd::FakeCrazyflie { listen }) = &args.command {
        return serve_fake(*listen);
    }
    let file: RadioConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    let bus = Bus::open(
        &BusConfig::new("hint-radio", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let latch = args.estop_latch.as_deref().map(EStopLatch::new);
    if let Some(Cmd::Estop { reset, reason }) = &args.command {
        return send_estop(&bus, *reset, reason, latch.as_ref());
    }
    file.validate()?;
    info!(link = ?file.link, control = ?file.control, crazyflie = ?file.crazyflie, "hint-radio: configured");
    let mut link: Box<dyn SetpointLink> = match file.link {
        LinkKind::Sim => Box::new(SimLink),
        LinkKind::Crazyflie => Box::new(CrazyflieLink::start(file.crazyflie())?),
    };
    let cfg = file.control;
    let poses = bus.subscriber(&topics::POSE)?;
    let estimates = bus.subscriber(&topics::ESTIMATE)?;
    let push_states = bus.subscriber(&topics::PUSH_STATE)?;
    let estops = bus.subscriber(&topics::ESTOP)?;
    let setpoints = bus.publisher(&topics::SETPOINT)?;
    let period = Duration::from_secs_f64(1.0 / cfg.rate_hz);
    let mut inputs = Inputs::default();
    if let Some(latch) = &latch {
        if let Latched::Engaged { requester, reason } = latch.read() {
            warn!(file = %latch.path().display(), requester, reason,
                "e-stop engaged before this radio started: stopped until `hint-radio estop --reset`");
            inputs.estop = true;
            if let Err(err) = link.estop(true) {
                warn!(link = link.name(), error = %format!("{err:#}"), "link e-stop failed");
            }
        }
    }
    let mut reasons = ReasonLog::default();
    let mut next_tick = Instant::now();
    info!(
        domain = bus.domain().name(),
        link = link.name(),
        "hint-radio: streaming"
    );
    'ticks: loop {
        next_tick += period;
        if next_tick < Instant::now() {
            next_tick = Instant::now(); // fell behind: don't burst to catch up
        }
        // Until the tick, forward each pose as it arrives (the link's robot
        // may fuse them at the mocap rate). Blocks without spinning; a
        // SIGTERM/SIGINT cuts the wait short.
        loop {
            let now = Instant::now();
            if bus.stop_requested() {
                break 'ticks;
            }
            if now >= next_tick {
                break;
            }
            // A publisher found dead (by anyone's dead-node cleanup) is a dead
            // upstream: drop its last value now rather than wait for it to go stale.
            if poses.wait(next_tick - now)?.publisher_died {
                warn!("the pose source died");
                inputs.pose = None;
            }
            while let Some(p) = poses.receive()? {
                inputs.pose = Some(pose_input(&p));
                if let Err(e) = link.forward_pose(&p) {
                    warn!(link = link.name(), error = %format!("{e:#}"), "link pose forward failed");
                }
            }
        }
        if estimates.take_events()?.publisher_died {
            warn!("the filter died");
            inputs.intent = None;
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
                if let Err(err) = link.estop(e.is_engaged()) {
                    warn!(link = link.name(), error = %format!("{err:#}"), "link e-stop failed");
                }
                if let Some(latch) = &latch {
                    let kept = if e.is_engaged() {
                        latch.engage(
                            e.requester.as_str().unwrap_or("?"),
                            e.reason.as_str().unwrap_or("?"),
                        )
                    } else {
                        latch.release()
                    };
                    // The radio stops the blimp either way; only a restart
                    // would forget, so this is worth a loud line, not a crash.
                    if let Err(err) = kept {
                        warn!(error = %err, "e-stop not latched: a restarted radio will not know");
                    }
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
    link.shutdown()?;
    Ok(())
}
