//! hint-replay: a recording's topics back onto a domain, with the recorded
//! timing; `--compare` checks a live filter's estimates against the recorded ones.

use anyhow::{bail, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig};
use hint_msgs::topics;
use hint_record::file;
use hint_record::replay::{self, Pace, Replayer, EVIDENCE_TOPICS};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

#[derive(Parser, Debug)]
#[command(
    name = "hint-replay",
    version,
    about = "Republish a hint-record MCAP file on a HINT domain, with its original timing"
)]
struct Args {
    /// The MCAP file (from hint-record; a truncated one replays up to its last complete chunk).
    file: PathBuf,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
    /// Speed factor on the recorded timing (2 = twice as fast).
    #[arg(long, default_value_t = 1.0, conflicts_with = "as_fast_as_possible")]
    rate: f64,
    /// No pauses: each message as soon as the previous is out (subscribers
    /// with small buffers may lose some; they count them).
    #[arg(long)]
    as_fast_as_possible: bool,
    /// Only these topics (comma-separated); every recorded HINT topic by
    /// default, the filter's evidence with --compare.
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Wait up to this many seconds for a subscriber on every replayed topic
    /// before starting (messages sent to nobody are lost).
    #[arg(long, default_value_t = 5.0)]
    wait_subscribers: f64,
    /// Replay the evidence into a live `hint-filter run` on the domain and
    /// print where its estimates differ from the recorded ones (exit code 1 if any).
    #[arg(long)]
    compare: bool,
    /// Largest difference --compare accepts in a posterior entry, ϑ or r.
    #[arg(long, default_value_t = 1e-6)]
    tolerance: f64,
    /// With --compare: how long to wait for the filter's last estimates after the replay.
    #[arg(long, default_value_t = 2.0)]
    settle: f64,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    if !(args.rate > 0.0 && args.rate.is_finite()) {
        bail!("--rate must be a positive number, not {}", args.rate);
    }
    hint_record::selection::TopicSelection::new(&args.topics)?;
    for t in &args.topics {
        if args.compare && t == topics::ESTIMATE.name {
            bail!("--compare recomputes {t}: it cannot also be replayed");
        }
    }
    let recording = file::read(&args.file)?;
    if let Some(why) = &recording.truncated {
        warn!(file = %args.file.display(), why, "the file ends early (recorder killed?): replaying up to the last complete chunk");
    }
    let selected: Vec<String> = if !args.topics.is_empty() {
        args.topics.clone()
    } else if args.compare {
        EVIDENCE_TOPICS.iter().map(|s| s.to_string()).collect()
    } else {
        topics::ALL_NAMES.iter().map(|s| s.to_string()).collect()
    };
    let bus = Bus::open(
        &BusConfig::new("hint-replay", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )?;
    let replayer = Replayer::open(&bus, |name| selected.iter().any(|t| t == name))?;
    let estimates = if args.compare {
        Some(bus.subscriber(&topics::ESTIMATE)?)
    } else {
        None
    };
    let missing =
        replayer.wait_for_subscribers(&bus, Duration::from_secs_f64(args.wait_subscribers));
    if !missing.is_empty() {
        warn!(topics = ?missing, "no subscriber yet on these topics: their messages reach no one");
    }
    let pace = if args.as_fast_as_possible {
        Pace::AsFastAsPossible
    } else {
        Pace::Rate(args.rate)
    };
    info!(file = %args.file.display(), domain = bus.domain().name(), messages = recording.messages.len(), ?pace, "replaying");

    let mut recomputed = Vec::new();
    let collect = |recomputed: &mut Vec<hint_msgs::Estimate>| {
        if let Some(sub) = &estimates {
            while let Ok(Some(e)) = sub.receive() {
                if e.evidence_kind != 0 {
                    recomputed.push(e);
                }
            }
        }
    };
    let report = replayer.run(&bus, &recording, pace, || collect(&mut recomputed));
    info!(published = report.published, refused = report.refused, per_topic = ?report.per_topic, "replay done");
    if !args.compare {
        return Ok(());
    }
    let recorded = replay::evidence_estimates(&recording);
    let settle_until = Instant::now() + Duration::from_secs_f64(args.settle);
    while Instant::now() < settle_until && recomputed.len() < recorded.len() {
        std::thread::sleep(Duration::from_millis(20));
        collect(&mut recomputed);
    }
    let differences = replay::compare(&recorded, &recomputed, args.tolerance);
    for d in &differences {
        println!(
            "estimate {} (recorded step {}): {}",
            d.index + 1,
            d.step,
            d.what
        );
    }
    println!(
        "compared {} recorded evidence estimates with {} recomputed: {}",
        recorded.len(),
        recomputed.len(),
        if differences.is_empty() {
            "identical".to_string()
        } else {
            format!("{} differ", differences.len())
        }
    );
    if !differences.is_empty() {
        std::process::exit(1);
    }
    Ok(())
}
