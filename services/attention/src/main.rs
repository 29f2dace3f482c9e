//! `hint-attention`: the cue router. Every spoken or pointed cue of the lab
//! arrives on `hint/cue/direction`; this gives it to one blimp on
//! `hint/<blimp>/cue/routed` (named, else last interacted with; see the
//! policy in the library) with that blimp's pose, and publishes who holds
//! the attention on `hint/cue/attention` for the monitor. The loop is
//! `hint_attention::router`.

use anyhow::{Context, Result};
use clap::Parser;
use hint_attention::config::AttentionConfig;
use hint_attention::router::Router;
use hint_attention::saved::AttentionFile;
use hint_msgs::BlimpId;
use hint_runtime::Roster;
use hint_service::{Clock, ServiceArgs, ServiceConfig, SystemClock};
use std::path::PathBuf;
use tracing::info;

/// Routes each cue to the blimp that was named, or else to the one the
/// person last pushed or named. One per lab.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// `--config` (TOML: `heartbeat_hz`), `--domain`; `--blimp` is unused
    /// (one router serves every blimp of the roster).
    #[command(flatten)]
    service: ServiceArgs,
    /// The lab's blimps (`deploy/lab/multi/blimps.toml`); without it the lab
    /// flies one blimp, "one", and every cue is for it.
    #[arg(long)]
    roster: Option<PathBuf>,
    /// Overrides the config's `heartbeat_hz`: the attention is republished
    /// at this rate when nothing changes (2).
    #[arg(long)]
    heartbeat_hz: Option<f64>,
    /// Keep who holds the attention in this file, so a restarted router
    /// carries on with it (without: it starts with nobody).
    #[arg(long, value_name = "FILE")]
    state: Option<PathBuf>,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    // Validated before anything opens: a bad value ends here, naming it.
    let mut cfg: AttentionConfig = args.service.config()?;
    if let Some(hz) = args.heartbeat_hz {
        cfg.heartbeat_hz = hz;
        cfg.validate().context("--heartbeat-hz")?;
    }
    let roster = Roster::load_or_single(args.roster.as_deref())?;
    let ids: Vec<&str> = roster.ids().map(BlimpId::as_str).collect();
    info!(blimps = ?ids, heartbeat_hz = cfg.heartbeat_hz, "hint-attention: configured");
    let bus = args.service.open_bus("hint-attention")?;
    let file = args.state.as_deref().map(AttentionFile::new);
    let (mut router, lanes) = Router::open(&bus, roster, &cfg, file, SystemClock.now_ns())?;
    hint_service::serve(&bus, &lanes, &mut router, &SystemClock)
}
