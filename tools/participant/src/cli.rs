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
    /// (e.g. `--strategy voice,push,combined` with three blimps). `point`
    /// and `push+point` point at the target through the camera FIFO
    /// (`--camera`, `--gesture-config`, `--hand-photos`).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "combined")]
    pub strategy: Vec<StrategyArg>,
    /// The camera: a FIFO hint-gesture reads as its source (created if
    /// missing); MJPEG frames of the hand photos pointing at the target.
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// hint-gesture's config: its `[calibration]` (image → world) and
    /// `[camera] fps` are what the frames are drawn and sent with.
    #[arg(long)]
    pub gesture_config: Option<PathBuf>,
    /// The folder of the hand photos (../shared/fixtures/images), read from there.
    #[arg(long)]
    pub hand_photos: Option<PathBuf>,
    /// How long the person holds a pointing hand up (s): over hint-gesture's
    /// 0.5-s hold, with time to spare for a late frame.
    #[arg(long, default_value_t = 1.5)]
    pub point_hold_s: f64,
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
    /// Only pointing.
    Point,
    /// A push, then pointing.
    #[value(name = "push+point")]
    PushPoint,
}

impl From<StrategyArg> for Strategy {
    fn from(s: StrategyArg) -> Self {
        match s {
            StrategyArg::Push => Strategy::Push,
            StrategyArg::Voice => Strategy::Voice,
            StrategyArg::Combined => Strategy::Combined,
            StrategyArg::Point => Strategy::Point,
            StrategyArg::PushPoint => Strategy::PushPoint,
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

/// The pointing hand, if any trial points: then `--camera`,
/// `--gesture-config` and `--hand-photos` are needed.
pub fn pointing_hand(args: &Args) -> Result<Option<crate::camera::PointingHand>> {
    let points = args
        .strategy
        .iter()
        .any(|s| matches!(s, StrategyArg::Point | StrategyArg::PushPoint));
    if !points {
        return Ok(None);
    }
    let need = |v: &Option<PathBuf>, flag: &str| {
        v.clone()
            .with_context(|| format!("--strategy point/push+point needs {flag}"))
    };
    let fifo = need(&args.camera, "--camera")?;
    let config = need(&args.gesture_config, "--gesture-config")?;
    let photos = need(&args.hand_photos, "--hand-photos")?;
    if !(args.point_hold_s > 0.0) {
        anyhow::bail!("--point-hold-s {} (> 0)", args.point_hold_s);
    }
    crate::camera::PointingHand::open(fifo, &config, &photos, args.point_hold_s).map(Some)
}
