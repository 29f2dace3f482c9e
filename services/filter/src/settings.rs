//! Scene and filter parameters from files and `--set` flags.

use anyhow::{Context, Result};
use hint_intent::{FilterConfig, FilterParams, Scene, SceneFile};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug, Clone)]
pub struct FilterSettings {
    /// Scene file: [[goal]] tables with name, position = [x, y], optional prior;
    /// or a top-level prior_fractions = [...].
    #[arg(long)]
    pub scene: PathBuf,
    /// Filter parameters (TOML; any field omitted keeps its default).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of the filter's random generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Override one parameter, e.g. --set kappa_d=20. Keys: particles, kappa_p,
    /// kappa_d, sigma_d_deg, eps_d, sigma_theta_deg, sigma_r, r_min,
    /// min_sep_deg, floor_m, tau_s, f_m_hz.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

pub struct Resolved {
    pub scene: Scene,
    pub config: FilterConfig,
    pub params: FilterParams,
}

impl FilterSettings {
    pub fn resolve(&self) -> Result<Resolved> {
        let scene = load_scene(&self.scene)?;
        let mut config: FilterConfig = hint_runtime::load_toml_or_default(self.config.as_deref())?;
        for kv in &self.overrides {
            let (key, value) = kv
                .split_once('=')
                .with_context(|| format!("--set {kv}: expected KEY=VALUE"))?;
            config
                .set(key.trim(), value)
                .with_context(|| format!("--set {kv}"))?;
        }
        let params = config.validate()?;
        Ok(Resolved {
            scene,
            config,
            params,
        })
    }
}

pub fn load_scene(path: &Path) -> Result<Scene> {
    let file: SceneFile = hint_runtime::load_toml(path)?;
    file.to_scene()
        .with_context(|| format!("scene {}", path.display()))
}
