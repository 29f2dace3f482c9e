//! `hint-mocap`: OptiTrack Motive (NatNet) → `hint/<blimp>/mocap/pose`, one
//! stream per tracked rigid body.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hint_bus::{Bus, BusConfig};
use hint_mocap::config::{MocapConfig, StreamMode};
use hint_mocap::natnet::{self, Version};
use hint_mocap::session::Session;
use hint_mocap::sockets::NatNetSockets;
use hint_mocap::throttle::LogThrottle;
use hint_msgs::{monotonic_ns, topics};
use std::path::PathBuf;
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Streams tracked rigid bodies' poses from OptiTrack Motive (NatNet 3.x/4.x)
/// to `hint/<blimp>/mocap/pose`, one stream per body, in our z-up world with
/// an estimated velocity.
///
/// The config (TOML) sets: server_address (Motive; omit to discover it),
/// local_address, command_port (1510), data_port (1511), multicast_group
/// (239.255.42.99), mode ("multicast" | "unicast"), up_axis ("y" = Motive's
/// default | "z"), rate_band_hz ([100, 140]), velocity_window (7 frames),
/// stale_after_ms (50), max_gap_frames (5), keepalive_ms (1000),
/// connect_retry_ms (1000); and the bodies: either rigid_body (a Motive name)
/// or rigid_body_id, one body for --blimp, or one `[[body]]` table per blimp:
/// `{ blimp = "two", rigid_body = "Blimp2" }` or `{ blimp = "two",
/// rigid_body_id = 2 }`.
#[derive(Parser, Debug)]
#[command(version, about, long_about)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// Config file (TOML, see above). Required to run.
    #[arg(long, global = true)]
    config: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long, global = true)]
    domain: Option<String>,
    /// The blimp of a top-level `rigid_body`/`rigid_body_id`: its poses go to
    /// `hint/<blimp>/mocap/pose` (else $HINT_BLIMP, else "one"). `[[body]]`
    /// tables name their own blimps.
    #[arg(long, global = true)]
    blimp: Option<String>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Connect to Motive and publish poses (the default).
    Run,
    /// Decode one NatNet packet file (a UDP payload) and print it.
    Decode {
        file: PathBuf,
        /// The server's NatNet version, for frames and model definitions.
        #[arg(long, default_value = "3.0")]
        natnet: Version,
    },
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    if let Some(Cmd::Decode { file, natnet }) = &args.command {
        let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
        let message = natnet::decode(&bytes, *natnet).context("decoding")?;
        println!("{message:#?}");
        return Ok(());
    }
    let path = args
        .config
        .context("--config is required (server address, rigid body, up axis; see --help)")?;
    let cfg: MocapConfig = hint_runtime::load_toml(&path)?;
    cfg.validate()
        .with_context(|| format!("in {}", path.display()))?;
    info!(config = ?cfg, "hint-mocap: configured");

    let bus = Bus::open(
        &BusConfig::new("hint-mocap", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let mut session = Session::new(cfg.clone(), bus.blimp(), Instant::now())
        .with_context(|| format!("in {}", path.display()))?;
    // One publisher per body, on its blimp's topic, in the session's body order.
    let mut poses = Vec::new();
    for b in session.bodies() {
        info!(blimp = %b.blimp, body = %b.selector, topic = topics::POSE.service_name(&b.blimp),
            "hint-mocap: publishing");
        poses.push(bus.publisher_for(&topics::POSE, &b.blimp)?);
    }
    let sockets = NatNetSockets::open(&cfg)?;
    info!(domain = bus.domain().name(), command_socket = ?sockets.local_command_addr(),
        mode = ?cfg.mode, server = ?cfg.server_address, "hint-mocap: connecting");
    let unicast = cfg.mode == StreamMode::Unicast;
    let server = cfg
        .server_address
        .map(|ip| std::net::SocketAddr::from((ip, cfg.command_port)));
    // Timers run at least this often; a datagram wakes the loop at once.
    let tick = Duration::from_millis(5);
    let mut next_tick = Instant::now();
    // The tracker publishes only poses the contract allows; a publish the
    // bus still refuses (a full or broken port) loses that pose, not the
    // service: counted, logged at most once a second.
    let mut refused_publishes = LogThrottle::new(Duration::from_secs(1));
    loop {
        if bus.stop_requested() {
            break;
        }
        let step = match sockets
            .received
            .recv_timeout(next_tick.saturating_duration_since(Instant::now()))
        {
            Ok(d) => session.on_datagram(&d, Instant::now()),
            Err(RecvTimeoutError::Timeout) => {
                next_tick = Instant::now() + tick;
                session.on_tick(Instant::now(), monotonic_ns())
            }
            Err(RecvTimeoutError::Disconnected) => {
                anyhow::bail!("the NatNet socket readers stopped")
            }
        };
        for (bytes, to) in &step.send {
            if let Err(e) = sockets.send(bytes, *to) {
                tracing::debug!(%to, error = %e, "NatNet send failed");
            }
        }
        for p in step.poses {
            if let Err(e) = poses[p.body].publish(p.pose) {
                if let Some(n) = refused_publishes.note(monotonic_ns()) {
                    warn!(blimp = %session.bodies()[p.body].blimp, error = %e, refused = n,
                        refused_total = refused_publishes.total, "the bus refused a pose: dropped");
                }
            }
        }
        bus.maintain();
    }
    for b in session.bodies() {
        let s = &b.tracker.stats;
        info!(
            blimp = %b.blimp,
            frames = s.frames,
            dropped = s.dropped,
            lost = s.lost,
            refused = s.refused,
            renumbered = s.renumbered,
            malformed = session.counters.malformed,
            refused_publishes = refused_publishes.total,
            "hint-mocap: stopping"
        );
    }
    if let (true, Some(server)) = (unicast, server) {
        let _ = sockets.send(&natnet::request::disconnect(), server);
    }
    Ok(())
}
