//! Long sessions: many targets in a row from one belief, as a lab uses the
//! robot, with and without a new task (belief back to the scene prior) after
//! each arrival, and with the shapes kept or redrawn at a new task. The
//! paper's trials each start from the prior, so this has no paper figure.

use crate::cli::SessionArgs;
use crate::conditions::{target_for, trial_seed, EXP1_MAX_CUES};
use crate::lab::{ensure_dir, Lab, EXP1_SCENE};
use crate::metrics::{ratio, wilson_95};
use crate::output::{merge_summary, write_json};
use crate::plots::{self, BarChart};
use crate::runner::pool;
use anyhow::{Context, Result};
use hint_intent::TaskShapes;
use hint_sim::{run_session, SessionSetup, SessionTask};
use rayon::prelude::*;
use serde::Serialize;

/// The three ways a session can treat its belief between tasks.
const CONDITIONS: [(&str, Option<TaskShapes>); 3] = [
    ("one belief", None),
    ("new task, shapes kept", Some(TaskShapes::Kept)),
    ("new task, shapes redrawn", Some(TaskShapes::Redrawn)),
];

/// One condition's figures over all its sessions' tasks.
#[derive(Debug, Clone, Serialize)]
pub struct SessionFigures {
    pub condition: &'static str,
    pub tasks: usize,
    /// Committed to the target within the cue limit (Experiment 1's success).
    pub success_rate: f64,
    pub success_95: (f64, f64),
    /// The same for the first and the second half of each session: does the
    /// session get worse as it goes on?
    pub success_first_half: f64,
    pub success_second_half: f64,
    /// Flew all the way to the target.
    pub reached_rate: f64,
    /// Mean cues of the successful tasks.
    pub mean_cues: Option<f64>,
    /// Mean time from a task's start to reaching its target, s.
    pub mean_time_to_target_s: Option<f64>,
    /// Tasks that began from the prior.
    pub new_tasks: usize,
}

pub fn run(args: &SessionArgs) -> Result<()> {
    let common = &args.common;
    let seed = common.seed.unwrap_or(1);
    let sessions = common.trials.unwrap_or(20);
    let lab = Lab::from_flags(common, EXP1_SCENE)?;
    let out = common.out.join("session");
    ensure_dir(&out)?;
    let pool = pool(common.jobs)?;

    let mut figures = Vec::new();
    let mut all = Vec::new();
    for (name, new_task) in CONDITIONS {
        let setups = (0..sessions)
            .map(|i| {
                let target = target_for(seed, i, lab.scene.len());
                let mut task = lab.trial(
                    args.strategy.into(),
                    target,
                    None,
                    EXP1_MAX_CUES,
                    trial_seed(seed, i),
                )?;
                // A task ends where the blimp stops: the next starts there.
                task.fly_to_arrival = true;
                Ok(SessionSetup {
                    task,
                    tasks: args.tasks,
                    new_task,
                    arrival_radius_m: args.arrival_radius_m,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let runs: Vec<Vec<SessionTask>> = pool
            .install(|| setups.par_iter().map(run_session).collect::<Result<_, _>>())
            .with_context(|| format!("running the sessions of `{name}`"))?;
        figures.push(figures_of(name, &runs));
        all.push((name, runs));
    }
    print_table(&figures, sessions, args);
    write_json(&out.join("sessions.json"), &all)?;
    if let Some(path) = &common.summary_json {
        merge_summary(path, "session", serde_json::to_value(&figures)?)?;
    }
    if !common.no_plots {
        plot(&out, &figures, sessions, args.tasks)?;
    }
    Ok(())
}

fn figures_of(condition: &'static str, runs: &[Vec<SessionTask>]) -> SessionFigures {
    let tasks: Vec<&SessionTask> = runs.iter().flatten().collect();
    let success = |ts: &[&SessionTask]| ts.iter().filter(|t| t.record.success).count();
    let half = |first: bool| -> Vec<&SessionTask> {
        runs.iter()
            .flat_map(|r| {
                let mid = r.len() / 2;
                let part = if first { &r[..mid] } else { &r[mid..] };
                part.iter()
            })
            .collect()
    };
    let (first, second) = (half(true), half(false));
    let successes = success(&tasks);
    let cues: Vec<f64> = tasks
        .iter()
        .filter_map(|t| t.record.cues_to_success.map(f64::from))
        .collect();
    let times: Vec<f64> = tasks
        .iter()
        .filter_map(|t| t.record.reached_target_at)
        .collect();
    let mean = |xs: &[f64]| (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64);
    SessionFigures {
        condition,
        tasks: tasks.len(),
        success_rate: ratio(successes, tasks.len()),
        success_95: wilson_95(successes, tasks.len()),
        success_first_half: ratio(success(&first), first.len()),
        success_second_half: ratio(success(&second), second.len()),
        reached_rate: ratio(
            tasks
                .iter()
                .filter(|t| t.record.reached_target_at.is_some())
                .count(),
            tasks.len(),
        ),
        mean_cues: mean(&cues),
        mean_time_to_target_s: mean(&times),
        new_tasks: tasks.iter().filter(|t| t.after_new_task).count(),
    }
}

fn print_table(figures: &[SessionFigures], sessions: usize, args: &SessionArgs) {
    let seed = args.common.seed.unwrap_or(1);
    println!(
        "\nLong sessions: {sessions} sessions of {} targets in a row ({:?}), seed {seed}; \
         success = committed to the target within {EXP1_MAX_CUES} cues",
        args.tasks, args.strategy
    );
    println!(
        "{:<26} {:>8} {:>15} {:>7} {:>7} {:>8} {:>6} {:>9} {:>9}",
        "belief between tasks",
        "success",
        "95%",
        "1st ½",
        "2nd ½",
        "reached",
        "cues",
        "to target",
        "new tasks"
    );
    for f in figures {
        let pct = |x: f64| format!("{:.0}%", 100.0 * x);
        println!(
            "{:<26} {:>8} {:>15} {:>7} {:>7} {:>8} {:>6} {:>9} {:>9}",
            f.condition,
            pct(f.success_rate),
            format!("{}–{}", pct(f.success_95.0), pct(f.success_95.1)),
            pct(f.success_first_half),
            pct(f.success_second_half),
            pct(f.reached_rate),
            f.mean_cues.map_or("—".into(), |c| format!("{c:.2}")),
            f.mean_time_to_target_s
                .map_or("—".into(), |s| format!("{s:.1} s")),
            f.new_tasks
        );
    }
}

fn plot(
    out: &std::path::Path,
    figures: &[SessionFigures],
    sessions: usize,
    tasks: usize,
) -> Result<()> {
    let chart = BarChart {
        title: format!("Long sessions: {sessions} × {tasks} targets in a row"),
        y_label: "success rate".into(),
        categories: vec!["whole session".into(), "1st half".into(), "2nd half".into()],
        series: figures
            .iter()
            .map(|f| {
                (
                    f.condition.to_string(),
                    vec![f.success_rate, f.success_first_half, f.success_second_half],
                )
            })
            .collect(),
        paper: None,
        y_max: 1.3,
        value_text: |v| format!("{:.0}%", 100.0 * v),
        tick_text: plots::ticks_percent,
    };
    Ok(plots::save(&chart, &out.join("success_rate"), (860, 480))?)
}
