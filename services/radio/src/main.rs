//! `hint-radio`: fly the committed intent ẋ = A(x − x*) from each new pose,
//! yield to pushes, and zero the velocity when an input goes stale (the loop
//! is `hint_radio::service`).

use anyhow::Result;
use clap::{Parser, Subcommand};
use hint_radio::config::RadioConfig;
use hint_radio::estop_latch::EStopLatch;
use hint_service::ServiceArgs;
use std::path::PathBuf;
use tracing::info;

/// Streams the committed intent's velocity to the blimp, with a safety watchdog.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    #[command(subcommand)]
    command: Option<Cmd>,
    /// `--config` (TOML: `link`, `[control]`, `[crazyflie]`), `--domain`, `--blimp`.
    #[command(flatten)]
    service: ServiceArgs,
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
    let latch = args.estop_latch.as_deref().map(EStopLatch::new);
    if let Some(Cmd::Estop { reset, reason }) = &args.command {
        // The e-stop needs no config: a broken one must not keep it from stopping.
        let bus = args.service.open_bus("hint-radio")?;
        return hint_radio::estop_latch::send_estop(&bus, *reset, reason, latch.as_ref());
    }
    // Validated before anything opens: a bad value ends here, naming it.
    let file: RadioConfig = args.service.config()?;
    let bus = args.service.open_bus("hint-radio")?;
    info!(link = ?file.link, control = ?file.control, crazyflie = ?file.crazyflie, "hint-radio: configured");
    let link = hint_radio::link::open(&file)?;
    hint_radio::service::run(&bus, file.control, link, latch)
}
