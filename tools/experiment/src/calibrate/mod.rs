//! `hint-experiment calibrate`: fit the simulated participant's physical
//! parameters to the paper's Experiment 1 and 3 figures on one set of seeds
//! (a compass search, each evaluation a batch of the six conditions), then
//! report the fitted participant on fresh seeds with 95% intervals.

mod search;
mod targets;

use crate::cli::CalibrateArgs;
use crate::conditions::ConditionName;
use crate::lab::{ensure_dir, Lab, EXP1_SCENE, EXP3_SCENE};
use crate::metrics::success_by_target;
use crate::output::{merge_summary, write_json};
use crate::runner::{pool, run_in};
use anyhow::{Context, Result};
use hint_sim::{SimConfig, TrialRecord};
use indicatif::{ProgressBar, ProgressStyle};
use search::{compass_search, Dimension};
use serde_json::json;
use std::fmt::Write as _;
use targets::{figures, BatchFigures, CONDITIONS};

/// The participant's physical parameters that are fitted, with the range a
/// person could plausibly show and the first step of the search.
fn dimensions() -> Vec<Dimension> {
    let d = |key, lo, hi, step, min_step| Dimension {
        key,
        lo,
        hi,
        step,
        min_step,
    };
    vec![
        // How far a deliberate push strays from the line to the goal.
        d("participant.push_direction_sd_deg", 5.0, 80.0, 10.0, 1.25),
        // ... and a push meant only to give the direction, before speaking.
        d("participant.coarse_push_sd_deg", 5.0, 90.0, 15.0, 2.0),
        // How hard people push: the speed the shove gives the blimp.
        d("participant.push_speed_mps", 0.2, 0.8, 0.1, 0.025),
        // How far a person misjudges the target's bearing from the blimp's heading.
        d(
            "participant.bearing_judgement_sd_deg",
            0.0,
            60.0,
            10.0,
            1.25,
        ),
        // How often a spoken word is misheard or misspoken.
        d("speech.word_error_rate", 0.0, 0.4, 0.05, 0.01),
        // How long a person watches before giving up on waiting and correcting.
        d("participant.watch_s", 0.5, 6.0, 1.0, 0.25),
    ]
}

fn sim_value(sim: &SimConfig, key: &str) -> Result<f64> {
    let mut v = serde_json::to_value(sim).context("serialising the sim config")?;
    for part in key.split('.') {
        v = v
            .get(part)
            .cloned()
            .with_context(|| format!("no sim parameter `{key}`"))?;
    }
    v.as_f64()
        .with_context(|| format!("sim parameter `{key}` is not a number"))
}

fn sim_with(base: &SimConfig, dims: &[Dimension], x: &[f64]) -> Result<SimConfig> {
    let mut sim = *base;
    for (d, v) in dims.iter().zip(x) {
        sim.set(d.key, &v.to_string())
            .with_context(|| format!("setting {}", d.key))?;
    }
    sim.validate().context("fitted sim parameters")?;
    Ok(sim)
}

/// The two labs an evaluation runs in (Experiment 1's and 3's scenes).
struct Labs {
    exp1: Lab,
    exp3: Lab,
}

impl Labs {
    fn with_sim(&self, sim: SimConfig) -> Self {
        let mut l = Labs {
            exp1: self.exp1.clone(),
            exp3: self.exp3.clone(),
        };
        l.exp1.sim = sim;
        l.exp3.sim = sim;
        l
    }

    fn lab(&self, c: ConditionName) -> &Lab {
        match c {
            ConditionName::Exp1Push | ConditionName::Exp1Voice | ConditionName::Exp1Combined => {
                &self.exp1
            }
            _ => &self.exp3,
        }
    }

    /// The six conditions at `seed`: `exp1_trials` per Experiment 1 condition,
    /// `exp3_trials` per prior.
    fn run(
        &self,
        pool: &rayon::ThreadPool,
        seed: u64,
        exp1_trials: usize,
        exp3_trials: usize,
        bar: Option<&ProgressBar>,
    ) -> Result<[Vec<TrialRecord>; 6]> {
        let mut out: [Vec<TrialRecord>; 6] = Default::default();
        for (slot, c) in out.iter_mut().zip(CONDITIONS) {
            let n = if std::ptr::eq(self.lab(c), &self.exp1) {
                exp1_trials
            } else {
                exp3_trials
            };
            *slot = run_in(pool, &c.setups(self.lab(c), n, seed)?, bar)
                .with_context(|| format!("running {}", c.label()))?;
        }
        Ok(out)
    }
}

