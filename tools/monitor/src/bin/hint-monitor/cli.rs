//! The command line.

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    version,
    about,
    long_about = "\
The lab in a terminal: every service's liveness (iceoryx2's node list; dead
nodes shown as DEAD), each topic's rate, the goal posterior as bars, the
committed goal and LDS parameters, the last hints with their source and
decoder, the radio's mode (streaming, yielding, watchdog, e-stop).

Keys: e (or space) engages the e-stop for every radio, R releases it, q quits.

--snapshot FILE.png|svg watches for --watch seconds, then draws the scene
(goals, blimp, trail, committed LDS field, hints, posterior bars) and exits;
--print does the same with the screen, as text on stdout."
)]
// Not hint_service::ServiceArgs: an explicit --domain beats $HINT_DOMAIN; no config file, no --blimp.
pub struct Cli {
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    pub domain: Option<String>,
    /// The lab's scene, for the goals' names, the obstacles and the start
    /// (without it goals are numbered), e.g. deploy/scenes/sim_lab.toml.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Watch, then write the scene to this file (.png or .svg) and exit.
    #[arg(long, value_name = "FILE")]
    pub snapshot: Option<PathBuf>,
    /// Watch, then print the screen once as text and exit.
    #[arg(long, conflicts_with = "snapshot")]
    pub print: bool,
    /// Seconds to watch before --snapshot or --print.
    #[arg(long, default_value_t = 3.0)]
    pub watch: f64,
    /// Screen size for --print, columns x rows.
    #[arg(long, default_value = "120x40")]
    pub size: String,
}
