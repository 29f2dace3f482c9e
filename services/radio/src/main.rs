//! `hint-radio`: fly the committed intent ẋ = A(x − x*) from each new pose,
//! yield to pushes, and zero the velocity when an input goes stale (the loop
//! is `hint_radio::service`).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use hint_bus::{Bus, BusConfig};
use hint_radio::config::RadioConfig;
use hint_radio::estop_latch::EStopLatch;
use std::path::PathBuf;
use tracing::info;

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

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    if let Some(Cmd::FakeCrazyflie { listen }) = &args.command {
        #[cfg(feature = "crazyflie")]
        return hint_radio::crazyflie::fake::serve_and_log(*listen);
        #[cfg(not(feature = "crazyflie"))]
        anyhow::bail!(
            "fake-crazyflie {listen}: this hint-radio was built without the `crazyflie` feature"
        );
    }
    let file: RadioConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    let bus = Bus::open(
        &BusConfig::new("hint-radio", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let latch = args.estop_latch.as_deref().map(EStopLatch::new);
    if let Some(Cmd::Estop { reset, reason }) = &args.command {
        return hint_radio::estop_latch::send_estop(&bus, *reset, reason, latch.as_ref());
    }
    file.validate()?;
    info!(link = ?file.link, control = ?file.control, crazyflie = ?file.crazyflie, "hint-radio: configured");
    let link = hint_radio::link::open(&file)?;
    hint_radio::service::run(&bus, file.control, link, latch)
}
