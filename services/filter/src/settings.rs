//! Scene and filter parameters from files and `--set` flags.

use crate::questions::QuestionsConfig;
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
    pub questions: QuestionsConfig,
}

impl FilterSettings {
    /// The scene and the parameters of `config` (a TOML file: any field
    /// omitted keeps its default; a `[task]` table for `run`), with the
    /// `--set` overrides, all checked.
    pub fn resolve(&self, config: Option<&Path>) -> Result<Resolved> {
        let scene = load_scene(&self.scene)?;
        let (mut config, task, questions) = match config {
            Some(path) => load_config(path)?,
            None => Default::default(),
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
        questions.validate()?;
        Ok(Resolved {
            scene,
            config,
            params,
            task,
            questions,
        })
    }
}

/// The filter's parameters and its `[task]` and `[questions]` tables from
/// one file; each part refuses keys it does not know, and the error names
/// the file and the key.
fn load_config(path: &Path) -> Result<(FilterConfig, TaskConfig, QuestionsConfig)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse_config(&text).with_context(|| format!("in {}", path.display()))
}

fn parse_config(text: &str) -> Result<(FilterConfig, TaskConfig, QuestionsConfig)> {
    let mut table: toml::Table = hint_runtime::parse_toml(text).map_err(anyhow::Error::msg)?;
    let task = sub_table(&mut table, "task")?;
    let questions = sub_table(&mut table, "questions")?;
    let config = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}", e.message()))?;
    Ok((config, task, questions))
}

/// The table `[name]` taken out of `table`, or its defaults.
fn sub_table<T: serde::de::DeserializeOwned + Default>(
    table: &mut toml::Table,
    name: &str,
) -> Result<T> {
    match table.remove(name) {
        Some(t) => t
            .try_into()
            .map_err(|e: toml::de::Error| anyhow::anyhow!("[{name}]: {}", e.message())),
        None => Ok(T::default()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_task_table_sits_beside_the_filters_parameters() {
        let (c, t, q) =
            parse_config("kappa_d = 20.0\n[task]\ndwell_s = 2.5\n[questions]\nask = true\n")
                .unwrap();
        assert_eq!(c.kappa_d, 20.0);
        assert_eq!(t.dwell_s, 2.5);
        assert!(q.ask);
        let (c, t, q) = parse_config("").unwrap();
        assert_eq!(
            (c, t, q),
            (
                FilterConfig::default(),
                TaskConfig::default(),
                QuestionsConfig::default()
            )
        );
    }

    #[test]
    fn unknown_keys_in_either_part_are_named() {
        let e = format!("{:#}", parse_config("kapa_d = 20.0").unwrap_err());
        assert!(e.contains("kapa_d"), "{e}");
        let e = format!("{:#}", parse_config("[task]\nradius = 1.0").unwrap_err());
        assert!(e.contains("[task]") && e.contains("radius"), "{e}");
        let e = format!(
            "{:#}",
            parse_config("[questions]\nratio_x = 1.0").unwrap_err()
        );
        assert!(e.contains("[questions]") && e.contains("ratio_x"), "{e}");
    }
}

pub fn load_scene(path: &Path) -> Result<Scene> {
    let file: SceneFile = hint_runtime::load_toml(path)?;
    file.to_scene()
        .with_context(|| format!("scene {}", path.display()))
}
