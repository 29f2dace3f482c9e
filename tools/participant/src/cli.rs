//! The command line, and the sim parameters `--config` names.

use crate::person::PersonRules;
use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};
use hint_service::{ServiceArgs, ServiceConfig};
use hint_sim::{SimConfig, Strategy};
use std::path::PathBuf;

/// Drives the live simulated lab through trials, one target after another.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
// The sim's own file (deploy/lab/sim.toml), as hint-sim reads it.
#[command(mut_arg("config", |a| a.help("Sim parameters (TOML, as hint-sim's --config; `[participant]` and `[speech]` are used here)")))]
// A roster names every blimp flown; --blimp is the one blimp without one.
#[command(mut_arg("blimp", |a| a.conflicts_with("roster")))]
pub struct Args {
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Scene file (goals, obstacles, start pose).
    #[arg(long)]
    pub scene: PathBuf,
    /// Goals to send the blimp to, in turn, by name (e.g. `--targets left,right`);
    /// with `--roster`, one per blimp in roster order.
    #[arg(long, value_delimiter = ',', required = true)]
    pub targets: Vec<String>,
    /// How the person cues: one strategy for every trial, or one per trial
    /// (e.g. `--strategy voice,push,combined` with three blimps).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "combined")]
    pub strategy: Vec<StrategyArg>,
    /// Cues allowed per trial.
    #[arg(long, default_value_t = 5)]
    pub max_cues: u32,
    /// A trial that has not reached its target by then fails (s).
    #[arg(long, default_value_t = 90.0)]
    pub trial_timeout_s: f64,
    /// The blimp has reached a goal within this distance (m).
    #[arg(long, default_value_t = 0.35)]
    pub reach_m: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write every trial's outcome here as JSON.
    #[arg(long)]
    pub summary_json: Option<PathBuf>,
    /// The lab's blimps (deploy/lab/multi/blimps.toml): one trial per blimp.
    #[arg(long)]
    pub roster: Option<PathBuf>,
    /// With several blimps: after the last trial, how long every blimp may
    /// take to be at its target at once (s).
    #[arg(long, default_value_t = 30.0)]
    pub settle_s: f64,
    /// Draw this many targets at random from `--targets` instead of taking
    /// them in turn (else $HINT_PARTICIPANT_DRAW; 0: in turn). Never the goal
    /// the blimp stands at, nor the last target.
    #[arg(long)]
    pub draw: Option<u32>,
    /// With --draw: draw no new target once the session has run this long
    /// (s; else $HINT_PARTICIPANT_FOR_S).
    #[arg(long)]
    pub for_s: Option<f64>,
    #[command(flatten)]
    pub rules: PersonRules,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum StrategyArg {
    Push,
    Voice,
    Combined,
}

impl From<StrategyArg> for Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::Push => Strategy::Push,
            StrategyArg::Voice => Strategy::Voice,
            StrategyArg::Combined => Strategy::Combined,
        }
    }
}

/// `--config`: the sim's parameters, checked as a service's config (a
/// newtype: the parameters belong to `shared/sim`).
#[derive(Debug, Clone, Copy, Default, serde::Deserialize)]
#[serde(transparent)]
pub struct SimParams(pub SimConfig);

impl ServiceConfig for SimParams {
    fn validate(&self) -> Result<()> {
        self.0.validate().context("sim parameters")
    }
}

/// A flag, else its environment variable (so a supervisord config need not
/// change to soak), else none.
pub fn flag_or_env<T: std::str::FromStr>(flag: Option<T>, var: &str) -> Result<Option<T>>
where
    T::Err: std::fmt::Display,
{
    if flag.is_some() {
        return Ok(flag);
    }
    match std::env::var(var) {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse()
            .map(Some)
            .map_err(|e| anyhow::anyhow!("${var}={v}: {e}")),
        _ => Ok(None),
    }
}
