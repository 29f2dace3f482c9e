//! `hint-filter-bench`: one push increment (12 samples: 120 Hz mocap, 10 Hz
//! filter steps) and one directional step, at several particle counts, timed
//! in Rust and in the NumPy baseline (`numpy_baseline.py`) in the same run.
//!
//! Both sides are timed by the CPU time of their own thread, not the wall
//! clock, so other work on the machine (a build, a second benchmark) does
//! not count against either; the median of many repeats is reported.

mod alloc_count;
mod cpu_clock;

use anyhow::{bail, Context, Result};
use clap::Parser;
use hint_intent::{
    DirectionalHint, FilterConfig, Goal, HintSource, IntentFilter, PushIncrement, Scene,
};
use nalgebra::Vector2;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};

#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Particle counts to time.
    #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 10_000, 100_000])]
    particles: Vec<usize>,
    /// Goals in the scene (on a circle of radius 3 m).
    #[arg(long, default_value_t = 8)]
    goals: usize,
    /// Timed repetitions per measurement (the median is reported).
    #[arg(long, default_value_t = 200)]
    repeats: usize,
    /// Python with NumPy for the baseline (default: HINT's venv, which
    /// `tools/setup.sh --bench` fills; tools/venv.sh); `--no-numpy` skips it.
    #[arg(long, default_value_t = venv_python())]
    python: String,
    #[arg(long)]
    no_numpy: bool,
    /// Print the table as JSON lines instead of Markdown.
    #[arg(long)]
    json: bool,
}

const SAMPLES: usize = 12;

/// tools/venv.sh's rule: $HINT_VENV, else ${XDG_CACHE_HOME:-$HOME/.cache}/hint/venv.
fn venv_python() -> String {
    let var = |name| std::env::var(name).ok().filter(|v| !v.is_empty());
    let venv = var("HINT_VENV").unwrap_or_else(|| {
        let cache = var("XDG_CACHE_HOME")
            .unwrap_or_else(|| format!("{}/.cache", var("HOME").unwrap_or_else(|| "/root".into())));
        format!("{cache}/hint/venv")
    });
    format!("{venv}/bin/python3")
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Timing {
    n: usize,
    push_s: f64,
    /// The first increment of the first push: shapes still frozen (ς = 1).
    first_push_s: f64,
    direction_s: f64,
    allocations_per_step: f64,
}

fn scene(k: usize) -> Result<Scene> {
    let goals = (0..k)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / k as f64;
            Goal {
                name: format!("g{i}"),
                position: Vector2::new(3.0 * a.cos(), 3.0 * a.sin()),
            }
        })
        .collect();
    Ok(Scene::uniform(goals)?)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_rust(n: usize, k: usize, repeats: usize) -> Result<Timing> {
    let params = FilterConfig {
        particles: n,
        ..FilterConfig::default()
    }
    .validate()?;
    let mut filter = IntentFilter::new(scene(k)?, params, 7)?;
    let xs: Vec<_> = (0..SAMPLES)
        .map(|t| Vector2::new(0.3, -0.1) * (t as f64 / 120.0))
        .collect();
    let vs = vec![Vector2::new(0.3, -0.1); SAMPLES];
    let inc = PushIncrement {
        positions: &xs,
        velocities: &vs,
        last: false,
    };
    let hint = DirectionalHint {
        direction: Vector2::new(0.0, 1.0),
        position: Vector2::zeros(),
        heading: 0.0,
        source: HintSource::Voice,
    };
    // Before the first push ς = 1: shapes are frozen, no process model.
    let mut frozen = filter.clone();
    let mut push_frozen = Vec::with_capacity(repeats);
    for _ in 0..repeats.min(50) {
        let t = cpu_clock::ThreadTime::now();
        frozen.push(&inc)?;
        push_frozen.push(t.elapsed_s());
        frozen = filter.clone();
    }
    // One push first, so ς < 1 and the process model runs in every timed step.
    filter.push(&inc)?;
    if filter.varsigma() >= 1.0 {
        bail!("ς stayed 1: the process model would be skipped");
    }
    let mut push = Vec::with_capacity(repeats);
    let mut dir = Vec::with_capacity(repeats);
    // Pushes of a real window's length (50 increments of 12 samples at 10 Hz
    // from 120 Hz mocap): ς is taken over every sample of the push so far,
    // so an endless push would time a longer push than the lab ever sends.
    let last_inc = PushIncrement { last: true, ..inc };
    let mut allocations = 0;
    for i in 0..repeats {
        let a = alloc_count::allocations();
        let t = cpu_clock::ThreadTime::now();
        // The warm-up push above was the first increment of this push.
        filter.push(if (i + 2) % 50 == 0 { &last_inc } else { &inc })?;
        push.push(t.elapsed_s());
        let b = alloc_count::allocations();
        let t = cpu_clock::ThreadTime::now();
        filter.direction(&hint)?;
        dir.push(t.elapsed_s());
        allocations += (b - a) + (alloc_count::allocations() - b);
    }
    Ok(Timing {
        n,
        push_s: median(push),
        first_push_s: median(push_frozen),
        direction_s: median(dir),
        allocations_per_step: allocations as f64 / (2 * repeats) as f64,
    })
}

