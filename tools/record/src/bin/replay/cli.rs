//! The command line.

use anyhow::{bail, ensure, Result};
use clap::Parser;
use hint_msgs::topics;
use hint_record::replay::{Pace, EVIDENCE_TOPICS};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "hint-replay",
    version,
    about = "Republish a hint-record MCAP file on a HINT domain, with its original timing"
)]
// ServiceArgs brings --config: a replay reads none, so it is hidden and refused.
#[command(mut_arg("config", |a| a.hide(true)))]
pub struct Args {
    #[command(flatten)]
    pub service: hint_service::ServiceArgs,
    /// The MCAP file (from hint-record; a truncated one replays up to its last complete chunk).
    pub file: PathBuf,
    /// Speed factor on the recorded timing (2 = twice as fast).
    #[arg(long, default_value_t = 1.0, conflicts_with = "as_fast_as_possible")]
    pub rate: f64,
    /// No pauses: each message as soon as the previous is out (subscribers
    /// with small buffers may lose some; they count them).
    #[arg(long)]
    pub as_fast_as_possible: bool,
    /// Only these topics (comma-separated); every recorded HINT topic by
    /// default, the filter's evidence with --compare.
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Wait up to this many seconds for a subscriber on every replayed topic
    /// before starting (messages sent to nobody are lost).
    #[arg(long, default_value_t = 5.0)]
    pub wait_subscribers: f64,
    /// Replay the evidence into a live `hint-filter run` on the domain and
    /// print where its estimates differ from the recorded ones (exit code 1 if any).
    #[arg(long)]
    pub compare: bool,
    /// Largest difference --compare accepts in a posterior entry, ϑ or r.
    #[arg(long, default_value_t = 1e-6)]
    pub tolerance: f64,
    /// With --compare: how long to wait for the filter's last estimates after the replay.
    #[arg(long, default_value_t = 2.0)]
    pub settle: f64,
}

impl Args {
    /// The flags' values in range and together, before any file is read.
    pub fn check(&self) -> Result<()> {
        ensure!(
            self.service.config.is_none(),
            "hint-replay reads no --config file"
        );
        if !(self.rate > 0.0 && self.rate.is_finite()) {
            bail!("--rate must be a positive number, not {}", self.rate);
        }
        hint_record::selection::TopicSelection::new(&self.topics)?;
        for t in &self.topics {
            if self.compare && t == topics::ESTIMATE.name {
                bail!("--compare recomputes {t}: it cannot also be replayed");
            }
        }
        Ok(())
    }

    /// The topics to replay: `--topics`, else the evidence with
    /// `--compare`, else every HINT topic.
    pub fn selected(&self) -> Vec<String> {
        if !self.topics.is_empty() {
            self.topics.clone()
        } else if self.compare {
            EVIDENCE_TOPICS.iter().map(|s| s.to_string()).collect()
        } else {
            topics::ALL_NAMES.iter().map(|s| s.to_string()).collect()
        }
    }

    pub fn pace(&self) -> Pace {
        if self.as_fast_as_possible {
            Pace::AsFastAsPossible
        } else {
            Pace::Rate(self.rate)
        }
    }
}
