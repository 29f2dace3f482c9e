//! Percentiles of a latency sample, as a Markdown table row.

pub struct Summary {
    pub n: usize,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

pub fn summarize(mut ns: Vec<u64>) -> Option<Summary> {
    if ns.is_empty() {
        return None;
    }
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() as f64 - 1.0) * q).round() as usize] as f64 / 1e3;
    Some(Summary {
        n: ns.len(),
        p50_us: at(0.5),
        p99_us: at(0.99),
        max_us: at(1.0),
    })
}

/// `| what | n | p50 | p99 | max | note |`, in µs.
pub fn row(what: &str, s: Option<Summary>, note: &str) -> String {
    match s {
        Some(s) => format!(
            "| {what} | {} | {:.1} | {:.1} | {:.1} | {note} |",
            s.n, s.p50_us, s.p99_us, s.max_us
        ),
        None => format!("| {what} | 0 | – | – | – | {note} |"),
    }
}
