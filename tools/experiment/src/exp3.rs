//! Experiment 3: the combined condition under three priors over the goals.

use crate::cli::Common;
use crate::conditions::{ConditionName, PriorKind, EXP1_MAX_CUES, EXP3_MAX_CUES};
use crate::lab::{ensure_dir, Lab, EXP3_SCENE};
use crate::metrics::{success_figures, SuccessFigures};
use crate::output::{merge_summary, write_trials};
use crate::paper::{self, opt2, pct};
use crate::plots::{self, BarChart};
use crate::runner::run_all;
use anyhow::Result;
use serde_json::json;

fn condition(kind: PriorKind) -> ConditionName {
    match kind {
        PriorKind::Uniform => ConditionName::Exp3Uniform,
        PriorKind::Helpful => ConditionName::Exp3Helpful,
        PriorKind::Adversarial => ConditionName::Exp3Adversarial,
    }
}

pub fn run(args: &Common) -> Result<()> {
    let seed = args.seed.unwrap_or(1);
    let trials = args.trials.unwrap_or(40);
    let lab = Lab::from_flags(args, EXP3_SCENE)?;
    let out = args.out.join("exp3");
    ensure_dir(&out)?;

    let mut figures: Vec<(PriorKind, SuccessFigures, usize)> = Vec::new();
    let mut all = Vec::new();
    for kind in PriorKind::ALL {
        let cond = condition(kind);
        let records = run_all(&cond.setups(&lab, trials, seed)?, args.jobs, cond.label())?;
        let f = success_figures(&records, EXP3_MAX_CUES);
        let within5 = records
            .iter()
            .filter(|r| r.cues_to_success.is_some_and(|n| n <= EXP1_MAX_CUES))
            .count();
        figures.push((kind, f, within5));
        all.push((cond.label(), records));
    }
    write_trials(&out.join("trials.json"), &all)?;

    println!(
        "\nExperiment 3: combined condition, {} goals, n = {trials} per prior, seed {seed}; up to {EXP3_MAX_CUES} cues",
        lab.scene.len()
    );
    println!(
        "{:<12} {:>10} {:>8} {:>12} {:>12}",
        "prior", "mean cues", "paper", "success<=5", "success<=10"
    );
    for (kind, f, within5) in &figures {
        println!(
            "{:<12} {:>10} {:>8} {:>12} {:>12}",
            kind.name(),
            opt2(f.mean_interactions),
            opt2(paper::exp3_mean(kind.name())),
            pct(*within5 as f64 / f.trials.max(1) as f64),
            pct(f.success_rate)
        );
    }
    let mean = |k: PriorKind| {
        figures
            .iter()
            .find(|f| f.0 == k)
            .and_then(|f| f.1.mean_interactions)
    };
    if let (Some(u), Some(h), Some(a)) = (
        mean(PriorKind::Uniform),
        mean(PriorKind::Helpful),
        mean(PriorKind::Adversarial),
    ) {
        println!(
            "paper: helpful < uniform < adversarial, adversarial costs little (+0.13 cues) — here: {:.2} / {:.2} / {:.2}, adversarial {:+.2} cues vs uniform",
            h, u, a, a - u
        );
    }

    if let Some(path) = &args.summary_json {
        let mut v = serde_json::Map::new();
        for (kind, f, within5) in &figures {
            v.insert(
                kind.name().to_string(),
                json!({"mean_interactions": f.mean_interactions, "success_rate": f.success_rate,
                       "success_rate_within_5": *within5 as f64 / f.trials.max(1) as f64,
                       "interactions_histogram": f.interactions_histogram, "trials": f.trials}),
            );
        }
        merge_summary(path, "exp3", serde_json::Value::Object(v))?;
    }
    if !args.no_plots {
        let names: Vec<String> = figures.iter().map(|f| f.0.name().to_string()).collect();
        let chart = BarChart {
            title: format!("Experiment 3: mean cues to the correct commitment (n = {trials})"),
            y_label: "mean cues (successes)".into(),
            categories: names.clone(),
            series: vec![(
                "simulation".into(),
                figures
                    .iter()
                    .map(|f| f.1.mean_interactions.unwrap_or(0.0))
                    .collect(),
            )],
            paper: Some(names.iter().map(|n| paper::exp3_mean(n)).collect()),
            y_max: figures
                .iter()
                .filter_map(|f| f.1.mean_interactions)
                .fold(2.0, f64::max)
                * 1.4,
            value_text: |v| format!("{v:.2}"),
            tick_text: plots::ticks_plain,
        };
        plots::save(&chart, &out.join("mean_interactions"), (760, 480))?;
    }
    Ok(())
}
