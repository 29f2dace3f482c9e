//! `hint-mocap`'s flags.

use crate::natnet::Version;
use hint_service::ServiceArgs;
use std::path::PathBuf;

/// Streams tracked rigid bodies' poses from OptiTrack Motive (NatNet 3.x/4.x)
/// to `hint/<blimp>/mocap/pose`, one stream per body, in our z-up world with
/// an estimated velocity.
///
/// The config (TOML) sets: server_address (Motive; omit to discover it),
/// local_address, command_port (1510), data_port (1511), multicast_group
/// (239.255.42.99), mode ("multicast" | "unicast"), up_axis ("y" = Motive's
/// default | "z"), rate_band_hz ([100, 140]), velocity_window (7 frames),
/// stale_after_ms (50), max_gap_frames (5), keepalive_ms (1000),
/// connect_retry_ms (1000); and the bodies: either rigid_body (a Motive name)
/// or rigid_body_id, one body for --blimp, or one `[[body]]` table per blimp:
/// `{ blimp = "two", rigid_body = "Blimp2" }` or `{ blimp = "two",
/// rigid_body_id = 2 }`.
#[derive(clap::Parser, Debug)]
#[command(name = "hint-mocap", version, about, long_about)]
#[command(mut_arg("config", |a| a.help("Config file (TOML, see above). Required to run")))]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Cmd>,
    /// `--config` (required to run), `--domain`, `--blimp` (the blimp of a
    /// top-level `rigid_body`/`rigid_body_id`: its poses go to
    /// `hint/<blimp>/mocap/pose`; `[[body]]` tables name their own).
    #[command(flatten)]
    pub service: ServiceArgs,
}

#[derive(clap::Subcommand, Debug)]
pub enum Cmd {
    /// Connect to Motive and publish poses (the default).
    Run,
    /// Decode one NatNet packet file (a UDP payload) and print it.
    Decode {
        file: PathBuf,
        /// The server's NatNet version, for frames and model definitions.
        #[arg(long, default_value = "3.0")]
        natnet: Version,
    },
}
