//! `hint-push`: push detection. Poses and the radio's setpoints in; push
//! increments (at the filter step rate) and the detector's state out. The
//! service is `service::Push` on the `hint-service` runtime.

mod commanded;
mod detector;
mod service;

use anyhow::Result;
use clap::Parser;
use hint_service::{Clock, ServiceArgs, SystemClock};
use service::{Push, PushConfig};

/// Detects pushes: the measured velocity leaving the commanded one.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// `--config` (TOML, `[detector]` table), `--domain`, `--blimp`.
    #[command(flatten)]
    service: ServiceArgs,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let config: PushConfig = args.service.config()?;
    let bus = args.service.open_bus("hint-push")?;
    let (mut push, ports) = Push::open(&bus, config, SystemClock.now_ns())?;
    hint_service::serve(&bus, &ports, &mut push, &SystemClock)
}