fn numpy_timings(args: &Args) -> Result<Vec<serde_json::Value>> {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("numpy_baseline.py");
    let mut child = Command::new(&args.python)
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {} {}", args.python, script.display()))?;
    let mut stdin = child.stdin.take().context("python stdin")?;
    let mut lines = BufReader::new(child.stdout.take().context("python stdout")?).lines();
    let mut out = Vec::new();
    for &n in &args.particles {
        // NumPy is ~100x slower per step: fewer repeats keep the run short.
        let repeats = (args.repeats / 10).max(5);
        writeln!(stdin, "{n} {} {SAMPLES} {repeats}", args.goals)?;
        stdin.flush()?;
        let line = lines
            .next()
            .context("the NumPy baseline exited (is numpy installed? run tools/setup.sh)")??;
        out.push(serde_json::from_str(&line)?);
    }
    drop(stdin);
    child.wait()?;
    Ok(out)
}

fn main() -> Result<()> {
    let args = Args::parse();
    let rust: Vec<Timing> = args
        .particles
        .iter()
        .map(|&n| time_rust(n, args.goals, args.repeats))
        .collect::<Result<_>>()?;
    let numpy = if args.no_numpy {
        vec![]
    } else {
        numpy_timings(&args)?
    };
    let us = |s: f64| s * 1e6;
    if !args.json {
        println!("| N | Rust first push (µs) | Rust push (µs) | NumPy push (µs) | push ratio | Rust dir (µs) | NumPy dir (µs) | dir ratio | Rust allocs/step |");
        println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    }
    for (i, r) in rust.iter().enumerate() {
        let np = numpy.get(i);
        let np_push = np.and_then(|v| v["push_s"].as_f64());
        let np_dir = np.and_then(|v| v["direction_s"].as_f64());
        if args.json {
            println!(
                "{}",
                serde_json::json!({"rust": r, "numpy": np, "push_ratio": np_push.map(|p| p / r.push_s), "direction_ratio": np_dir.map(|d| d / r.direction_s)})
            );
            continue;
        }
        let cell = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.1}", us(v)));
        let ratio = |v: Option<f64>, rust: f64| {
            v.map_or("–".to_string(), |v| format!("{:.0}×", v / rust))
        };
        println!(
            "| {} | {:.1} | {:.1} | {} | {} | {:.1} | {} | {} | {} |",
            r.n,
            us(r.first_push_s),
            us(r.push_s),
            cell(np_push),
            ratio(np_push, r.push_s),
            us(r.direction_s),
            cell(np_dir),
            ratio(np_dir, r.direction_s),
            r.allocations_per_step
        );
    }
    Ok(())
}
