//! `hint-bridge`: forwards the configured HINT topics between this host's
//! iceoryx2 domain and Zenoh (README, "Several computers"). Its loops (one
//! Zenoh session, an inbound and an outbound thread) are `hint_bridge::bridge`.

use anyhow::{Context, Result};
use clap::Parser;
use hint_bridge::bridge::{self, BridgeOptions};
use hint_bridge::cli::Args;
use hint_msgs::BlimpId;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tracing::info;

/// Zenoh reports a refused TLS handshake (no or a foreign certificate) at
/// debug level only; the lab wants that line, so it is on unless RUST_LOG
/// says otherwise. The access-control refusal is at info already.
const DEFAULT_LOG: &str = "info,zenoh_link_tls=debug";

fn main() -> Result<()> {
    if std::env::var_os("RUST_LOG").is_none() {
        // Single-threaded still: nothing else reads the environment yet.
        std::env::set_var("RUST_LOG", DEFAULT_LOG);
    }
    hint_runtime::init_logging();
    let args = Args::parse();
    // Checked before anything opens: a bad value ends here, naming it.
    let cfg = args.config()?;
    let path = args.service.config.as_deref().unwrap_or(Path::new("."));
    let blimp = BlimpId::resolve(args.service.blimp.as_deref()).context("--blimp / HINT_BLIMP")?;
    let routes = cfg
        .routes(&blimp)
        .with_context(|| format!("in {}", path.display()))?;
    let base_dir = path
        .parent()
        .map_or_else(|| PathBuf::from("."), PathBuf::from);
    let zenoh = cfg.zenoh_config(&base_dir)?;
    if args.print_zenoh_config {
        println!("{zenoh}");
        return Ok(());
    }
    info!(config = %path.display(), mode = ?cfg.mode, listen = ?cfg.listen,
        connect = ?cfg.connect, tls_host = ?cfg.tls.as_ref().and_then(|t| t.host.clone()),
        key_prefix = %cfg.key_prefix, %blimp, streams = routes.len(), "hint-bridge: configured");
    bridge::run(BridgeOptions {
        routes,
        zenoh,
        domain: cfg.domain.clone(),
        inbound_queue: cfg.inbound_queue,
        summary_every: Duration::from_secs_f64(cfg.summary_s),
    })
}
