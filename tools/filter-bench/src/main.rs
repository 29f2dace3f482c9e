//! `hint-filter-bench`: one push increment (12 samples: 120 Hz mocap, 10 Hz
//! filter steps) and one directional step, at several particle counts, timed
//! in Rust and in the NumPy baseline (`numpy_baseline.py`) in the same run.
//!
//! Both sides are timed by the CPU time of their own thread, not the wall
//! clock, so other work on the machine (a build, a second benchmark) does
//! not count against either; the median of many repeats is reported. Then
//! where the Rust step's time goes, phase by phase (the filter names each
//! phase as it ends, the bench reads the thread's clock there), and the
//! same step on one thread and on two (wall clock: the work of both
//! threads is what is being bought).

mod alloc_count;
mod cpu_clock;

use anyhow::{bail, Context, Result};
use clap::Parser;
use hint_intent::{
    DirectionalHint, FilterConfig, Goal, HintSource, IntentFilter, PushIncrement, Scene, StepPhase,
};
use nalgebra::Vector2;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Instant;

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
    /// Print the tables as JSON lines instead of Markdown.
    #[arg(long)]
    json: bool,
    /// Particle counts for the one-thread/two-thread comparison (empty: skip).
    #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 3_000, 10_000, 30_000, 100_000])]
    scaling: Vec<usize>,
    /// Threads of the scaled-out step.
    #[arg(long, default_value_t = 2)]
    threads: usize,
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

/// The phases a step names, in order (`StepPhase as usize` indexes these).
const PHASES: [(StepPhase, &str); 6] = [
    (StepPhase::ProcessModel, "process model"),
    (StepPhase::Matrices, "A rebuild"),
    (StepPhase::Likelihood, "likelihood"),
    (StepPhase::Weights, "weights/posterior"),
    (StepPhase::Resampling, "resampling+floor"),
    (StepPhase::Agreement, "ς"),
];

#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Timing {
    n: usize,
    push_s: f64,
    /// The first increment of the first push: shapes still frozen (ς = 1).
    first_push_s: f64,
    direction_s: f64,
    allocations_per_step: f64,
    /// Median CPU time of each phase (PHASES' order) of a mid-push step.
    push_phases_s: [f64; 6],
    /// The same for a directional step (no A rebuild, no ς).
    direction_phases_s: [f64; 6],
}

/// Per-phase times of one step, filled by the filter's phase marks: CPU
/// time of this thread, or the wall clock (for a step split over threads,
/// whose CPU time is spread over them).
struct PhaseClock {
    read: fn() -> f64,
    last: f64,
    spent: [f64; 6],
}

impl PhaseClock {
    fn start() -> Self {
        Self::with(|| cpu_clock::ThreadTime::now().seconds())
    }

    fn wall() -> Self {
        thread_local!(static EPOCH: Instant = Instant::now());
        Self::with(|| EPOCH.with(|e| e.elapsed().as_secs_f64()))
    }

    fn with(read: fn() -> f64) -> Self {
        Self {
            read,
            last: read(),
            spent: [0.0; 6],
        }
    }

    fn mark(&mut self, phase: StepPhase) {
        let now = (self.read)();
        self.spent[phase as usize] += now - self.last;
        self.last = now;
    }
}

/// Median of each phase over the steps.
fn phase_medians(steps: &[[f64; 6]]) -> [f64; 6] {
    std::array::from_fn(|p| median(steps.iter().map(|s| s[p]).collect()))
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

/// The bench's evidence: a straight push at 0.3 m/s, 12 samples per increment.
struct Workload {
    xs: Vec<Vector2<f64>>,
    vs: Vec<Vector2<f64>>,
    hint: DirectionalHint,
}

impl Workload {
    fn new() -> Self {
        Self {
            xs: (0..SAMPLES)
                .map(|t| Vector2::new(0.3, -0.1) * (t as f64 / 120.0))
                .collect(),
            vs: vec![Vector2::new(0.3, -0.1); SAMPLES],
            hint: DirectionalHint {
                direction: Vector2::new(0.0, 1.0),
                position: Vector2::zeros(),
                heading: 0.0,
                source: HintSource::Voice,
            },
        }
    }

    fn increment(&self, last: bool) -> PushIncrement<'_> {
        PushIncrement {
            positions: &self.xs,
            velocities: &self.vs,
            last,
        }
    }
}

