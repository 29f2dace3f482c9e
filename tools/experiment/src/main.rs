//! `hint-experiment`: reruns the HINT paper's three experiments in the
//! simulated lab, prints our figures beside the paper's, writes every trial as
//! JSON and the figures as PNG and SVG; `sweep` maps the filter's parameters,
//! `session` runs long sessions (many targets from one belief; not in the paper).

mod calibrate;
mod cli;
mod conditions;
mod exp1;
mod exp2;
mod exp3;
mod flight;
mod lab;
mod metrics;
mod output;
mod paper;
/// The figures live in `hint-plots` (shared with `hint-monitor --snapshot`).
use hint_plots as plots;
mod runner;
mod session;
mod sweep;

use anyhow::Result;
use clap::Parser;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let cli = cli::Cli::parse();
    match cli.command {
        cli::Command::Exp1(args) => exp1::run(&args),
        cli::Command::Exp2(args) => exp2::run(&args),
        cli::Command::Exp3(args) => exp3::run(&args),
        cli::Command::Sweep(args) => sweep::run(&args),
        cli::Command::Calibrate(args) => calibrate::run(&args),
        cli::Command::Session(args) => session::run(&args),
        cli::Command::Flight(args) => flight::run(&args),
    }
}
