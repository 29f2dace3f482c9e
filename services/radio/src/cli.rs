//! `hint-radio`'s command line.

use clap::{Parser, Subcommand};
use hint_service::ServiceArgs;
use std::path::PathBuf;

/// Streams the committed intent's velocity to the blimp, with a safety watchdog.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Cmd>,
    /// `--config` (TOML: `link`, `[control]`, `[crazyflie]`), `--domain`, `--blimp`.
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Keep an engaged e-stop in this file (one per radio), so a radio
    /// restarted after a crash comes back stopped; `estop` given the same
    /// file engages or resets it even while the radio is down.
    #[arg(long, global = true, value_name = "FILE")]
    pub estop_latch: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum Cmd {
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
