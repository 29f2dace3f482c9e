//! The command line: `record`, `export`, `info`.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "hint-record",
    version,
    about = "Record a HINT lab's topics into MCAP (Foxglove schemas), and read recordings back"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Record every topic of a domain until SIGINT/SIGTERM or --duration.
    Record(RecordArgs),
    /// Export a recording's HINT topics: one CSV file per topic.
    Export {
        /// Folder for the CSV files (`hint_mocap_pose.csv`, ...).
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
        /// The MCAP file.
        file: PathBuf,
    },
    /// Print a recording's channels, message counts, metadata and drops.
    Info {
        file: PathBuf,
        /// As JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args, Debug)]
// ServiceArgs brings --config: the recorder reads none (--lab-config stores files), so it is hidden and refused.
#[command(mut_arg("config", |a| a.hide(true)))]
pub struct RecordArgs {
    #[command(flatten)]
    pub service: hint_service::ServiceArgs,
    /// The MCAP file to write (replaced if it exists).
    #[arg(short, long)]
    pub out: PathBuf,
    /// The lab's scene TOML (goals and obstacles drawn in the 3D scene; stored in the file).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// A folder of the lab's service configs (deploy/lab): each TOML stored in the file.
    #[arg(long, value_name = "DIR")]
    pub lab_config: Option<PathBuf>,
    /// Only these topics (comma-separated names); all by default.
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Close a chunk and flush the file at least this often: a recorder
    /// killed with SIGKILL loses at most this much.
    #[arg(long, default_value_t = 1000)]
    pub flush_ms: u64,
}
