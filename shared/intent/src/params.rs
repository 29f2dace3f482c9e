//! Filter parameters: the TOML/flag form (degrees) and the validated form (radians).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The filter's parameters as a person writes them: angles in degrees.
/// Every field is optional in a file; a missing one takes the default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterConfig {
    /// Number of particles N.
    pub particles: usize,
    /// Push likelihood concentration κ_p.
    pub kappa_p: f64,
    /// Directional-hint likelihood base κ_d.
    pub kappa_d: f64,
    /// Bearing tolerance σ_d of a directional hint, degrees.
    pub sigma_d_deg: f64,
    /// Floor ε_d of the directional exponent γ.
    pub eps_d: f64,
    /// Random-walk step σ_ϑ of the eigenvector angles, degrees.
    pub sigma_theta_deg: f64,
    /// Random-walk step σ_r of the eigenvalue ratio r.
    pub sigma_r: f64,
    /// Lower bound of r.
    pub r_min: f64,
    /// Minimum angular separation of the two eigenvectors, degrees (modulo 180°).
    pub min_sep_deg: f64,
    /// Floor m: particles every goal keeps after resampling.
    pub floor_m: usize,
    /// Push window length τ, seconds.
    pub tau_s: f64,
    /// Mocap rate f_m, Hz.
    pub f_m_hz: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            particles: 2000,
            kappa_p: 10.0,
            kappa_d: 30.0,
            sigma_d_deg: 35.0,
            eps_d: 0.05,
            sigma_theta_deg: 6.0,
            sigma_r: 0.05,
            r_min: 0.1,
            min_sep_deg: 20.0,
            floor_m: 5,
            tau_s: 5.0,
            f_m_hz: 120.0,
        }
    }
}

/// The keys `set` accepts, in the order the CLI documents them.
pub const CONFIG_KEYS: [&str; 12] = [
    "particles",
    "kappa_p",
    "kappa_d",
    "sigma_d_deg",
    "eps_d",
    "sigma_theta_deg",
    "sigma_r",
    "r_min",
    "min_sep_deg",
    "floor_m",
    "tau_s",
    "f_m_hz",
];

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    #[error("unknown filter parameter `{0}` (known: {known})", known = CONFIG_KEYS.join(", "))]
    UnknownKey(String),
    #[error("filter parameter `{field}`: cannot read `{value}` as a number")]
    NotANumber { field: &'static str, value: String },
    #[error("filter parameter `{field}` = {value} is out of range: expected {expected}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
}

