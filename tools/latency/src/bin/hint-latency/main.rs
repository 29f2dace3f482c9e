//! `hint-latency`: subscribes to every topic of a domain and times each hop
//! from the message headers; a live table once a second, a summary on exit,
//! and a non-zero exit when a configured budget breaks.
//!
//! Layout: `cli` (the flags), `run` (one watch and its summary).

mod cli;
mod run;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    hint_runtime::init_logging();
    let cli = cli::Cli::parse();
    match run::run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hint-latency: {e:#}");
            ExitCode::FAILURE
        }
    }
}
