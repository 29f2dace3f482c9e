//! The lab an experiment runs in: its scene, the filter's and the sim's
//! parameters (defaults, files, flags), and the trial setups built from them.

use crate::cli::Common;
use anyhow::{bail, Context, Result};
use hint_intent::{FilterConfig, GoalPrior, Scene, SceneFile};
use hint_sim::{Circle, LabScene, SimConfig, Strategy, TrialSetup};
use nalgebra::Vector2;
use std::path::Path;

/// The filter's step rate in the live system, Hz.
pub const FILTER_RATE_HZ: f64 = 10.0;

pub const EXP1_SCENE: &str = include_str!("../../../deploy/scenes/exp1.toml");
pub const EXP2_SCENE: &str = include_str!("../../../deploy/scenes/exp2.toml");
pub const EXP3_SCENE: &str = include_str!("../../../deploy/scenes/exp3.toml");
/// The participant fitted by `hint-experiment calibrate`: the default sim config.
pub const CALIBRATED_PARTICIPANT: &str =
    include_str!("../../../deploy/participant/calibrated.toml");

#[derive(Debug, Clone)]
pub struct Lab {
    pub scene: Scene,
    pub obstacles: Vec<Circle>,
    pub start_position: Vector2<f64>,
    pub start_heading: f64,
    pub filter: FilterConfig,
    pub sim: SimConfig,
}

impl Lab {
    /// The lab from the flags, with `builtin` as the scene unless `--scene` names one.
    pub fn from_flags(args: &Common, builtin: &str) -> Result<Self> {
        let scene_file: SceneFile = match &args.scene {
            Some(p) => hint_runtime::load_toml(p).context("reading the scene")?,
            None => hint_runtime::parse_toml(builtin)
                .map_err(anyhow::Error::msg)
                .context("parsing the built-in scene")?,
        };
        let mut filter: FilterConfig = match &args.filter_config {
            Some(p) => hint_runtime::load_toml(p).context("reading the filter config")?,
            None => FilterConfig::default(),
        };
        for kv in &args.filter_set {
            let (k, v) = split_kv(kv)?;
            filter.set(k, v).with_context(|| format!("--filter {kv}"))?;
        }
        filter.validate().context("filter parameters")?;
        let mut sim: SimConfig = match &args.sim_config {
            Some(p) => hint_runtime::load_toml(p).context("reading the sim config")?,
            None if args.uncalibrated => SimConfig::default(),
            None => hint_runtime::parse_toml(CALIBRATED_PARTICIPANT)
                .map_err(anyhow::Error::msg)
                .context("parsing the built-in calibrated participant")?,
        };
        for kv in &args.sim_set {
            let (k, v) = split_kv(kv)?;
            sim.set(k, v).with_context(|| format!("--sim {kv}"))?;
        }
        sim.validate().context("sim parameters")?;
        Self::new(scene_file, filter, sim)
    }

    pub fn new(scene_file: SceneFile, filter: FilterConfig, sim: SimConfig) -> Result<Self> {
        let lab = LabScene::from_file(&scene_file).context("the scene")?;
        Ok(Self {
            scene: lab.scene,
            obstacles: lab.obstacles,
            start_position: lab.start_position,
            start_heading: lab.start_heading,
            filter,
            sim,
        })
    }

    pub fn goal_index(&self, name: &str) -> Result<usize> {
        match self.scene.goals.iter().position(|g| g.name == name) {
            Some(i) => Ok(i),
            None => bail!("the scene has no goal named `{name}`"),
        }
    }

    pub fn goal_positions(&self) -> Vec<Vector2<f64>> {
        self.scene.goals.iter().map(|g| g.position).collect()
    }

    /// One trial's setup; `prior` replaces the scene's prior when given.
    pub fn trial(
        &self,
        strategy: Strategy,
        target: usize,
        prior: Option<GoalPrior>,
        max_cues: u32,
        seed: u64,
    ) -> Result<TrialSetup> {
        let scene = match prior {
            Some(p) => Scene::new(self.scene.goals.clone(), p).context("the experiment's prior")?,
            None => self.scene.clone(),
        };
        Ok(TrialSetup {
            scene,
            obstacles: self.obstacles.clone(),
            start_position: self.start_position,
            start_heading: self.start_heading,
            filter: self.filter.validate()?,
            mocap_rate_hz: self.filter.f_m_hz,
            filter_rate_hz: FILTER_RATE_HZ,
            sim: self.sim,
            strategy,
            target,
            max_cues,
            seed,
            time_limit_s: 40.0 + 15.0 * max_cues as f64,
            fly_to_arrival: false,
            trajectory_every: 0,
            questions: None,
        })
    }
}

fn split_kv(kv: &str) -> Result<(&str, &str)> {
    match kv.split_once('=') {
        Some((k, v)) => Ok((k.trim(), v.trim())),
        None => bail!("`{kv}` is not KEY=VALUE"),
    }
}

/// Make `path` (and its parents) if it does not exist.
pub fn ensure_dir(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).with_context(|| format!("creating {}", path.display()))
}
