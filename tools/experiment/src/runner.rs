//! Running trials in parallel. Each trial carries its own seed and the results
//! are collected in trial order, so any number of jobs gives the same output.

use anyhow::{Context, Result};
use hint_sim::{run_trial, TrialRecord, TrialSetup};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

/// Run every setup on `jobs` threads, with a progress bar on stderr labelled `label`.
pub fn run_all(setups: &[TrialSetup], jobs: usize, label: &str) -> Result<Vec<TrialRecord>> {
    let pool = pool(jobs)?;
    let bar = ProgressBar::new(setups.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>18} [{bar:30}] {pos}/{len} trials ({elapsed})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    let out = run_in(&pool, setups, Some(&bar));
    bar.finish_and_clear();
    tracing::debug!(label, trials = setups.len(), "condition done");
    out.with_context(|| format!("running {label}"))
}

/// `jobs` worker threads (at least one).
pub fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("starting the worker threads")
}

/// Run every setup on `pool`, in trial order, ticking `bar` per trial if given.
pub fn run_in(
    pool: &rayon::ThreadPool,
    setups: &[TrialSetup],
    bar: Option<&ProgressBar>,
) -> Result<Vec<TrialRecord>> {
    let out: Result<Vec<TrialRecord>, _> = pool.install(|| {
        setups
            .par_iter()
            .map(|s| {
                let r = run_trial(s);
                if let Some(b) = bar {
                    b.inc(1);
                }
                r
            })
            .collect()
    });
    Ok(out?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conditions::ConditionName;
    use crate::lab::Lab;
    use hint_intent::FilterConfig;
    use hint_sim::SimConfig;

    #[test]
    fn one_job_and_two_jobs_give_identical_trials() {
        let cond = ConditionName::Exp1Combined;
        let scene = hint_runtime::parse_toml(cond.builtin_scene()).unwrap();
        let filter = FilterConfig {
            particles: 300,
            ..FilterConfig::default()
        };
        let lab = Lab::new(scene, filter, SimConfig::default()).unwrap();
        let setups = cond.setups(&lab, 6, 5).unwrap();
        let one = run_all(&setups, 1, "jobs=1").unwrap();
        let two = run_all(&setups, 2, "jobs=2").unwrap();
        assert_eq!(one, two);
        let targets: Vec<usize> = one.iter().map(|r| r.target).collect();
        assert!(
            targets.windows(2).any(|w| w[0] != w[1]),
            "targets vary: {targets:?}"
        );
    }
}
