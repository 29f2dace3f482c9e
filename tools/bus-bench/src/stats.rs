//! Percentiles of a latency sample.

pub struct Summary {
    pub p50_us: f64,
    pub p90_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub n: usize,
}

pub fn summarize(mut ns: Vec<u64>) -> Summary {
    ns.sort_unstable();
    let at = |q: f64| {
        let i = ((ns.len() as f64 - 1.0) * q).round() as usize;
        ns[i] as f64 / 1_000.0
    };
    Summary {
        p50_us: at(0.50),
        p90_us: at(0.90),
        p99_us: at(0.99),
        max_us: at(1.0),
        n: ns.len(),
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "n={} p50={:.1} µs p90={:.1} µs p99={:.1} µs max={:.1} µs",
            self.n, self.p50_us, self.p90_us, self.p99_us, self.max_us
        )
    }
}
