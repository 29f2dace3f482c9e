//! The command line, and the sim parameters `--config` names.

use crate::person::PersonRules;
use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};
use hint_service::{ServiceArgs, ServiceConfig};
use hint_sim::{SimConfig, Strategy};
use std::path::{Path, PathBuf};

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
    /// Play shared/sim's default person instead of the calibrated one
    /// (deploy/participant/calibrated.toml, built in) under `--config`.
    #[arg(long)]
    pub uncalibrated: bool,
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

/// The participant fitted by `hint-experiment calibrate`
/// (tools/experiment/README.md): the person this tool plays by default.
const CALIBRATED: &str = include_str!("../../../deploy/participant/calibrated.toml");

/// The sim's parameters: `--config`'s keys over the calibrated
/// participant's (key by key, so a file without `[participant]`, as the
/// lab's sim.toml, plays the calibrated person), over shared/sim's defaults;
/// with `uncalibrated`, `--config` over the defaults alone. Checked as a
/// service's config, naming the file.
pub fn sim_params(config: Option<&Path>, uncalibrated: bool) -> Result<SimConfig> {
    let mut merged = if uncalibrated {
        toml::Table::new()
    } else {
        CALIBRATED
            .parse()
            .context("the built-in calibrated participant")?
    };
    let origin = config.map_or("the calibrated participant".into(), |p| {
        p.display().to_string()
    });
    if let Some(path) = config {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {origin}"))?;
        let file: toml::Table = text.parse().with_context(|| format!("in {origin}"))?;
        merge(&mut merged, file);
    }
    let SimParams(sim) = toml::Value::Table(merged)
        .try_into()
        .with_context(|| format!("in {origin}"))?;
    SimParams(sim)
        .validate()
        .with_context(|| format!("in {origin}"))?;
    Ok(sim)
}

/// `over`'s keys into `base`, tables merged key by key.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, value) => {
                base.insert(key, value);
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hint-participant-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn the_calibrated_person_plays_unless_the_file_or_the_flag_says_otherwise() {
        let defaults = SimConfig::default();
        let calibrated = sim_params(None, false).unwrap();
        assert_eq!(calibrated.participant.push_direction_sd_deg, 33.75);
        assert_eq!(calibrated.speech.word_error_rate, 0.1);
        // The lab's sim.toml holds no [participant]: the calibrated person stays.
        let lab = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/lab/sim.toml");
        let in_lab = sim_params(Some(&lab), false).unwrap();
        assert_eq!(in_lab.participant, calibrated.participant);
        assert_eq!(in_lab.speech, calibrated.speech);
        // A file's key wins over the calibrated one; the others stay calibrated.
        let patient = file("patient.toml", "[participant]\nwatch_s = 9.0\n");
        let p = sim_params(Some(&patient), false).unwrap().participant;
        assert_eq!((p.watch_s, p.push_direction_sd_deg), (9.0, 33.75));
        // --uncalibrated: shared/sim's defaults under the file.
        let p = sim_params(Some(&patient), true).unwrap().participant;
        assert_eq!(p.watch_s, 9.0);
        assert_eq!(
            p.push_direction_sd_deg,
            defaults.participant.push_direction_sd_deg
        );
    }

    #[test]
    fn an_unknown_key_is_refused_naming_it_and_the_file() {
        let bad = file("bad.toml", "[participant]\nwatch_seconds = 9.0\n");
        let err = format!("{:#}", sim_params(Some(&bad), false).unwrap_err());
        assert!(
            err.contains("watch_seconds") && err.contains("bad.toml"),
            "{err}"
        );
    }
}
