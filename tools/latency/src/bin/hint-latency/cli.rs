//! The command line.

use clap::Parser;
use hint_latency::report::Format;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    version,
    about,
    long_about = "\
Watches every HINT topic of a domain and times each hop from the message
headers (CLOCK_MONOTONIC stamps): mocap frame → pose, pose → push increment,
push increment → estimate, estimate → setpoint, mocap sample → setpoint, the
push chain end to end, cue said → routed, hint → estimate and hint → setpoint;
each topic's rate, jitter and drops (sequence gaps) per publisher. A live
table goes to stderr once a second; on exit (--duration, Ctrl-C, SIGTERM)
the summary goes to stdout. A broken budget names its hop and exits with
code 3.

Hops: mocap_to_pose, pose_to_increment, increment_to_estimate,
estimate_to_setpoint, mocap_to_setpoint, push_to_setpoint, cue_to_routed,
hint_to_estimate, hint_to_setpoint. Quantiles: p50, p90, p99, p99.9, max.

--inject-hints N says N typed hints of its own (to --blimp, with its pose,
on hint/cue/direction like a person's), so cue_to_routed, hint_to_estimate
and hint_to_setpoint get samples where nobody speaks; they steer that blimp."
)]
// Not hint_service::ServiceArgs: an explicit --domain beats $HINT_DOMAIN, --blimp only addresses injected hints.
pub struct Cli {
    /// iceoryx2 domain to watch (else $HINT_DOMAIN, else the config's, else "lab").
    #[arg(long)]
    pub domain: Option<String>,
    /// Stop after this many seconds (else run until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Summary format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// A TOML file with `domain` and `[[budget]]` tables (hop, quantile, max_ms);
    /// see deploy/lab/latency.toml.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A budget, repeatable: HOP:QUANTILE=LIMIT, LIMIT in ms (default) or us,
    /// e.g. `mocap_to_setpoint:p99=2ms`.
    #[arg(long = "budget", value_name = "HOP:QUANTILE=LIMIT")]
    pub budgets: Vec<String>,
    /// Print the live table even when stderr is not a terminal.
    #[arg(long, conflicts_with = "quiet")]
    pub live: bool,
    /// No live table.
    #[arg(long)]
    pub quiet: bool,
    /// Also say this many typed hints (left, right, forward in turn) to
    /// --blimp, one per --hint-period-ms, so the hint hops get samples on a
    /// lab where nobody speaks. They steer that blimp: for a benchmark, not
    /// a lab in use.
    #[arg(long, default_value_t = 0)]
    pub inject_hints: u32,
    /// One injected hint every this many ms.
    #[arg(long, default_value_t = 200)]
    pub hint_period_ms: u64,
    /// The blimp injected hints are addressed to, with its pose (else
    /// $HINT_BLIMP, else "one").
    #[arg(long)]
    pub blimp: Option<String>,
}
