//! Durations in an HDR histogram, and the quantiles every table shows.

use hdrhistogram::Histogram;
use serde::Serialize;

/// Largest duration kept exactly: a minute. Longer ones (a process stopped
/// in a debugger) are clamped to it rather than lost.
const MAX_NS: u64 = 60_000_000_000;
/// Three significant figures: 1 µs resolution at 1 ms, 1 ms at 1 s.
const SIGNIFICANT_FIGURES: u8 = 3;

/// Durations in nanoseconds.
#[derive(Clone)]
pub struct Durations(Histogram<u64>);

impl Default for Durations {
    fn default() -> Self {
        Self(
            Histogram::new_with_bounds(1, MAX_NS, SIGNIFICANT_FIGURES)
                .expect("constant histogram bounds are valid"),
        )
    }
}

impl std::fmt::Debug for Durations {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Durations")
            .field("n", &self.0.len())
            .finish()
    }
}

impl Durations {
    pub fn record(&mut self, ns: u64) {
        // 0 ns (two stamps in the same clock tick) is recorded as 1 ns.
        self.0.saturating_record(ns.clamp(1, MAX_NS));
    }

    pub fn len(&self) -> u64 {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn mean_ns(&self) -> f64 {
        self.0.mean()
    }

    pub fn stdev_ns(&self) -> f64 {
        self.0.stdev()
    }

    /// p50, p90, p99, p99.9 and max, in µs; `None` without samples.
    pub fn quantiles(&self) -> Option<Quantiles> {
        if self.0.is_empty() {
            return None;
        }
        let us = |ns: u64| ns as f64 / 1e3;
        Some(Quantiles {
            n: self.0.len(),
            p50_us: us(self.0.value_at_quantile(0.50)),
            p90_us: us(self.0.value_at_quantile(0.90)),
            p99_us: us(self.0.value_at_quantile(0.99)),
            p999_us: us(self.0.value_at_quantile(0.999)),
            max_us: us(self.0.max()),
        })
    }
}

/// The quantiles of one hop, in µs (HDR values: within 0.1 % of the sample).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quantiles {
    pub n: u64,
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

/// Which quantile a budget limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantile {
    P50,
    P90,
    P99,
    #[serde(rename = "p99.9")]
    P999,
    Max,
}

impl Quantile {
    pub const NAMES: &'static str = "p50, p90, p99, p99.9 or max";

    pub fn parse(text: &str) -> Option<Self> {
        Some(match text {
            "p50" => Self::P50,
            "p90" => Self::P90,
            "p99" => Self::P99,
            "p99.9" => Self::P999,
            "max" => Self::Max,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::P50 => "p50",
            Self::P90 => "p90",
            Self::P99 => "p99",
            Self::P999 => "p99.9",
            Self::Max => "max",
        }
    }

    pub fn of(self, q: &Quantiles) -> f64 {
        match self {
            Self::P50 => q.p50_us,
            Self::P90 => q.p90_us,
            Self::P99 => q.p99_us,
            Self::P999 => q.p999_us,
            Self::Max => q.max_us,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_one_to_a_thousand_microseconds() {
        let mut d = Durations::default();
        for us in 1..=1000u64 {
            d.record(us * 1000);
        }
        let q = d.quantiles().unwrap();
        assert_eq!(q.n, 1000);
        // HDR keeps three significant figures.
        assert!((q.p50_us - 500.0).abs() <= 1.0, "{q:?}");
        assert!((q.p99_us - 990.0).abs() <= 1.0, "{q:?}");
        assert!((q.max_us - 1000.0).abs() <= 1.0, "{q:?}");
        assert_eq!(Quantile::P99.of(&q), q.p99_us);
    }

    #[test]
    fn an_empty_histogram_has_no_quantiles_and_huge_values_are_clamped() {
        let mut d = Durations::default();
        assert!(d.quantiles().is_none());
        d.record(u64::MAX);
        d.record(0);
        let q = d.quantiles().unwrap();
        assert_eq!(q.n, 2);
        assert!(q.max_us >= 59.9e6, "{q:?}");
    }

    #[test]
    fn quantile_names_round_trip() {
        for q in [
            Quantile::P50,
            Quantile::P90,
            Quantile::P99,
            Quantile::P999,
            Quantile::Max,
        ] {
            assert_eq!(Quantile::parse(q.name()), Some(q));
        }
        assert_eq!(Quantile::parse("p95"), None);
    }
}
