//! What every HINT binary does the same way: read TOML configs, start logging,
//! know the lab's blimps, keep state files across restarts.

mod roster;
mod state_file;
pub use roster::{Roster, RosterBlimp, RosterError};
pub use state_file::write_atomically;

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("reading {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// toml's message names the field and shows the offending line.
    #[error("in {path}: {message}")]
    Parse { path: PathBuf, message: String },
}

/// Read and parse a TOML file into `T` (which should use `deny_unknown_fields`).
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_toml(&text).map_err(|message| ConfigError::Parse {
        path: path.to_path_buf(),
        message,
    })
}

/// `load_toml(path)` when a path is given, else `T::default()`: a config
/// file is optional for every service.
pub fn load_toml_or_default<T: DeserializeOwned + Default>(
    path: Option<&Path>,
) -> Result<T, ConfigError> {
    path.map_or_else(|| Ok(T::default()), load_toml)
}

/// A configuration value outside the range it must be in.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{field}` = {value} is out of range: expected {expected}")]
pub struct OutOfRange {
    pub field: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

/// One range rule: field name, its value, whether it is acceptable, and the
/// range said in words for the error.
pub type RangeRule = (&'static str, f64, bool, &'static str);

/// The first rule that fails (a non-finite value always fails).
pub fn check_ranges(rules: &[RangeRule]) -> Result<(), OutOfRange> {
    for &(field, value, ok, expected) in rules {
        if !(value.is_finite() && ok) {
            return Err(OutOfRange {
                field,
                value,
                expected,
            });
        }
    }
    Ok(())
}

/// Parse TOML text; the error is toml's own message.
pub fn parse_toml<T: DeserializeOwned>(text: &str) -> Result<T, String> {
    toml::from_str(text).map_err(|e| e.to_string().trim_end().to_string())
}

/// Logs to stderr, level from `RUST_LOG` (default `info`), so stdout stays data.
pub fn init_logging() {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    use std::io::IsTerminal;
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .try_init();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Cfg {
        rate_hz: f64,
    }

    #[test]
    fn the_first_failing_range_rule_is_named() {
        assert_eq!(check_ranges(&[("a", 1.0, true, "any")]), Ok(()));
        let e = check_ranges(&[("a", 1.0, true, "any"), ("b", f64::NAN, true, "> 0")]).unwrap_err();
        assert_eq!(e.field, "b");
        let e = check_ranges(&[("rate_hz", 5.0, false, ">= 20")]).unwrap_err();
        assert!(e.to_string().contains("rate_hz"), "{e}");
    }

    #[test]
    fn an_unknown_field_is_named_in_the_error() {
        let e = parse_toml::<Cfg>("rate_hz = 3.0\nrate_hx = 2").unwrap_err();
        assert!(e.contains("rate_hx"), "{e}");
        let e = parse_toml::<Cfg>("rate_hz = \"fast\"").unwrap_err();
        assert!(e.contains("rate_hz"), "{e}");
    }
}
