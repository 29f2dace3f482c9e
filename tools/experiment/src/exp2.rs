//! Experiment 2: an obstacle blocks the straight line to the target. The
//! participant pushes toward a neighbouring goal, then says "go right/left".
//! Success: the filter commits to the target and the executed trajectory
//! reaches it without touching the obstacle.

use crate::cli::Common;
use crate::conditions::ConditionName;
use crate::lab::{ensure_dir, Lab, EXP2_SCENE};
use crate::metrics::{inferred_lds, mean, median, ratio, InferredLds};
use crate::output::{merge_summary, write_json, write_trials};
use crate::paper::{opt2, pct};
use crate::plots::{self, BarChart, SceneFigure};
use crate::runner::run_all;
use anyhow::Result;
use hint_sim::{CueKind, TrialRecord};
use serde::Serialize;

#[derive(Debug, Serialize)]
struct Exp2Figures {
    trials: usize,
    /// Committed to the target, reached it, never touched the obstacle.
    success_rate: f64,
    /// Committed to the target within 5 cues (whatever the path did).
    commit_rate: f64,
    /// Any contact with the obstacle.
    collision_rate: f64,
    /// Reached the target (with or without contact).
    reached_rate: f64,
    mean_cues_to_commit: Option<f64>,
    lds_turning_deg_mean: Option<f64>,
    lds_turning_deg_median: Option<f64>,
    lds_curvature_per_m_mean: Option<f64>,
    /// Share of inferred LDS curves that clear the obstacle from where they took over.
    lds_clears_obstacle_rate: f64,
}

pub fn run(args: &Common) -> Result<()> {
    let seed = args.seed.unwrap_or(1);
    let trials = args.trials.unwrap_or(100);
    let lab = Lab::from_flags(args, EXP2_SCENE)?;
    let target = lab.goal_index("target")?;
    let out = args.out.join("exp2");
    ensure_dir(&out)?;
    let cond = ConditionName::Exp2;
    let records = run_all(&cond.setups(&lab, trials, seed)?, args.jobs, cond.label())?;
    let goal = lab.scene.position(target);
    let lds: Vec<InferredLds> = records
        .iter()
        .enumerate()
        .filter_map(|(i, r)| inferred_lds(i, r, goal, &lab.obstacles))
        .collect();
    let n = records.len();
    let count = |f: &dyn Fn(&TrialRecord) -> bool| records.iter().filter(|r| f(r)).count();
    let figures = Exp2Figures {
        trials: n,
        success_rate: ratio(count(&|r| r.reached_cleanly()), n),
        commit_rate: ratio(count(&|r| r.success), n),
        collision_rate: ratio(count(&|r| !r.collisions.is_empty()), n),
        reached_rate: ratio(count(&|r| r.reached_target_at.is_some()), n),
        mean_cues_to_commit: mean(
            records
                .iter()
                .filter_map(|r| r.cues_to_success.map(f64::from)),
        ),
        lds_turning_deg_mean: mean(lds.iter().map(|l| l.turning_deg)),
        lds_turning_deg_median: median(lds.iter().map(|l| l.turning_deg).collect()),
        lds_curvature_per_m_mean: mean(lds.iter().map(|l| l.curvature_per_m)),
        lds_clears_obstacle_rate: ratio(
            lds.iter().filter(|l| l.clearance_m > 0.0).count(),
            lds.len(),
        ),
    };
    let all = [(cond.label(), records)];
    write_trials(&out.join("trials.json"), &all)?;
    let records = &all[0].1;
    write_json(&out.join("inferred_lds.json"), &lds)?;
    print_table(&figures, &records, seed);

    if let Some(path) = &args.summary_json {
        merge_summary(path, "exp2", serde_json::to_value(&figures)?)?;
    }
    if !args.no_plots {
        plot(&out, &lab, target, &records)?;
    }
    Ok(())
}

