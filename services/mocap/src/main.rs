//! `hint-mocap`: OptiTrack Motive (NatNet) → `hint/<blimp>/mocap/pose`, one
//! stream per tracked rigid body. The loop is `hint_mocap::service`.

use anyhow::{Context, Result};
use clap::Parser;
use hint_mocap::cli::{Args, Cmd};
use hint_mocap::config::MocapConfig;
use hint_mocap::natnet;
use hint_mocap::service::{Mocap, NatNet};
use hint_mocap::sockets::NatNetSockets;
use hint_service::{Clock, SystemClock};
use tracing::info;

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
        .service
        .config
        .as_ref()
        .context("--config is required (server address, rigid body, up axis; see --help)")?;
    // Validated before anything opens: a bad value ends here, naming it.
    let cfg: MocapConfig = args.service.config()?;
    info!(config = ?cfg, "hint-mocap: configured");
    let bus = args.service.open_bus("hint-mocap")?;
    let mut mocap = Mocap::open(&bus, cfg.clone(), SystemClock.now_ns())
        .with_context(|| format!("in {}", path.display()))?;
    let sockets = NatNetSockets::open(&cfg)?;
    info!(domain = bus.domain().name(), command_socket = ?sockets.local_command_addr(),
        mode = ?cfg.mode, server = ?cfg.server_address, "hint-mocap: connecting");
    hint_mocap::service::run(&bus, &mut mocap, &NatNet(Box::new(sockets)), &SystemClock)
}
