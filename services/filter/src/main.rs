//! `hint-filter`: the intent filter as a process.

mod checkpoint;
mod evidence;
mod live;
mod questions;
mod replay;
mod settings;
mod task;

use clap::{Parser, Subcommand};

/// HINT's intent filter: turns pushes and directional hints into the goal and
/// motion the robot should fly.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Drive the filter from JSON Lines on stdin; one JSON line out per line in.
    ///
    /// Input lines:
    ///   {"type":"push","x":[[x,y],...],"v":[[vx,vy],...],"last":false}
    ///   {"type":"dir","source":"voice","d":[dx,dy],"pos":[x,y],"heading_deg":h}
    /// where d is in the robot's command frame: (1,0) forward, (0,1) right.
    Replay(replay::ReplayArgs),
    /// The live filter: push increments and directional hints from the bus in,
    /// the estimate out, the belief checkpointed after every evidence step and
    /// restored on start when it matches the scene and parameters.
    Run(live::RunArgs),
}

fn main() -> anyhow::Result<()> {
    hint_runtime::init_logging();
    let cli = Cli::parse();
    match cli.command {
        Command::Replay(args) => replay::run(args),
        Command::Run(args) => live::run(args),
    }
}
