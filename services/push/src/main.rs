//! `hint-push`: push detection. Poses and the radio's setpoints in; push
//! increments (at the filter step rate) and the detector's state out.

mod commanded;
mod detector;

use anyhow::{Context, Result};
use clap::Parser;
use commanded::CommandHistory;
use detector::{DetectorConfig, DetectorEvent, Observation, Phase, PushDetector};
use hint_bus::{Bus, BusConfig};
use hint_msgs::{topics, PushIncrement, PushPhase, PushState, SetpointMode};
use serde::Deserialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Detects pushes: the measured velocity leaving the commanded one.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// Config file (TOML, `[detector]` table); defaults apply without one.
    #[arg(long)]
    config: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileConfig {
    #[serde(default)]
    detector: DetectorConfig,
}

/// The push state is republished at this rate even without change, so a
/// late joiner or a watchdog sees it.
const STATE_PERIOD: Duration = Duration::from_millis(100);

fn phase_code(p: Phase) -> PushPhase {
    match p {
        Phase::Idle => PushPhase::Idle,
        Phase::InPush => PushPhase::InPush,
        Phase::Cooldown => PushPhase::Cooldown,
    }
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let cfg: FileConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    let mut det = PushDetector::new(cfg.detector.clone())?;
    info!(config = ?cfg.detector, window_len = det.window_len(), "hint-push: configured");
    let bus = Bus::open(
        &BusConfig::new("hint-push", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let poses = bus.subscriber(&topics::POSE)?;
    let setpoints = bus.subscriber(&topics::SETPOINT)?;
    let increments = bus.publisher(&topics::PUSH_INCREMENT)?;
    let states = bus.publisher(&topics::PUSH_STATE)?;
    let mut commanded = CommandHistory::default();
    let mut events = Vec::new();
    let mut last_state: Option<(PushPhase, u64, u32)> = None;
    let mut last_state_at = Instant::now();
    info!(
        domain = bus.domain().name(),
        "hint-push: watching for pushes"
    );
    loop {
        // iceoryx2 turns SIGTERM/SIGINT into a request; honour it between waits.
        if bus.stop_requested() {
            info!("hint-push: stopping");
            return Ok(());
        }
        poses.wait(STATE_PERIOD)?;
        while let Some(sp) = setpoints.receive()? {
            // Only a streamed command is one the blimp tries to follow.
            let v = match sp.mode() {
                Ok(SetpointMode::Streaming) => [sp.velocity[0], sp.velocity[1]],
                _ => [0.0, 0.0],
            };
            commanded.push(sp.header.stamp_ns, v);
        }
        while let Some(pose) = poses.receive()? {
            let obs = Observation {
                stamp_ns: pose.header.stamp_ns,
                position: [pose.position[0], pose.position[1]],
                velocity: [pose.velocity[0], pose.velocity[1]],
                tracked: pose.is_tracked(),
            };
            det.observe(obs, commanded.at(obs.stamp_ns), &mut events);
            for e in events.drain(..) {
                match e {
                    DetectorEvent::Started { push_id } => info!(push = push_id, "push started"),
                    DetectorEvent::Armed => info!("push detection armed again"),
                    DetectorEvent::WeakShove {
                        peak_m_s,
                        duration_s,
                    } => info!(
                        peak_m_s = format!("{peak_m_s:.3}"),
                        threshold_m_s = cfg.detector.threshold_m_s,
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
                        for m in PushIncrement::split(
                            push_id,
                            det.window_len(),
                            first_index,
                            &samples,
                            last,
                        )? {
                            increments.publish(m)?;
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
            }
        }
        let state = (phase_code(det.phase()), det.push_id(), det.weak_shoves().0);
        if last_state != Some(state) || last_state_at.elapsed() >= STATE_PERIOD {
            let window = if det.phase() == Phase::InPush {
                det.window_len()
            } else {
                0
            };
            let (weak, weak_peak) = det.weak_shoves();
            let msg = PushState::new(state.0, state.1, window, det.collected()).with_weak_shoves(
                weak,
                weak_peak as f32,
                cfg.detector.threshold_m_s as f32,
            );
            if let Err(e) = states.publish(msg) {
                warn!(error = %e, "could not publish the push state");
            }
            last_state = Some(state);
            last_state_at = Instant::now();
        }
        bus.maintain();
    }
}
