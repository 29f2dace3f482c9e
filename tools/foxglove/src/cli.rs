//! The command line.

use clap::Parser;
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "hint-foxglove",
    version,
    about = "Serve a HINT lab's topics live to Foxglove over its WebSocket protocol"
)]
// ServiceArgs brings --config: this tool reads none, so it is hidden (and refused).
#[command(mut_arg("config", |a| a.hide(true)))]
pub struct Args {
    #[command(flatten)]
    pub service: hint_service::ServiceArgs,
    /// Address to listen on (0.0.0.0 to let other machines connect).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port (0: any free one; the chosen one is printed).
    #[arg(long, default_value_t = 8765)]
    pub port: u16,
    /// The lab's scene TOML (goals and obstacles in the 3D scene).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Only these topics (comma-separated names); all by default.
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
}
