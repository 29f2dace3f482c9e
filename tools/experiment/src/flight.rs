//! Uncertainty-aware flight, measured (not in the paper): Experiment 1's
//! conditions and Experiment 2 with the robot flying on until it reaches the
//! target, once at full speed and once with the speed scaled by the
//! committed goal's posterior (`autopilot.speed_by_posterior`). Per
//! condition and setting: success (as each experiment defines it), reached,
//! time to the target, path length to it, trials touching an obstacle.

use crate::cli::Common;
use crate::conditions::{ConditionName, EXP1_MAX_CUES};
use crate::lab::{Lab, EXP1_SCENE, EXP2_SCENE};
use crate::metrics::{mean, median, ratio, wilson_95};
use crate::output::merge_summary;
use crate::paper::pct;
use crate::runner::run_all;
use anyhow::Result;
use hint_sim::{TrialRecord, TrialSetup};
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct FlightFigures {
    pub condition: &'static str,
    pub speed_by_posterior: bool,
    pub trials: usize,
    /// Experiment 1: committed to the target within 5 cues; Experiment 2:
    /// that, and reached it without touching the obstacle.
    pub success_rate: f64,
    pub success_95: (f64, f64),
    pub reached_rate: f64,
    /// Of the trials that reached the target, s from the trial's start.
    pub time_to_target_mean_s: Option<f64>,
    pub time_to_target_median_s: Option<f64>,
    /// Of the trials that reached it: the flown path up to the arrival, m.
    pub path_length_mean_m: Option<f64>,
    pub collision_rate: f64,
}

/// The flown path's length up to the arrival (the whole trajectory if none).
fn path_to_target(r: &TrialRecord) -> f64 {
    let until = r.reached_target_at.unwrap_or(f64::INFINITY);
    let mut length = 0.0;
    let mut last: Option<[f64; 2]> = None;
    for &[_, x, y] in r.trajectory.iter().filter(|p| p[0] <= until + 1e-9) {
        if let Some([lx, ly]) = last {
            length += ((x - lx).powi(2) + (y - ly).powi(2)).sqrt();
        }
        last = Some([x, y]);
    }
    length
}

pub fn figures(
    condition: &'static str,
    speed_by_posterior: bool,
    records: &[TrialRecord],
    exp2: bool,
) -> FlightFigures {
    let n = records.len();
    let success = |r: &&TrialRecord| {
        if exp2 {
            r.reached_cleanly()
        } else {
            r.cues_to_success.is_some_and(|c| c <= EXP1_MAX_CUES)
        }
    };
    let wins = records.iter().filter(success).count();
    let reached: Vec<&TrialRecord> = records
        .iter()
        .filter(|r| r.reached_target_at.is_some())
        .collect();
    let times: Vec<f64> = reached.iter().filter_map(|r| r.reached_target_at).collect();
    FlightFigures {
        condition,
        speed_by_posterior,
        trials: n,
        success_rate: ratio(wins, n),
        success_95: wilson_95(wins, n),
        reached_rate: ratio(reached.len(), n),
        time_to_target_mean_s: mean(times.iter().copied()),
        time_to_target_median_s: median(times),
        path_length_mean_m: mean(reached.iter().map(|r| path_to_target(r))),
        collision_rate: ratio(
            records.iter().filter(|r| !r.collisions.is_empty()).count(),
            n,
        ),
    }
}

/// Every trial flies on to the target and records its path (10 Hz).
fn flown(mut setups: Vec<TrialSetup>, speed_by_posterior: bool) -> Vec<TrialSetup> {
    for s in &mut setups {
        s.fly_to_arrival = true;
        s.trajectory_every = 12;
        s.sim.autopilot.speed_by_posterior = speed_by_posterior;
    }
    setups
}

pub fn run(args: &Common) -> Result<()> {
    let seed = args.seed.unwrap_or(1);
    let trials = args.trials.unwrap_or(100);
    let exp1 = Lab::from_flags(args, EXP1_SCENE)?;
    let exp2 = Lab::from_flags(args, EXP2_SCENE)?;
    let conditions: [(&'static str, ConditionName, &Lab); 5] = [
        ("exp1 push", ConditionName::Exp1Push, &exp1),
        ("exp1 voice", ConditionName::Exp1Voice, &exp1),
        ("exp1 combined", ConditionName::Exp1Combined, &exp1),
        (
            "exp1 combined+questions",
            ConditionName::Exp1CombinedQuestions,
            &exp1,
        ),
        ("exp2", ConditionName::Exp2, &exp2),
    ];
    let mut all = Vec::new();
    for (name, cond, lab) in conditions {
        for on in [false, true] {
            let setups = flown(cond.setups(lab, trials, seed)?, on);
            let label = if on { "scaled speed" } else { "full speed" };
            let records = run_all(&setups, args.jobs, &format!("{name}, {label}"))?;
            all.push(figures(name, on, &records, cond == ConditionName::Exp2));
        }
    }
    print_table(&all, trials, seed);
    if let Some(path) = &args.summary_json {
        merge_summary(path, "flight", serde_json::to_value(&all)?)?;
    }
    Ok(())
}

fn print_table(all: &[FlightFigures], trials: usize, seed: u64) {
    println!(
        "\nUncertainty-aware flight: {trials} trials per condition and setting, seed {seed}; \
         every trial flies on to the target (speed off = full, on = scaled by the committed goal's posterior)"
    );
    println!(
        "{:<24} {:>5} {:>14} {:>8} {:>16} {:>10} {:>10}",
        "condition", "speed", "success (95%)", "reached", "time mean/median", "path (m)", "contact"
    );
    let s = |x: Option<f64>| x.map_or("—".to_string(), |v| format!("{v:.1}"));
    for f in all {
        println!(
            "{:<24} {:>5} {:>5} ({:.0}–{:.0}) {:>8} {:>16} {:>10} {:>10}",
            f.condition,
            if f.speed_by_posterior { "on" } else { "off" },
            pct(f.success_rate),
            100.0 * f.success_95.0,
            100.0 * f.success_95.1,
            pct(f.reached_rate),
            format!(
                "{} / {} s",
                s(f.time_to_target_mean_s),
                s(f.time_to_target_median_s)
            ),
            f.path_length_mean_m
                .map_or("—".to_string(), |v| format!("{v:.2}")),
            pct(f.collision_rate),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_is_measured_up_to_the_arrival_only() {
        let mut r = minimal_record();
        r.trajectory = vec![
            [0.0, 0.0, 0.0],
            [1.0, 3.0, 0.0],
            [2.0, 3.0, 4.0],
            [3.0, 0.0, 4.0],
        ];
        r.reached_target_at = Some(2.0);
        assert!((path_to_target(&r) - 7.0).abs() < 1e-12);
        r.reached_target_at = None;
        assert!((path_to_target(&r) - 10.0).abs() < 1e-12);
    }

    /// A trial of a tenth of a second: a record to edit.
    fn minimal_record() -> TrialRecord {
        let filter = hint_intent::FilterConfig {
            particles: 100,
            ..hint_intent::FilterConfig::default()
        };
        let scene = hint_runtime::parse_toml(EXP1_SCENE).unwrap();
        let lab = Lab::new(scene, filter, hint_sim::SimConfig::default()).unwrap();
        let mut setup = ConditionName::Exp1Push
            .setups(&lab, 1, 1)
            .unwrap()
            .remove(0);
        setup.time_limit_s = 0.1;
        hint_sim::run_trial(&setup).unwrap()
    }
}
