//! Experiment 1: eight goals, the target drawn per trial; success is committing
//! to it within five cues, for push only, voice only and combined; and (not
//! in the paper) combined with questions, and a push then pointing beside
//! the push then voice of "combined".

use crate::cli::Common;
use crate::conditions::{ConditionName, EXP1_MAX_CUES};
use crate::lab::{ensure_dir, Lab, EXP1_SCENE};
use crate::metrics::{success_by_target, success_figures, SuccessFigures};
use crate::output::{merge_summary, write_trials};
use crate::paper::{self, opt2, opt_pct, pct};
use crate::plots::{self, BarChart};
use crate::runner::run_all;
use anyhow::Result;
use serde_json::json;

const CONDITIONS: [(&str, ConditionName); 5] = [
    ("push", ConditionName::Exp1Push),
    ("voice", ConditionName::Exp1Voice),
    ("combined", ConditionName::Exp1Combined),
    // Not in the paper: the robot asks when two goals are close.
    ("combined+questions", ConditionName::Exp1CombinedQuestions),
    // Not in the paper: push, then point (hint_sim::pointing's reading error).
    ("push+point", ConditionName::Exp1PushPoint),
];

pub fn run(args: &Common) -> Result<()> {
    let seed = args.seed.unwrap_or(1);
    let trials = args.trials.unwrap_or(100);
    let lab = Lab::from_flags(args, EXP1_SCENE)?;
    let out = args.out.join("exp1");
    ensure_dir(&out)?;

    let mut figures: Vec<(&str, SuccessFigures)> = Vec::new();
    let mut by_target = Vec::new();
    let mut asked = 0u32;
    let mut all = Vec::new();
    for (name, cond) in CONDITIONS {
        let records = run_all(&cond.setups(&lab, trials, seed)?, args.jobs, cond.label())?;
        asked += records.iter().map(|r| r.questions).sum::<u32>();
        figures.push((name, success_figures(&records, EXP1_MAX_CUES)));
        by_target.push((name, success_by_target(&records, lab.scene.len())));
        all.push((cond.label(), records));
    }
    write_trials(&out.join("trials.json"), &all)?;
    print_table(&lab, &figures, trials, seed);
    println!("combined+questions: the robot asked {asked} questions in {trials} trials (each answer counts as a cue)");
    println!("success by target goal (successes/trials; the paper's hardest are 3 and 6):");
    for (name, by) in &by_target {
        let cells: Vec<String> = by
            .iter()
            .enumerate()
            .map(|(i, (s, n))| format!("{}:{s}/{n}", i + 1))
            .collect();
        println!("  {name:<9} {}", cells.join("  "));
    }

    if let Some(path) = &args.summary_json {
        let mut v = serde_json::Map::new();
        for (name, f) in &figures {
            v.insert(
                name.to_string(),
                json!({"success_rate": f.success_rate, "interactions_histogram": f.interactions_histogram,
                       "mean_interactions": f.mean_interactions, "trials": f.trials,
                       "success_by_target": by_target.iter().find(|b| b.0 == *name).map(|b| &b.1)}),
            );
        }
        merge_summary(path, "exp1", serde_json::Value::Object(v))?;
    }
    if !args.no_plots {
        plot(&out, &figures, trials)?;
    }
    Ok(())
}

fn print_table(lab: &Lab, figures: &[(&str, SuccessFigures)], trials: usize, seed: u64) {
    println!(
        "\nExperiment 1: {} goals, {trials} trials per modality, seed {seed}; success = committed to the target within {EXP1_MAX_CUES} cues",
        lab.scene.len()
    );
    println!(
        "{:<19} {:>8} {:>8}   {:>4} {:>4} {:>4} {:>4} {:>4}   {:>9}",
        "modality", "success", "paper", "1", "2", "3", "4", "5", "mean cues"
    );
    for (name, f) in figures {
        let h = &f.interactions_histogram;
        println!(
            "{:<19} {:>8} {:>8}   {:>4} {:>4} {:>4} {:>4} {:>4}   {:>9}",
            name,
            pct(f.success_rate),
            opt_pct(paper::exp1_success(name)),
            h[0],
            h[1],
            h[2],
            h[3],
            h[4],
            opt2(f.mean_interactions)
        );
    }
    let rate = |n: &str| {
        figures
            .iter()
            .find(|(m, _)| *m == n)
            .map(|(_, f)| f.success_rate)
    };
    let (p, v, c) = (rate("push"), rate("voice"), rate("combined"));
    if let (Some(p), Some(v), Some(c)) = (p, v, c) {
        let beats = c > p && c > v;
        println!(
            "paper: combined beats either modality alone — here: {}",
            if beats { "holds" } else { "does not hold" }
        );
    }
    if let (Some(pp), Some(c)) = (rate("push+point"), c) {
        println!(
            "not in the paper: push+point {} beside push+voice (combined) {}",
            pct(pp),
            pct(c)
        );
    }
    if let Some((_, f)) = figures.iter().find(|(m, _)| *m == "combined") {
        let peak = (0..f.interactions_histogram.len())
            .max_by_key(|&i| f.interactions_histogram[i])
            .map(|i| i + 1)
            .unwrap_or(0);
        println!("paper: combined successes peak at 2 interactions — here: peak at {peak}");
    }
}

fn plot(out: &std::path::Path, figures: &[(&str, SuccessFigures)], trials: usize) -> Result<()> {
    let names: Vec<String> = figures.iter().map(|(n, _)| n.to_string()).collect();
    let success = BarChart {
        title: format!("Experiment 1: success within {EXP1_MAX_CUES} cues ({trials} trials each)"),
        y_label: "success rate".into(),
        categories: names.clone(),
        series: vec![(
            "simulation".into(),
            figures.iter().map(|(_, f)| f.success_rate).collect(),
        )],
        paper: Some(names.iter().map(|n| paper::exp1_success(n)).collect()),
        y_max: 1.3,
        value_text: |v| format!("{:.0}%", 100.0 * v),
        tick_text: plots::ticks_percent,
    };
    plots::save(&success, &out.join("success_rate"), (760, 480))?;
    let max = figures
        .iter()
        .flat_map(|(_, f)| f.interactions_histogram.iter().copied())
        .max()
        .unwrap_or(1);
    let hist = BarChart {
        title: "Experiment 1: cues to the correct commitment (successes)".into(),
        y_label: "trials".into(),
        categories: (1..=EXP1_MAX_CUES).map(|i| i.to_string()).collect(),
        series: figures
            .iter()
            .map(|(n, f)| {
                (
                    n.to_string(),
                    f.interactions_histogram.iter().map(|&c| c as f64).collect(),
                )
            })
            .collect(),
        paper: None,
        y_max: max as f64 * 1.3 + 1.0,
        value_text: |v| format!("{v:.0}"),
        tick_text: plots::ticks_integer,
    };
    Ok(plots::save(
        &hist,
        &out.join("interactions_histogram"),
        (860, 480),
    )?)
}
