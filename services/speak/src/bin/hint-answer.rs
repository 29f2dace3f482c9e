//! `hint-answer`: a goal's name typed at a workstation, as the answer to a
//! blimp's question ("window"), or to a named blimp unprompted. Publishes
//! one `NamedGoal` (source typed) on `hint/cue/goal` and exits.

use anyhow::{Context, Result};
use clap::Parser;
use hint_msgs::{topics, BlimpId, HintSource, Label, NamedGoal};
use hint_service::ServiceArgs;

/// Answers a blimp's question by naming a goal (as in the scene file).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// The goal's name in the scene ("window").
    name: String,
    /// The blimp it is for; without it, whichever blimp asked in the last
    /// 15 s (the filter's `answer_window_s`) takes it.
    #[arg(long)]
    to: Option<String>,
    /// `--domain` (and the unused `--config`, `--blimp`).
    #[command(flatten)]
    service: ServiceArgs,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let mut answer = NamedGoal::new(
        HintSource::Typed,
        Label::new("decoder", "typed")?,
        // Unique enough per invocation: each run is a new publisher anyway.
        1,
        &args.name,
        1.0,
    )
    .context("the goal's name")?;
    if let Some(to) = &args.to {
        answer = answer.addressed_to(&BlimpId::new(to).context("--to")?);
    }
    let bus = args.service.open_bus("hint-answer")?;
    let out = bus.publisher(&topics::NAMED_GOAL)?;
    // Let the filters' subscribers connect to the new publisher first.
    std::thread::sleep(std::time::Duration::from_millis(200));
    out.publish(answer)?;
    tracing::info!(name = args.name, to = ?args.to, "named");
    std::thread::sleep(std::time::Duration::from_millis(100));
    Ok(())
}
