//! Files an experiment writes: every trial as JSON, and the summary for scripts.

use anyhow::{Context, Result};
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::Path;

/// One trial in trials.json: its condition and index, then the record.
#[derive(Serialize)]
pub struct TrialEntry<'a, T: Serialize> {
    pub condition: &'a str,
    pub index: usize,
    #[serde(flatten)]
    pub record: &'a T,
}

/// `trials.json`: every trial of every condition, labelled and numbered.
pub fn write_trials<T: Serialize>(path: &Path, conditions: &[(&str, Vec<T>)]) -> Result<()> {
    let entries: Vec<_> = conditions
        .iter()
        .flat_map(|(condition, records)| {
            records
                .iter()
                .enumerate()
                .map(move |(index, record)| TrialEntry {
                    condition,
                    index,
                    record,
                })
        })
        .collect();
    write_json(path, &entries)
}

pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).context("serialising")?;
    std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
    tracing::info!(path = %path.display(), "wrote");
    Ok(())
}

/// Put `value` under `key` in the JSON object in `path`, keeping its other keys,
/// so one file can gather exp1, exp2 and exp3.
pub fn merge_summary(path: &Path, key: &str, value: Value) -> Result<()> {
    let mut root = match std::fs::read_to_string(path) {
        Ok(text) => match serde_json::from_str::<Value>(&text) {
            Ok(Value::Object(m)) => m,
            _ => {
                tracing::warn!(path = %path.display(), "summary file is not a JSON object; replacing it");
                Map::new()
            }
        },
        Err(_) => Map::new(),
    };
    root.insert(key.to_string(), value);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    write_json(path, &Value::Object(root))
}
