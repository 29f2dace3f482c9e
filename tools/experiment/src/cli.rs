//! Command-line interface: subcommands and the flags they share.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "hint-experiment",
    version,
    about = "Rerun the HINT paper's experiments in the simulated lab",
    long_about = "Rerun the HINT paper's three experiments in the simulated lab (blimp, mocap, \
                  simulated participant, the real intent filter) and print our figures beside \
                  the paper's. Writes trials.json (every trial), PNG and SVG plots under --out.\n\n\
                  Filter parameters: --filter KEY=VALUE with the keys of `hint-filter replay --set` \
                  (particles, kappa_p, kappa_d, sigma_d_deg, ...). Sim and participant parameters: \
                  --sim SECTION.KEY=VALUE, e.g. --sim participant.push_direction_sd_deg=25 \
                  (run with a bad key to see the list)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Experiment 1: 8 goals, success within 5 cues for push, voice and combined.
    Exp1(Common),
    /// Experiment 2: an obstacle blocks the target; push to a neighbour, then "go right/left".
    Exp2(Common),
    /// Experiment 3: the combined condition under uniform, helpful and adversarial priors.
    Exp3(Common),
    /// Success and mean cues of one condition over grids of filter parameters (heat maps).
    Sweep(SweepArgs),
    /// Fit the simulated participant's physical parameters to the paper's
    /// Experiment 1 and 3 figures (compass search on --seed, 101 by default),
    /// then report it on fresh seeds with 95% intervals.
    Calibrate(CalibrateArgs),
    /// Uncertainty-aware flight (not in the paper): Experiment 1's conditions
    /// and Experiment 2 flown on to the target at full speed and with the
    /// speed scaled by the committed goal's posterior.
    Flight(Common),
    /// Long sessions (not in the paper): many targets in a row from one
    /// belief, with and without a new task after each arrival (--trials is
    /// the number of sessions, 20 by default).
    Session(SessionArgs),
}

#[derive(Debug, Clone, Args)]
pub struct Common {
    /// Trials per condition [default: 100 for exp1 and exp2, 40 for exp3, 100 per cell for sweep].
    #[arg(long)]
    pub trials: Option<usize>,
    /// Base seed; trial i's seeds derive from (seed, i), so any trial reruns alone
    /// [default: 1, the reported seed; 2 for sweep, so the defaults are checked on other participants].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads; results are identical for any value.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Directory for trials.json and the plots.
    #[arg(long, default_value = "hint-experiments")]
    pub out: PathBuf,
    /// Also write the headline figures to this JSON file (merged with what it already holds).
    #[arg(long, value_name = "FILE")]
    pub summary_json: Option<PathBuf>,
    /// Scene file instead of the built-in one (same format as deploy/scenes/exp*.toml).
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Filter parameters from a TOML file (hint-filter's format).
    #[arg(long, value_name = "FILE")]
    pub filter_config: Option<PathBuf>,
    /// Override one filter parameter (repeatable), e.g. --filter kappa_d=20.
    #[arg(long = "filter", value_name = "KEY=VALUE")]
    pub filter_set: Vec<String>,
    /// Sim and participant parameters from a TOML file ([blimp], [participant], ...).
    #[arg(long, value_name = "FILE")]
    pub sim_config: Option<PathBuf>,
    /// Override one sim/participant parameter (repeatable), e.g. --sim speech.word_error_rate=0.1.
    #[arg(long = "sim", value_name = "SECTION.KEY=VALUE")]
    pub sim_set: Vec<String>,
    /// Skip the plots (tables and JSON only).
    #[arg(long)]
    pub no_plots: bool,
    /// The participant of shared/sim's defaults instead of the calibrated one
    /// (deploy/participant/calibrated.toml, built in); --sim-config replaces both.
    #[arg(long)]
    pub uncalibrated: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub common: Common,
    /// The condition to sweep.
    #[arg(long, value_enum, default_value = "exp1-combined")]
    pub condition: crate::conditions::ConditionName,
    /// A grid to sweep: two filter keys with their values, e.g.
    /// "kappa_p=2.5,5,10,20,40;kappa_d=3,10,30,100,300" (repeatable; one heat map each).
    /// Default: κ_p × κ_d and σ_d × N.
    #[arg(long, value_name = "X=..;Y=..")]
    pub grid: Vec<String>,
}

#[derive(Debug, Clone, Args)]
pub struct CalibrateArgs {
    /// --seed is the fitting seed (101 by default), --trials the Experiment 1
    /// trials per condition in each evaluation (100 by default).
    #[command(flatten)]
    pub common: Common,
    /// Experiment 3 trials per prior in each evaluation.
    #[arg(long, default_value_t = 40)]
    pub exp3_trials: usize,
    /// Evaluations the search may make (each one batch of the six conditions).
    #[arg(long, default_value_t = 70)]
    pub max_evals: usize,
    /// Seed of the report on fresh trials (100 per Experiment 1 condition, 40 per prior).
    #[arg(long, default_value_t = 1001)]
    pub report_seed: u64,
}

#[derive(Debug, Clone, Args)]
pub struct SessionArgs {
    #[command(flatten)]
    pub common: Common,
    /// Targets in a row per session; each is drawn among the goals the blimp
    /// is not at.
    #[arg(long, default_value_t = 20)]
    pub tasks: usize,
    /// How the participant cues.
    #[arg(long, value_enum, default_value = "combined")]
    pub strategy: StrategyArg,
    /// A task ends in arrival when the blimp stops this close to its
    /// committed goal, m (hint-filter's `[task] radius_m`).
    #[arg(long, default_value_t = 0.3)]
    pub arrival_radius_m: f64,
}

/// The participant's strategy, as a flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StrategyArg {
    Push,
    Voice,
    Combined,
}

impl From<StrategyArg> for hint_sim::Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::Push => Self::Push,
            StrategyArg::Voice => Self::Voice,
            StrategyArg::Combined => Self::Combined,
        }
    }
}
