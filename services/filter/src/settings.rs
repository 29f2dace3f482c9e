//! Scene and filter parameters from files and `--set` flags.

use crate::task::TaskConfig;
use anyhow::{Context, Result};
use hint_intent::{FilterConfig, FilterParams, Scene, SceneFile};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug, Clone)]
pub struct FilterSettings {
    /// Scene file: [[goal]] tables with name, position = [x, y], optional prior;
    /// or a top-level prior_fractions = [...].
    #[arg(long)]
    pub scene: PathBuf,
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
    pub task: TaskConfig,
}

impl FilterSettings {
    /// The scene and the parameters of `config` (a TOML file: any field
    /// omitted keeps its default; a `[task]` table for `run`), with the
    /// `--set` overrides, all checked.
    pub fn resolve(&self, config: Option<&Path>) -> Result<Resolved> {
        let scene = load_scene(&self.scene)?;
        let (mut config, task) = match config {
            Some(path) => load_config(path)?,
            None => (FilterConfig::default(), TaskConfig::default()),
        };
        for kv in &self.overrides {
            let (key, value) = kv
                .split_once('=')
                .with_context(|| format!("--set {kv}: expected KEY=VALUE"))?;
            config
                .set(key.trim(), value)
                .with_context(|| format!("--set {kv}"))?;
        }
        let params = config.validate()?;
        task.validate()?;
        Ok(Resolved {
            scene,
            config,
            params,
            task,
        })
    }
}

/// The filter's parameters and its `[task]` table from one file; each part
/// refuses keys it does not know, and the error names the file and the key.
fn load_config(path: &Path) -> Result<(FilterConfig, TaskConfig)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_config(&text).with_context(|| format!("in {}", path.display()))
}

fn parse_config(text: &str) -> Result<(FilterConfig, TaskConfig)> {
    let mut table: toml::Table = hint_runtime::parse_toml(text).map_err(anyhow::Error::msg)?;
    let task = match table.remove("task") {
        Some(t) => t
            .try_into()
            .map_err(|e: toml::de::Error| anyhow::anyhow!("[task]: {}", e.message()))?,
        None => TaskConfig::default(),
    };
    let config = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}", e.message()))?;
    Ok((config, task))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_task_table_sits_beside_the_filters_parameters() {
        let (c, t) = parse_config("kappa_d = 20.0\n[task]\ndwell_s = 2.5\n").unwrap();
        assert_eq!(c.kappa_d, 20.0);
        assert_eq!(t.dwell_s, 2.5);
        let (c, t) = parse_config("").unwrap();
        assert_eq!((c, t), (FilterConfig::default(), TaskConfig::default()));
    }

    #[test]
    fn unknown_keys_in_either_part_are_named() {
        let e = format!("{:#}", parse_config("kapa_d = 20.0").unwrap_err());
        assert!(e.contains("kapa_d"), "{e}");
        let e = format!("{:#}", parse_config("[task]\nradius = 1.0").unwrap_err());
        assert!(e.contains("[task]") && e.contains("radius"), "{e}");
    }
}

pub fn load_scene(path: &Path) -> Result<Scene> {
    let file: SceneFile = hint_runtime::load_toml(path)?;
    file.to_scene()
        .with_context(|| format!("scene {}", path.display()))
}