pub fn run(args: &CalibrateArgs) -> Result<()> {
    let common = &args.common;
    let fit_seed = common.seed.unwrap_or(101);
    let exp1_trials = common.trials.unwrap_or(100);
    let exp3_trials = args.exp3_trials;
    let labs = Labs {
        exp1: Lab::from_flags(common, EXP1_SCENE)?,
        exp3: Lab::from_flags(common, EXP3_SCENE)?,
    };
    let out = common.out.join("calibrate");
    ensure_dir(&out)?;
    let dims = dimensions();
    let base = labs.exp1.sim;
    let x0: Vec<f64> = dims
        .iter()
        .map(|d| sim_value(&base, d.key))
        .collect::<Result<_>>()?;
    let pool = pool(common.jobs)?;

    let bar = ProgressBar::new(args.max_evals as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "calibrate [{bar:30}] {pos}/{len} evaluations ({elapsed}, ~{eta} left) best loss {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let mut best_seen = f64::INFINITY;
    let objective = |x: &[f64]| -> Result<f64> {
        let sim = sim_with(&base, &dims, x)?;
        let records = labs
            .with_sim(sim)
            .run(&pool, fit_seed, exp1_trials, exp3_trials, None)?;
        let loss = figures(&records).loss;
        best_seen = best_seen.min(loss);
        bar.inc(1);
        bar.set_message(format!("{best_seen:.2}"));
        tracing::debug!(?x, loss, "evaluated");
        Ok(loss)
    };
    let (x, fit_loss, log) = compass_search(&dims, &x0, args.max_evals, objective)?;
    bar.finish_and_clear();
    let fitted = sim_with(&base, &dims, &x)?;

    let fit_records = labs
        .with_sim(fitted)
        .run(&pool, fit_seed, exp1_trials, exp3_trials, None)?;
    let fit = figures(&fit_records);
    // The fitted participant on seeds the search never saw, at the paper's sizes.
    let report_records = labs
        .with_sim(fitted)
        .run(&pool, args.report_seed, 100, 40, None)?;
    let report = figures(&report_records);
    let by_target = success_by_target(&report_records[2], labs.exp1.scene.len());

    print_report(
        &dims,
        &x0,
        &x,
        fit_seed,
        fit_loss,
        args.report_seed,
        &report,
        &labs,
        &by_target,
    );
    std::fs::write(out.join("fitted.toml"), fitted_toml(&dims, &x))
        .with_context(|| format!("writing {}", out.join("fitted.toml").display()))?;
    let params: Vec<_> = dims
        .iter()
        .zip(x0.iter().zip(&x))
        .map(|(d, (s, v))| json!({"key": d.key, "start": s, "fitted": v, "lo": d.lo, "hi": d.hi}))
        .collect();
    let summary = json!({
        "fit_seed": fit_seed, "report_seed": args.report_seed,
        "evaluations": log.len(), "fit_loss": fit_loss, "report_loss": report.loss,
        "params": params, "fit_terms": fit.terms, "report_terms": report.terms,
        "exp1_combined_success_by_target": by_target,
    });
    write_json(
        &out.join("report.json"),
        &json!({"summary": summary, "search": log, "report": report}),
    )?;
    if let Some(path) = &common.summary_json {
        merge_summary(path, "calibration", summary)?;
    }
    Ok(())
}

/// The fitted values as a sim config file (the sections `--sim-config` reads).
fn fitted_toml(dims: &[Dimension], x: &[f64]) -> String {
    let mut text = String::from(
        "# The simulated participant fitted by `hint-experiment calibrate` (only the\n\
         # fitted parameters; every other one keeps its default in shared/sim).\n",
    );
    for section in ["participant", "speech"] {
        let _ = write!(text, "\n[{section}]\n");
        for (d, v) in dims.iter().zip(x) {
            if let Some(field) = d
                .key
                .strip_prefix(section)
                .and_then(|k| k.strip_prefix('.'))
            {
                let _ = writeln!(text, "{field} = {}", round(*v));
            }
        }
    }
    text
}

fn round(v: f64) -> f64 {
    (v * 1e4).round() / 1e4
}

#[allow(clippy::too_many_arguments)]
fn print_report(
    dims: &[Dimension],
    x0: &[f64],
    x: &[f64],
    fit_seed: u64,
    fit_loss: f64,
    report_seed: u64,
    report: &BatchFigures,
    labs: &Labs,
    by_target: &[(usize, usize)],
) {
    println!("\nCalibration: fitted on seed {fit_seed} (loss {fit_loss:.2}), reported on seed {report_seed} (loss {:.2})", report.loss);
    println!("{:<42} {:>10} {:>10}", "parameter", "start", "fitted");
    for (d, (s, v)) in dims.iter().zip(x0.iter().zip(x)) {
        println!("{:<42} {:>10.3} {:>10.3}", d.key, s, v);
    }
    println!(
        "\n{:<64} {:>7} {:>7} {:>17}  holds",
        "figure (fresh seeds: 100 trials per exp1 condition, 40 per prior)",
        "paper",
        "ours",
        "95% interval"
    );
    for t in &report.terms {
        println!(
            "{:<64} {:>7.2} {:>7.2} {:>17}  {}",
            t.name,
            t.paper,
            t.ours,
            format!("[{:.2}, {:.2}]", t.ci.0, t.ci.1),
            if t.holds() { "yes" } else { "no" }
        );
    }
    for (name, f) in [
        ("push", &report.push),
        ("voice", &report.voice),
        ("combined", &report.combined),
    ] {
        println!(
            "exp1 {name:<9} success {:>4.0}%  by cues {:?}",
            100.0 * f.success_rate,
            f.interactions_histogram
        );
    }
    let c = &report.combined;
    let beats =
        c.success_rate > report.push.success_rate && c.success_rate > report.voice.success_rate;
    println!(
        "paper: combined beats either modality alone — here: {}",
        if beats { "holds" } else { "does not hold" }
    );
    let names: Vec<String> = labs
        .exp1
        .scene
        .goals
        .iter()
        .zip(by_target)
        .enumerate()
        .map(|(i, (g, (s, n)))| format!("{} {} {s}/{n}", i + 1, g.name))
        .collect();
    println!("exp1 combined success by target: {}", names.join(", "));
}
