//! hint-record: every topic of a domain into an MCAP file; `export --csv`
//! and `info` read one back.
//!
//! Layout: `cli` (the flags), `record` (recording), `info` (a file's summary).

mod cli;
mod info;
mod record;

use anyhow::{Context, Result};
use clap::Parser;
use hint_record::file;
use tracing::warn;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    match cli::Cli::parse().command {
        cli::Command::Record(args) => record::record(args),
        cli::Command::Export { csv, file } => {
            let recording = file::read(&file)?;
            if let Some(why) = &recording.truncated {
                warn!(file = %file.display(), why, "the file ends early (recorder killed?): exporting up to the last complete chunk");
            }
            for (path, rows) in hint_record::csv::export(&recording, &csv)
                .with_context(|| format!("writing CSV files to {}", csv.display()))?
            {
                println!("{}\t{rows} rows", path.display());
            }
            Ok(())
        }
        cli::Command::Info { file, json } => info::info_command(&file, json),
    }
}
