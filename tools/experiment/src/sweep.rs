//! The sensitivity study the paper does not have: one condition's success
//! rate and mean cues over two-parameter grids of the filter's parameters.

use crate::cli::SweepArgs;
use crate::conditions::{EXP1_MAX_CUES, EXP3_MAX_CUES};
use crate::lab::{ensure_dir, Lab};
use crate::metrics::success_figures;
use crate::output::{merge_summary, write_json};
use crate::paper::{opt2, pct};
use crate::plots::{self, HeatMap};
use crate::runner::run_all;
use anyhow::{bail, Context, Result};
use hint_intent::FilterConfig;
use serde::Serialize;

/// The grids swept when none is given: the two likelihood strengths, then the
/// hint's bearing tolerance against the particle count.
const DEFAULT_GRIDS: [&str; 2] = [
    "kappa_p=2.5,5,10,20,40;kappa_d=3,10,30,100,300",
    "sigma_d_deg=15,25,35,50,70;particles=250,500,1000,2000,4000",
];

#[derive(Debug, Clone)]
struct Axis {
    key: String,
    values: Vec<String>,
}

#[derive(Debug, Serialize)]
struct Cell {
    x: String,
    y: String,
    success_rate: f64,
    mean_interactions: Option<f64>,
    interactions_histogram: Vec<usize>,
}

#[derive(Debug, Serialize)]
struct GridResult {
    condition: &'static str,
    seed: u64,
    trials_per_cell: usize,
    x_key: String,
    y_key: String,
    cells: Vec<Cell>,
}

fn parse_axis(text: &str) -> Result<Axis> {
    let (key, values) = text
        .split_once('=')
        .with_context(|| format!("`{text}` is not KEY=V1,V2,..."))?;
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if values.is_empty() || values.iter().any(|v| v.is_empty()) {
        bail!("`{text}`: give at least one value, comma-separated");
    }
    Ok(Axis {
        key: key.trim().to_string(),
        values,
    })
}

fn parse_grid(text: &str) -> Result<(Axis, Axis)> {
    let (x, y) = text
        .split_once(';')
        .with_context(|| format!("grid `{text}`: expected X_KEY=..;Y_KEY=.."))?;
    Ok((parse_axis(x)?, parse_axis(y)?))
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let common = &args.common;
    let seed = common.seed.unwrap_or(2);
    let trials = common.trials.unwrap_or(100);
    let cond = args.condition;
    let max_cues = match cond.label() {
        l if l.starts_with("exp3") => EXP3_MAX_CUES,
        _ => EXP1_MAX_CUES,
    };
    let base = Lab::from_flags(common, cond.builtin_scene())?;
    let out = common.out.join("sweep");
    ensure_dir(&out)?;
    let grids: Vec<String> = if args.grid.is_empty() {
        DEFAULT_GRIDS.iter().map(|s| s.to_string()).collect()
    } else {
        args.grid.clone()
    };
    let mut results = Vec::new();
    for grid in &grids {
        let (x, y) = parse_grid(grid)?;
        let mut setups = Vec::new();
        for yv in &y.values {
            for xv in &x.values {
                let mut lab = base.clone();
                lab.filter
                    .set(&x.key, xv)
                    .with_context(|| format!("{}={xv}", x.key))?;
                lab.filter
                    .set(&y.key, yv)
                    .with_context(|| format!("{}={yv}", y.key))?;
                lab.filter
                    .validate()
                    .with_context(|| format!("cell {}={xv}, {}={yv}", x.key, y.key))?;
                setups.extend(cond.setups(&lab, trials, seed)?);
            }
        }
        let label = format!("{} x {}", x.key, y.key);
        let records = run_all(&setups, common.jobs, &label)?;
        let mut cells = Vec::new();
        for (c, chunk) in records.chunks(trials).enumerate() {
            let f = success_figures(chunk, max_cues);
            cells.push(Cell {
                x: x.values[c % x.values.len()].clone(),
                y: y.values[c / x.values.len()].clone(),
                success_rate: f.success_rate,
                mean_interactions: f.mean_interactions,
                interactions_histogram: f.interactions_histogram,
            });
        }
        print_grid(cond.label(), &x, &y, &cells, trials, seed);
        let result = GridResult {
            condition: cond.label(),
            seed,
            trials_per_cell: trials,
            x_key: x.key.clone(),
            y_key: y.key.clone(),
            cells,
        };
        if !common.no_plots {
            plot(&out, &x, &y, &result, &base.filter)?;
        }
        results.push(result);
    }
    write_json(&out.join("sweep.json"), &results)?;
    if let Some(path) = &common.summary_json {
        merge_summary(path, "sweep", serde_json::to_value(&results)?)?;
    }
    Ok(())
}

fn print_grid(cond: &str, x: &Axis, y: &Axis, cells: &[Cell], trials: usize, seed: u64) {
    println!(
        "\nSweep of {cond}: success within the cue limit / mean cues, {trials} trials per cell, seed {seed}"
    );
    print!("{:>16}", format!("{} \\ {}", y.key, x.key));
    for xv in &x.values {
        print!(" {xv:>12}");
    }
    println!();
    for (iy, yv) in y.values.iter().enumerate() {
        print!("{yv:>16}");
        for ix in 0..x.values.len() {
            let c = &cells[iy * x.values.len() + ix];
            print!(
                " {:>12}",
                format!("{} / {}", pct(c.success_rate), opt2(c.mean_interactions))
            );
        }
        println!();
    }
}

/// The index of the current value of `key` among `values`, if it is one of them.
fn default_index(filter: &FilterConfig, key: &str, values: &[String]) -> Option<usize> {
    let current = serde_json::to_value(filter).ok()?.get(key)?.as_f64()?;
    values
        .iter()
        .position(|v| v.parse::<f64>().is_ok_and(|v| (v - current).abs() < 1e-9))
}

fn plot(
    out: &std::path::Path,
    x: &Axis,
    y: &Axis,
    r: &GridResult,
    filter: &FilterConfig,
) -> Result<()> {
    let nx = x.values.len();
    let rows = |f: &dyn Fn(&Cell) -> String| -> Vec<Vec<String>> {
        r.cells
            .chunks(nx)
            .map(|row| row.iter().map(f).collect())
            .collect()
    };
    let map = HeatMap {
        title: format!(
            "{}: success rate / mean cues ({} trials per cell, seed {})",
            r.condition, r.trials_per_cell, r.seed
        ),
        x_name: x.key.clone(),
        y_name: y.key.clone(),
        x_values: x.values.clone(),
        y_values: y.values.clone(),
        value: r
            .cells
            .chunks(nx)
            .map(|row| row.iter().map(|c| c.success_rate).collect())
            .collect(),
        annotation: rows(&|c| format!("{}\n{}", pct(c.success_rate), opt2(c.mean_interactions))),
        highlight: default_index(filter, &x.key, &x.values)
            .zip(default_index(filter, &y.key, &y.values)),
    };
    Ok(plots::save(
        &map,
        &out.join(format!("{}_{}", x.key, y.key)),
        (820, 640),
    )?)
}