fn print_table(f: &Exp2Figures, records: &[TrialRecord], seed: u64) {
    println!(
        "\nExperiment 2: obstacle between start and target, {} trials, seed {seed}, combined cues (push to a neighbour, then left/right)",
        f.trials
    );
    println!("{:<46} {:>10} {:>8}", "figure", "ours", "paper");
    let rows: [(&str, String); 8] = [
        ("committed to the target within 5 cues", pct(f.commit_rate)),
        (
            "... and reached it without touching (success)",
            pct(f.success_rate),
        ),
        ("touched the obstacle", pct(f.collision_rate)),
        ("reached the target", pct(f.reached_rate)),
        ("mean cues to commit", opt2(f.mean_cues_to_commit)),
        (
            "inferred LDS turning, mean (deg)",
            opt2(f.lds_turning_deg_mean),
        ),
        (
            "inferred LDS curvature, mean (1/m)",
            opt2(f.lds_curvature_per_m_mean),
        ),
        (
            "inferred LDS curve clears the obstacle",
            pct(f.lds_clears_obstacle_rate),
        ),
    ];
    for (name, ours) in rows {
        println!("{name:<46} {ours:>10} {:>8}", "—");
    }
    let first_push_commits: usize = records
        .iter()
        .filter(|r| r.cues.first().and_then(|c| c.committed_goal) == Some(r.target))
        .count();
    println!(
        "the waypoint push alone committed to the target in {first_push_commits} of {} trials (paper: the push picks the neighbour, the word redirects)",
        records.len()
    );
}

fn plot(out: &std::path::Path, lab: &Lab, target: usize, records: &[TrialRecord]) -> Result<()> {
    // Show the first clean success that took a push and a word, as the paper's figure does.
    let shown = records
        .iter()
        .position(|r| r.reached_cleanly() && r.cues_to_success == Some(2))
        .or_else(|| records.iter().position(|r| r.success))
        .unwrap_or(0);
    let r = &records[shown];
    let goal_names: Vec<String> = lab.scene.goals.iter().map(|g| g.name.clone()).collect();
    let cue_label = |k: usize, c: &CueKind| match c {
        CueKind::Push { .. } => format!("{}: push", k + 1),
        CueKind::Say { decoded, .. } => format!(
            "{}: \"{}\"",
            k + 1,
            serde_json::to_value(decoded)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        ),
        CueKind::Answer { heard, .. } => format!(
            "{}: \"{}\"",
            k + 1,
            goal_names.get(*heard).map(String::as_str).unwrap_or("?")
        ),
        CueKind::Point { .. } => format!("{}: point", k + 1),
    };
    let posterior = BarChart {
        title: "goal posterior after each cue".into(),
        y_label: "P(goal)".into(),
        categories: goal_names.clone(),
        series: r
            .cues
            .iter()
            .enumerate()
            .filter(|(_, c)| !c.posterior.is_empty())
            .map(|(k, c)| (cue_label(k, &c.cue), c.posterior.clone()))
            .collect(),
        paper: None,
        y_max: 1.3,
        value_text: |v| format!("{v:.2}"),
        tick_text: plots::ticks_probability,
    };
    let field = r
        .cues
        .iter()
        .rev()
        .find_map(|c| Some((c.committed_shape?.shape(), c.committed_goal?)))
        .map(|(s, g)| {
            let (a, p) = (s.matrix(), lab.scene.position(g));
            ([a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]], [p.x, p.y])
        });
    let path = |t: &TrialRecord| {
        t.trajectory
            .iter()
            .map(|p| [p[1], p[2]])
            .collect::<Vec<_>>()
    };
    let fig = SceneFigure {
        title: format!("Experiment 2, trial {shown}: push, then a word"),
        goals: lab
            .scene
            .goals
            .iter()
            .map(|g| (g.name.clone(), [g.position.x, g.position.y]))
            .collect(),
        highlight: Some(target),
        obstacles: lab
            .obstacles
            .iter()
            .map(|o| ([o.center.x, o.center.y], o.radius))
            .collect(),
        start: [lab.start_position.x, lab.start_position.y],
        field,
        trajectory: path(r),
        blimp: None,
        others: records
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != shown)
            .map(|(_, t)| path(t))
            .collect(),
        cue_marks: r
            .cues
            .iter()
            .enumerate()
            .filter_map(|(k, c)| {
                c.pose_at_commit
                    .map(|p| (cue_label(k, &c.cue), [p[0], p[1]]))
            })
            .collect(),
        bounds: (-1.0, 5.5, -3.2, 3.2),
        posterior,
    };
    Ok(plots::save(&fig, &out.join("scene"), (1300, 800))?)
}
