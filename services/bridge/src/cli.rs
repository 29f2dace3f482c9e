//! `hint-bridge`'s flags, and the config they settle.

use crate::config::BridgeConfig;
use anyhow::Context;
use hint_service::ServiceArgs;

/// Forwards chosen HINT topics between the local iceoryx2 domain and Zenoh
/// (peer mode on the LAN, or through a router), over mutual TLS with
/// Zenoh's access control.
#[derive(clap::Parser, Debug)]
#[command(name = "hint-bridge", version, about, long_about = None)]
#[command(mut_arg("config", |a| a.global(false).required(true)))]
pub struct Args {
    /// `--config` (the bridge's TOML, deploy/bridge/*.toml: topics,
    /// directions, keys, endpoints, certificates; required), `--domain`
    /// (over the config's), `--blimp` (this bridge's blimp: the streams of
    /// a per-blimp `[[forward]]` that names no `blimps`, when the config
    /// has no `blimps`).
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Listen on this Zenoh endpoint instead of the config's (repeatable),
    /// e.g. tls/10.0.0.1:7447.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Connect to this Zenoh endpoint instead of the config's (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// This host's certificate name instead of the config's `tls.host`.
    #[arg(long)]
    pub host: Option<String>,
    /// No UDP multicast scouting, whatever the config says (peers only
    /// through --connect and gossip).
    #[arg(long)]
    pub no_multicast_scouting: bool,
    /// Print the Zenoh configuration the bridge would use, and exit.
    #[arg(long)]
    pub print_zenoh_config: bool,
}

impl Args {
    /// The `--config` file, checked, with the flags over it.
    pub fn config(&self) -> anyhow::Result<BridgeConfig> {
        self.service
            .config
            .as_ref()
            .context("--config is required (topics, endpoints, certificates)")?;
        let mut cfg: BridgeConfig = self.service.config()?;
        if !self.listen.is_empty() {
            cfg.listen = self.listen.clone();
        }
        if !self.connect.is_empty() {
            cfg.connect = self.connect.clone();
        }
        if let (Some(host), Some(tls)) = (&self.host, cfg.tls.as_mut()) {
            tls.host = Some(host.clone());
        }
        if self.no_multicast_scouting {
            cfg.scouting_multicast = false;
        }
        if self.service.domain.is_some() {
            cfg.domain = self.service.domain.clone();
        }
        Ok(cfg)
    }
}
