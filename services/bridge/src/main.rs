//! `hint-bridge`: forwards the configured HINT topics between this host's
//! iceoryx2 domain and Zenoh (README, "Several computers").

use anyhow::{Context, Result};
use clap::Parser;
use hint_bridge::bridge::{self, BridgeOptions};
use hint_bridge::config::BridgeConfig;
use hint_msgs::BlimpId;
use std::path::PathBuf;
use std::time::Duration;
use tracing::info;

/// Forwards chosen HINT topics between the local iceoryx2 domain and Zenoh
/// (peer mode on the LAN, or through a router), over mutual TLS with
/// Zenoh's access control.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// The bridge's TOML (deploy/bridge/*.toml): topics, directions, keys,
    /// endpoints, certificates.
    #[arg(long)]
    config: PathBuf,
    /// iceoryx2 domain (else $HINT_DOMAIN, else the config's, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// This bridge's blimp: the streams of a per-blimp `[[forward]]` that
    /// names no `blimps` (and the config has no `blimps`). Else $HINT_BLIMP,
    /// else "one".
    #[arg(long)]
    blimp: Option<String>,
    /// Listen on this Zenoh endpoint instead of the config's (repeatable),
    /// e.g. tls/10.0.0.1:7447.
    #[arg(long)]
    listen: Vec<String>,
    /// Connect to this Zenoh endpoint instead of the config's (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// This host's certificate name instead of the config's `tls.host`.
    #[arg(long)]
    host: Option<String>,
    /// No UDP multicast scouting, whatever the config says (peers only
    /// through --connect and gossip).
    #[arg(long)]
    no_multicast_scouting: bool,
    /// Print the Zenoh configuration the bridge would use, and exit.
    #[arg(long)]
    print_zenoh_config: bool,
}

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
    let mut cfg: BridgeConfig = hint_runtime::load_toml(&args.config)?;
    if !args.listen.is_empty() {
        cfg.listen = args.listen.clone();
    }
    if !args.connect.is_empty() {
        cfg.connect = args.connect.clone();
    }
    if let (Some(host), Some(tls)) = (&args.host, cfg.tls.as_mut()) {
        tls.host = Some(host.clone());
    }
    if args.no_multicast_scouting {
        cfg.scouting_multicast = false;
    }
    if args.domain.is_some() {
        cfg.domain = args.domain.clone();
    }
    let blimp = BlimpId::resolve(args.blimp.as_deref()).context("--blimp / HINT_BLIMP")?;
    let routes = cfg
        .routes(&blimp)
        .with_context(|| format!("in {}", args.config.display()))?;
    let base_dir = args
        .config
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let zenoh = cfg.zenoh_config(&base_dir)?;
    if args.print_zenoh_config {
        println!("{zenoh}");
        return Ok(());
    }
    info!(config = %args.config.display(), mode = ?cfg.mode, listen = ?cfg.listen,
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