impl FilterConfig {
    /// Override one parameter from its text form, as `--set key=value` does.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ParamError> {
        let field = CONFIG_KEYS
            .iter()
            .copied()
            .find(|k| *k == key)
            .ok_or_else(|| ParamError::UnknownKey(key.to_string()))?;
        let not_a_number = || ParamError::NotANumber {
            field,
            value: value.to_string(),
        };
        let real = || value.trim().parse::<f64>().map_err(|_| not_a_number());
        let count = || value.trim().parse::<usize>().map_err(|_| not_a_number());
        match field {
            "particles" => self.particles = count()?,
            "floor_m" => self.floor_m = count()?,
            "kappa_p" => self.kappa_p = real()?,
            "kappa_d" => self.kappa_d = real()?,
            "sigma_d_deg" => self.sigma_d_deg = real()?,
            "eps_d" => self.eps_d = real()?,
            "sigma_theta_deg" => self.sigma_theta_deg = real()?,
            "sigma_r" => self.sigma_r = real()?,
            "r_min" => self.r_min = real()?,
            "min_sep_deg" => self.min_sep_deg = real()?,
            "tau_s" => self.tau_s = real()?,
            "f_m_hz" => self.f_m_hz = real()?,
            _ => unreachable!("CONFIG_KEYS and this match list the same keys"),
        }
        Ok(())
    }

    /// Check every value and convert to the form the filter uses.
    pub fn validate(&self) -> Result<FilterParams, ParamError> {
        fn check(
            field: &'static str,
            value: f64,
            ok: bool,
            expected: &'static str,
        ) -> Result<(), ParamError> {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ParamError::OutOfRange {
                    field,
                    value,
                    expected,
                })
            }
        }
        let c = self;
        check(
            "particles",
            c.particles as f64,
            (1..=10_000_000).contains(&c.particles),
            "1 ..= 10000000",
        )?;
        check("kappa_p", c.kappa_p, c.kappa_p >= 0.0, ">= 0")?;
        check(
            "kappa_d",
            c.kappa_d,
            c.kappa_d >= 1.0,
            ">= 1 (below 1 a hint would repel)",
        )?;
        check(
            "sigma_d_deg",
            c.sigma_d_deg,
            c.sigma_d_deg > 0.0 && c.sigma_d_deg <= 180.0,
            "in (0, 180]",
        )?;
        check(
            "eps_d",
            c.eps_d,
            (0.0..=1.0).contains(&c.eps_d),
            "in [0, 1]",
        )?;
        check(
            "sigma_theta_deg",
            c.sigma_theta_deg,
            (0.0..=180.0).contains(&c.sigma_theta_deg),
            "in [0, 180]",
        )?;
        check(
            "sigma_r",
            c.sigma_r,
            (0.0..=1.0).contains(&c.sigma_r),
            "in [0, 1]",
        )?;
        check(
            "r_min",
            c.r_min,
            c.r_min > 0.0 && c.r_min <= 1.0,
            "in (0, 1]",
        )?;
        check(
            "min_sep_deg",
            c.min_sep_deg,
            c.min_sep_deg > 0.0 && c.min_sep_deg < 90.0,
            "in (0, 90)",
        )?;
        check(
            "floor_m",
            c.floor_m as f64,
            c.floor_m <= c.particles,
            "<= particles",
        )?;
        check("tau_s", c.tau_s, c.tau_s > 0.0, "> 0")?;
        check("f_m_hz", c.f_m_hz, c.f_m_hz > 0.0, "> 0")?;
        check(
            "tau_s",
            c.tau_s * c.f_m_hz,
            c.tau_s * c.f_m_hz >= 1.0,
            "tau_s * f_m_hz >= 1 sample per push window",
        )?;
        Ok(FilterParams {
            particles: c.particles,
            kappa_p: c.kappa_p,
            kappa_d: c.kappa_d,
            sigma_d: c.sigma_d_deg.to_radians(),
            eps_d: c.eps_d,
            sigma_theta: c.sigma_theta_deg.to_radians(),
            sigma_r: c.sigma_r,
            r_min: c.r_min,
            min_sep: c.min_sep_deg.to_radians(),
            floor_m: c.floor_m,
            window_samples: c.tau_s * c.f_m_hz,
        })
    }
}

/// Validated parameters, angles in radians. Build with [`FilterConfig::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FilterParams {
    pub particles: usize,
    pub kappa_p: f64,
    pub kappa_d: f64,
    pub sigma_d: f64,
    pub eps_d: f64,
    pub sigma_theta: f64,
    pub sigma_r: f64,
    pub r_min: f64,
    pub min_sep: f64,
    pub floor_m: usize,
    /// N_τ = τ·f_m, the number of mocap samples in one push window.
    pub window_samples: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterConfig::default()
            .validate()
            .expect("the default configuration is valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_documented_values() {
        let p = FilterParams::default();
        assert_eq!(p.particles, 2000);
        assert_eq!(p.window_samples, 600.0);
        assert!((p.sigma_d - 35f64.to_radians()).abs() < 1e-15);
        assert!((p.min_sep - 20f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn set_names_the_field_of_a_bad_value() {
        let mut c = FilterConfig::default();
        c.set("kappa_d", "0.5").unwrap();
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("kappa_d"), "{err}");
        assert!(matches!(
            c.set("kappa_x", "1"),
            Err(ParamError::UnknownKey(_))
        ));
        assert!(matches!(
            c.set("particles", "many"),
            Err(ParamError::NotANumber {
                field: "particles",
                ..
            })
        ));
        let mut c = FilterConfig::default();
        c.set("sigma_d_deg", "nan").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("sigma_d_deg"));
    }

    #[test]
    fn toml_rejects_unknown_fields() {
        let e = toml_free_parse("kappa_q = 3");
        assert!(e.is_err());
    }

    // Deserialize through serde's value model without pulling in a TOML parser here.
    fn toml_free_parse(_s: &str) -> Result<FilterConfig, String> {
        use serde::de::value::{Error, MapDeserializer};
        let pairs = vec![("kappa_q", 3.0f64)];
        let de: MapDeserializer<_, Error> = MapDeserializer::new(pairs.into_iter());
        FilterConfig::deserialize(de).map_err(|e| e.to_string())
    }
}