fn filter(n: usize, k: usize) -> Result<IntentFilter> {
    let params = FilterConfig {
        particles: n,
        ..FilterConfig::default()
    }
    .validate()?;
    Ok(IntentFilter::new(scene(k)?, params, 7)?)
}

fn time_rust(n: usize, k: usize, repeats: usize) -> Result<Timing> {
    let mut filter = filter(n, k)?;
    let work = Workload::new();
    let inc = work.increment(false);
    let hint = work.hint;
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
    let (mut push_phases, mut dir_phases) = (Vec::new(), Vec::new());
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
    // The phases in a run of their own, so the marks' clock reads do not
    // count in the totals above.
    for i in 0..repeats {
        let mut clock = PhaseClock::start();
        let this = if (i + 2) % 50 == 0 { &last_inc } else { &inc };
        filter.push_phased(this, &mut |p| clock.mark(p))?;
        push_phases.push(clock.spent);
        let mut clock = PhaseClock::start();
        filter.direction_phased(&hint, &mut |p| clock.mark(p))?;
        dir_phases.push(clock.spent);
    }
    Ok(Timing {
        n,
        push_s: median(push),
        first_push_s: median(push_frozen),
        direction_s: median(dir),
        allocations_per_step: allocations as f64 / (2 * repeats) as f64,
        push_phases_s: phase_medians(&push_phases),
        direction_phases_s: phase_medians(&dir_phases),
    })
}

#[derive(Debug, Clone, Copy, serde::Serialize)]
struct Scaling {
    n: usize,
    threads: usize,
    /// Wall-clock medians on one thread and on `threads`.
    push_1_s: f64,
    push_n_s: f64,
    direction_1_s: f64,
    direction_n_s: f64,
    /// Wall-clock medians per phase (PHASES' order) on `threads`, a run of
    /// their own: what the split does not divide.
    push_phases_n_s: [f64; 6],
    direction_phases_n_s: [f64; 6],
}

