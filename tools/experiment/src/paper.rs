//! The paper's figures, for the side-by-side tables.

/// Experiment 1, success within 5 interactions, by modality (None: not reported).
pub fn exp1_success(modality: &str) -> Option<f64> {
    match modality {
        "combined" => Some(0.86),
        // "37 failures in 100" for voice only.
        "voice" => Some(0.63),
        _ => None,
    }
}

/// Experiment 3, mean interactions to the correct commitment, by prior.
pub fn exp3_mean(prior: &str) -> Option<f64> {
    match prior {
        "uniform" => Some(1.75),
        "helpful" => Some(1.45),
        "adversarial" => Some(1.88),
        _ => None,
    }
}

pub fn pct(x: f64) -> String {
    format!("{:.0}%", 100.0 * x)
}

pub fn opt_pct(x: Option<f64>) -> String {
    x.map(pct).unwrap_or_else(|| "—".into())
}

pub fn opt2(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.2}")).unwrap_or_else(|| "—".into())
}
