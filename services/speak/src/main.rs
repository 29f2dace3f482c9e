//! `hint-speak`: says the blimps' questions. Questions in (every blimp's,
//! lab-wide), espeak-ng out (or a WAV file, or only the log), and what was
//! said on `hint/speak/said`. The service is `service::Speak` on the
//! `hint-service` runtime; the engines are in `speaker`.

mod service;
mod speaker;

use anyhow::{Context, Result};
use clap::Parser;
use hint_service::{Clock, ServiceArgs, SystemClock};
use service::{Speak, SpeakConfig};

/// Says the robot's questions ("Do you mean the door or the window?").
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// `--config` (TOML, `[speech]` table), `--domain`, `--blimp` (unused:
    /// one speaker serves every blimp).
    #[command(flatten)]
    service: ServiceArgs,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let config: SpeakConfig = args.service.config()?;
    tracing::info!(config = ?config.speech, "hint-speak: configured");
    let speaker = config.speech.speaker().context("the speech engine")?;
    let bus = args.service.open_bus("hint-speak")?;
    let (mut speak, ports) = Speak::open(&bus, speaker, SystemClock.now_ns())?;
    hint_service::serve(&bus, &ports, &mut speak, &SystemClock)
}