/// The same mid-push and directional steps on one thread and on `threads`,
/// by the wall clock, the two interleaved so load on the machine hits both.
fn time_scaling(n: usize, k: usize, threads: usize, repeats: usize) -> Result<Scaling> {
    let work = Workload::new();
    let mut one = filter(n, k)?;
    one.push(&work.increment(false))?;
    let mut many = one.clone();
    many.set_threads(threads);
    // The steps run inside a pool of `threads`, so the stepping thread is
    // one of its workers and takes part (called from outside a pool, rayon
    // hands the loops to the pool and the caller waits).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("building the thread pool")?;
    let mut times = [vec![], vec![], vec![], vec![]];
    pool.install(|| -> Result<()> {
        for i in 0..repeats {
            let inc = work.increment((i + 2) % 50 == 0);
            for (f, slot) in [(&mut one, 0), (&mut many, 1)] {
                let t = Instant::now();
                f.push(&inc)?;
                times[slot].push(t.elapsed().as_secs_f64());
                let t = Instant::now();
                f.direction(&work.hint)?;
                times[slot + 2].push(t.elapsed().as_secs_f64());
            }
        }
        Ok(())
    })?;
    if one != many {
        bail!("{threads} threads changed the filter's result at N = {n}");
    }
    let (mut push_phases, mut dir_phases) = (Vec::new(), Vec::new());
    pool.install(|| -> Result<()> {
        for i in 0..repeats {
            let mut clock = PhaseClock::wall();
            many.push_phased(&work.increment((i + 2) % 50 == 0), &mut |p| clock.mark(p))?;
            push_phases.push(clock.spent);
            let mut clock = PhaseClock::wall();
            many.direction_phased(&work.hint, &mut |p| clock.mark(p))?;
            dir_phases.push(clock.spent);
        }
        Ok(())
    })?;
    let [p1, pn, d1, dn] = times.map(median);
    Ok(Scaling {
        n,
        threads,
        push_1_s: p1,
        push_n_s: pn,
        direction_1_s: d1,
        direction_n_s: dn,
        push_phases_n_s: phase_medians(&push_phases),
        direction_phases_n_s: phase_medians(&dir_phases),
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
    let scaling: Vec<Scaling> = args
        .scaling
        .iter()
        .map(|&n| time_scaling(n, args.goals, args.threads, args.repeats))
        .collect::<Result<_>>()?;
    if args.json {
        for (i, r) in rust.iter().enumerate() {
            let np = numpy.get(i);
            let ratio = |key: &str, rust: f64| np.and_then(|v| v[key].as_f64()).map(|v| v / rust);
            println!(
                "{}",
                serde_json::json!({
                    "rust": r,
                    "numpy": np,
                    "push_ratio": ratio("push_s", r.push_s),
                    "closed_push_ratio": ratio("closed_push_s", r.push_s),
                    "direction_ratio": ratio("direction_s", r.direction_s),
                    "closed_direction_ratio": ratio("closed_direction_s", r.direction_s),
                })
            );
        }
        for s in &scaling {
            println!("{}", serde_json::json!({ "scaling": s }));
        }
        return Ok(());
    }
    print_tables(&rust, &numpy, &scaling);
    Ok(())
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn print_tables(rust: &[Timing], numpy: &[serde_json::Value], scaling: &[Scaling]) {
    println!("Load average at the end of the run: {}\n", load_average());
    let us = |s: f64| format!("{:.1}", s * 1e6);
    let cell = |v: Option<f64>| v.map_or("–".to_string(), us);
    let ratio =
        |v: Option<f64>, rust: f64| v.map_or("–".to_string(), |v| format!("{:.0}×", v / rust));
    println!("Against NumPy (CPU time of each side's thread; inv: A by np.linalg.inv, closed: A in closed form):\n");
    println!("| N | Rust first push (µs) | Rust push (µs) | NumPy inv push (µs) | ratio | NumPy closed push (µs) | ratio | Rust dir (µs) | NumPy dir (µs) | ratio | Rust allocs/step |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (i, r) in rust.iter().enumerate() {
        let np = |key: &str| numpy.get(i).and_then(|v| v[key].as_f64());
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.n,
            us(r.first_push_s),
            us(r.push_s),
            cell(np("push_s")),
            ratio(np("push_s"), r.push_s),
            cell(np("closed_push_s")),
            ratio(np("closed_push_s"), r.push_s),
            us(r.direction_s),
            cell(np("closed_direction_s")),
            ratio(np("closed_direction_s"), r.direction_s),
            r.allocations_per_step
        );
    }
    println!("\nWhere the Rust step's time goes (median CPU µs per phase; a run of its own):\n");
    let rows = rust
        .iter()
        .map(|r| (format!("{}", r.n), r.push_phases_s, r.direction_phases_s));
    print_phases("| N |", "|---:|", rows);
    if scaling.is_empty() {
        return;
    }
    println!("\nOne thread against several (wall-clock medians, µs):\n");
    println!("| N | threads | push 1 | push n | speed-up | dir 1 | dir n | speed-up |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for s in scaling {
        println!(
            "| {} | {} | {} | {} | {:.2}× | {} | {} | {:.2}× |",
            s.n,
            s.threads,
            us(s.push_1_s),
            us(s.push_n_s),
            s.push_1_s / s.push_n_s,
            us(s.direction_1_s),
            us(s.direction_n_s),
            s.direction_1_s / s.direction_n_s
        );
    }
    println!(
        "\nWhere the split step's time goes (wall-clock median µs per phase; a run of its own):\n"
    );
    let rows = scaling.iter().map(|s| {
        let key = format!("{} | {}", s.n, s.threads);
        (key, s.push_phases_n_s, s.direction_phases_n_s)
    });
    print_phases("| N | threads |", "|---:|---:|", rows);
}

/// A table of phase times, a push and a directional row per key.
fn print_phases(
    key_header: &str,
    key_rule: &str,
    rows: impl Iterator<Item = (String, [f64; 6], [f64; 6])>,
) {
    let names: Vec<&str> = PHASES.iter().map(|(_, name)| *name).collect();
    println!("{key_header} step | {} |", names.join(" | "));
    println!("{key_rule}---|{}", "---:|".repeat(names.len()));
    for (key, push, dir) in rows {
        for (step, phases) in [("push", push), ("dir", dir)] {
            let cells: Vec<String> = phases.iter().map(|&p| format!("{:.1}", p * 1e6)).collect();
            println!("| {key} | {step} | {} |", cells.join(" | "));
        }
    }
}
