//! hint-replay: a recording's topics back onto a domain, with the recorded
//! timing; `--compare` checks a live filter's estimates against the recorded ones.
//!
//! Layout: `cli` (the flags), `compare` (the estimates recomputed live).

mod cli;
mod compare;

use anyhow::Result;
use clap::Parser;
use hint_msgs::topics;
use hint_record::file;
use hint_record::replay::Replayer;
use std::time::Duration;
use tracing::{info, warn};

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = cli::Args::parse();
    args.check()?;
    let recording = file::read(&args.file)?;
    if let Some(why) = &recording.truncated {
        warn!(file = %args.file.display(), why, "the file ends early (recorder killed?): replaying up to the last complete chunk");
    }
    let selected = args.selected();
    let bus = args.service.open_bus("hint-replay")?;
    let replayer = Replayer::open(&bus, |name| selected.iter().any(|t| t == name))?;
    let estimates = args
        .compare
        .then(|| bus.subscriber(&topics::ESTIMATE))
        .transpose()?;
    let mut recomputed = compare::Recomputed::new(estimates);
    let missing =
        replayer.wait_for_subscribers(&bus, Duration::from_secs_f64(args.wait_subscribers));
    if !missing.is_empty() {
        warn!(topics = ?missing, "no subscriber yet on these topics: their messages reach no one");
    }
    let pace = args.pace();
    info!(file = %args.file.display(), domain = bus.domain().name(), messages = recording.messages.len(), ?pace, "replaying");
    let report = replayer.run(&bus, &recording, pace, || recomputed.collect());
    info!(published = report.published, refused = report.refused, per_topic = ?report.per_topic, "replay done");
    if args.compare
        && !recomputed.report(
            &recording,
            args.tolerance,
            Duration::from_secs_f64(args.settle),
        )
    {
        std::process::exit(1);
    }
    Ok(())
}
