//! Latency budgets: "this hop's p99 stays under 2 ms", from a TOML file or
//! `--budget HOP:QUANTILE=LIMIT`, checked at the end of a run.

use crate::histogram::{Quantile, Quantiles};
use crate::hops::Hop;
use serde::{Deserialize, Serialize};
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum BudgetError {
    #[error(
        "budget {index}: `hop` = {hop:?} is no hop; the hops are {}",
        Hop::ids()
    )]
    UnknownHop { index: usize, hop: String },
    #[error(
        "budget {index}: `quantile` = {quantile:?} is no quantile; use {}",
        Quantile::NAMES
    )]
    UnknownQuantile { index: usize, quantile: String },
    #[error("budget {index}: {source}")]
    Range {
        index: usize,
        source: hint_runtime::OutOfRange,
    },
    #[error("--budget {text:?}: expected HOP:QUANTILE=LIMIT with LIMIT in ms or us, e.g. mocap_to_setpoint:p99=2ms")]
    Flag { text: String },
}

/// A `[[budget]]` table of the config file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetEntry {
    pub hop: String,
    #[serde(default = "default_quantile")]
    pub quantile: String,
    pub max_ms: f64,
}

fn default_quantile() -> String {
    "p99".into()
}

/// `hint-latency --config FILE`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatencyConfig {
    /// The domain to watch (`--domain` and `HINT_DOMAIN` win).
    pub domain: Option<String>,
    #[serde(default)]
    pub budget: Vec<BudgetEntry>,
}

/// One checked limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    pub hop: Hop,
    pub quantile: Quantile,
    pub max_us: f64,
}

/// A budget against what was measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    pub hop: Hop,
    pub quantile: Quantile,
    pub limit_us: f64,
    /// `None`: the hop was never seen, which does not show the budget holds.
    pub measured_us: Option<f64>,
    pub held: bool,
}

impl Verdict {
    /// One line saying what held or broke, for the log and the exit.
    pub fn describe(&self) -> String {
        let hop = self.hop.label();
        let q = self.quantile.name();
        let limit = self.limit_us / 1e3;
        match self.measured_us {
            None => format!(
                "{hop} ({}): no samples, so its {q} ≤ {limit} ms is not shown",
                self.hop.id()
            ),
            Some(m) => format!(
                "{hop} ({}): {q} = {:.3} ms {} {limit} ms",
                self.hop.id(),
                m / 1e3,
                if self.held { "≤" } else { ">" }
            ),
        }
    }
}

impl Budget {
    pub fn from_entry(index: usize, e: &BudgetEntry) -> Result<Self, BudgetError> {
        let hop = Hop::parse(&e.hop).ok_or_else(|| BudgetError::UnknownHop {
            index,
            hop: e.hop.clone(),
        })?;
        let quantile =
            Quantile::parse(&e.quantile).ok_or_else(|| BudgetError::UnknownQuantile {
                index,
                quantile: e.quantile.clone(),
            })?;
        hint_runtime::check_ranges(&[("max_ms", e.max_ms, e.max_ms > 0.0, "> 0 ms")])
            .map_err(|source| BudgetError::Range { index, source })?;
        Ok(Self {
            hop,
            quantile,
            max_us: e.max_ms * 1e3,
        })
    }

    /// `mocap_to_setpoint:p99=2ms` (or `=250us`; a plain number is ms).
    pub fn parse_flag(text: &str) -> Result<Self, BudgetError> {
        let bad = || BudgetError::Flag { text: text.into() };
        let (hop, rest) = text.split_once(':').ok_or_else(bad)?;
        let (quantile, limit) = rest.split_once('=').ok_or_else(bad)?;
        let (number, scale) = if let Some(n) = limit.strip_suffix("ms") {
            (n, 1.0)
        } else if let Some(n) = limit.strip_suffix("us") {
            (n, 1e-3)
        } else {
            (limit, 1.0)
        };
        let ms: f64 = number.trim().parse().map_err(|_| bad())?;
        Self::from_entry(
            0,
            &BudgetEntry {
                hop: hop.trim().into(),
                quantile: quantile.trim().into(),
                max_ms: ms * scale,
            },
        )
    }

    pub fn check(&self, measured: Option<&Quantiles>) -> Verdict {
        let measured_us = measured.map(|q| self.quantile.of(q));
        Verdict {
            hop: self.hop,
            quantile: self.quantile,
            limit_us: self.max_us,
            measured_us,
            held: measured_us.is_some_and(|m| m <= self.max_us),
        }
    }
}

impl LatencyConfig {
    pub fn budgets(&self) -> Result<Vec<Budget>, BudgetError> {
        self.budget
            .iter()
            .enumerate()
            .map(|(i, e)| Budget::from_entry(i + 1, e))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(p99_us: f64) -> Quantiles {
        Quantiles {
            n: 10,
            p50_us: p99_us / 2.0,
            p90_us: p99_us * 0.9,
            p99_us,
            p999_us: p99_us,
            max_us: p99_us,
        }
    }

    #[test]
    fn a_flag_budget_holds_below_and_breaks_above_its_limit() {
        let b = Budget::parse_flag("mocap_to_setpoint:p99=2ms").unwrap();
        assert_eq!(
            (b.hop, b.quantile, b.max_us),
            (Hop::MocapToSetpoint, Quantile::P99, 2000.0)
        );
        assert!(b.check(Some(&q(1999.0))).held);
        let broken = b.check(Some(&q(2500.0)));
        assert!(!broken.held);
        assert!(
            broken.describe().contains("mocap_to_setpoint"),
            "{}",
            broken.describe()
        );
        assert!(
            broken.describe().contains("2.500 ms > 2 ms"),
            "{}",
            broken.describe()
        );
        assert_eq!(
            Budget::parse_flag("hint_to_estimate:p50=250us")
                .unwrap()
                .max_us,
            250.0
        );
    }

    #[test]
    fn a_hop_never_seen_breaks_its_budget() {
        let b = Budget::parse_flag("push_to_setpoint:max=50").unwrap();
        let v = b.check(None);
        assert!(!v.held && v.measured_us.is_none());
        assert!(v.describe().contains("no samples"));
    }

    #[test]
    fn bad_budgets_name_what_is_wrong() {
        assert!(matches!(
            Budget::parse_flag("mocap_to_setpoint"),
            Err(BudgetError::Flag { .. })
        ));
        let e = Budget::parse_flag("mocap_to_moon:p99=2ms").unwrap_err();
        assert!(
            e.to_string().contains("mocap_to_setpoint"),
            "lists the hops: {e}"
        );
        let e = Budget::parse_flag("mocap_to_setpoint:p95=2ms").unwrap_err();
        assert!(e.to_string().contains("quantile"), "{e}");
        let e = Budget::parse_flag("mocap_to_setpoint:p99=-1ms").unwrap_err();
        assert!(e.to_string().contains("max_ms"), "{e}");
    }

    #[test]
    fn the_config_file_refuses_unknown_keys_and_numbers_its_budgets() {
        let cfg: LatencyConfig = hint_runtime::parse_toml(
            "[[budget]]\nhop = \"hint_to_estimate\"\nmax_ms = 5\n\n[[budget]]\nhop = \"x\"\nmax_ms = 1\n",
        )
        .unwrap();
        let e = cfg.budgets().unwrap_err();
        assert!(e.to_string().starts_with("budget 2:"), "{e}");
        let err =
            hint_runtime::parse_toml::<LatencyConfig>("[[budget]]\nhop = \"x\"\nmax_us = 1\n")
                .unwrap_err();
        assert!(err.contains("max_us"), "{err}");
    }
}
