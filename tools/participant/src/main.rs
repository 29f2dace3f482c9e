//! `hint-participant`: the simulated participant of `shared/sim` as its own
//! process, so the live service set can be driven through whole trials with
//! no human. It watches poses and estimates, shoves the blimp through
//! `hint-sim`, and speaks by publishing directional hints (source voice) after
//! the recognizer model's latency and errors.
//!
//! With `--roster` the lab flies several blimps: the person sends each, in
//! turn, to its own target (the `--targets` in roster order), pushing that
//! blimp and naming it when turning to speak to it ("two, go left"); at the
//! end every blimp must be at its target.
//!
//! With `--draw N` (a soak) the targets are drawn at random from `--targets`,
//! never the goal the blimp stands at nor the one just reached.
//!
//! Layout: `person` (the participant plus what a person does when a cue
//! draws nothing), `trial` (one trial as logic, no bus), `session` (the bus).

mod person;
mod session;
mod trial;

use anyhow::{bail, Context, Result};
use clap::{Parser, ValueEnum};
use hint_intent::SceneFile;
use hint_msgs::BlimpId;
use hint_runtime::Roster;
use hint_sim::{LabScene, SimConfig, Strategy};
use person::PersonRules;
use rand::{Rng, SeedableRng};
use session::{Outcome, Session, TrialPlan};
use std::path::{Path, PathBuf};

/// Drives the live simulated lab through trials, one target after another.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// Scene file (goals, obstacles, start pose).
    #[arg(long)]
    scene: PathBuf,
    /// Sim parameters (TOML; `[participant]` and `[speech]` are used here).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Goals to send the blimp to, in turn, by name (e.g. `--targets left,right`);
    /// with `--roster`, one per blimp in roster order.
    #[arg(long, value_delimiter = ',', required = true)]
    targets: Vec<String>,
    /// How the person cues: one strategy for every trial, or one per trial
    /// (e.g. `--strategy voice,push,combined` with three blimps).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "combined")]
    strategy: Vec<StrategyArg>,
    /// Cues allowed per trial.
    #[arg(long, default_value_t = 5)]
    max_cues: u32,
    /// A trial that has not reached its target by then fails (s).
    #[arg(long, default_value_t = 90.0)]
    trial_timeout_s: f64,
    /// The blimp has reached a goal within this distance (m).
    #[arg(long, default_value_t = 0.35)]
    reach_m: f64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write every trial's outcome here as JSON.
    #[arg(long)]
    summary_json: Option<PathBuf>,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The lab's blimps (deploy/lab/multi/blimps.toml): one trial per blimp.
    #[arg(long)]
    roster: Option<PathBuf>,
    /// With several blimps: after the last trial, how long every blimp may
    /// take to be at its target at once (s).
    #[arg(long, default_value_t = 30.0)]
    settle_s: f64,
    /// Draw this many targets at random from `--targets` instead of taking
    /// them in turn (else $HINT_PARTICIPANT_DRAW; 0: in turn). Never the goal
    /// the blimp stands at, nor the last target.
    #[arg(long)]
    draw: Option<u32>,
    /// With --draw: draw no new target once the session has run this long
    /// (s; else $HINT_PARTICIPANT_FOR_S).
    #[arg(long)]
    for_s: Option<f64>,
    #[command(flatten)]
    rules: PersonRules,
}

/// A flag, else its environment variable (so a supervisord config need not
/// change to soak), else none.
fn flag_or_env<T: std::str::FromStr>(flag: Option<T>, var: &str) -> Result<Option<T>>
where
    T::Err: std::fmt::Display,
{
    if flag.is_some() {
        return Ok(flag);
    }
    match std::env::var(var) {
        Ok(v) if !v.trim().is_empty() => v
            .trim()
            .parse()
            .map(Some)
            .map_err(|e| anyhow::anyhow!("${var}={v}: {e}")),
        _ => Ok(None),
    }
}

/// The next target of a drawn session: any of `pool` but the last target
/// and the goal nearest the blimp (where it stands, or is bound).
fn draw_target(
    rng: &mut impl Rng,
    pool: &[usize],
    last: Option<usize>,
    nearest: Option<usize>,
) -> usize {
    let choices: Vec<usize> = pool
        .iter()
        .copied()
        .filter(|&g| Some(g) != last && Some(g) != nearest)
        .collect();
    if choices.is_empty() {
        pool[rng.random_range(0..pool.len())]
    } else {
        choices[rng.random_range(0..choices.len())]
    }
}

fn write_summary(path: &Path, outcomes: &[Outcome], all_there: Option<bool>) -> Result<()> {
    let json = match all_there {
        None => serde_json::to_string_pretty(outcomes)?,
        Some(ok) => serde_json::to_string_pretty(&serde_json::json!({
            "trials": outcomes,
            "all_at_targets": ok,
        }))?,
    };
    hint_runtime::write_atomically(path, json.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum StrategyArg {
    Push,
    Voice,
    Combined,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let file: SceneFile = hint_runtime::load_toml(&args.scene)?;
    let lab =
        LabScene::from_file(&file).with_context(|| format!("scene {}", args.scene.display()))?;
    let sim: SimConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    sim.validate().context("sim parameters")?;
    let mut targets = Vec::new();
    for name in &args.targets {
        match lab.scene.goals.iter().position(|g| &g.name == name) {
            Some(i) => targets.push(i),
            None => bail!("--targets: the scene has no goal `{name}`"),
        }
    }
    let strategies: Vec<Strategy> = args
        .strategy
        .iter()
        .map(|s| match s {
            StrategyArg::Push => Strategy::Push,
            StrategyArg::Voice => Strategy::Voice,
            StrategyArg::Combined => Strategy::Combined,
        })
        .collect();
    if strategies.len() != 1 && strategies.len() != targets.len() {
        bail!(
            "--strategy: {} strategies for {} trials (give one, or one per trial)",
            strategies.len(),
            targets.len()
        );
    }
    let plan = TrialPlan {
        strategy: strategies[0],
        max_cues: args.max_cues,
        timeout_s: args.trial_timeout_s,
        reach_m: args.reach_m,
        seed: args.seed,
        rules: args.rules,
    };
    args.rules.validate().context("participant rules")?;
    let draw = flag_or_env(args.draw, "HINT_PARTICIPANT_DRAW")?.unwrap_or(0);
    let for_s = flag_or_env(args.for_s, "HINT_PARTICIPANT_FOR_S")?;
    let blimps: Vec<BlimpId> = match &args.roster {
        Some(path) => Roster::load(path)?.ids().cloned().collect(),
        None => Vec::new(),
    };
    if draw > 0 && !blimps.is_empty() {
        bail!("--draw: one blimp only (with a roster each blimp has its own target)");
    }
    if !blimps.is_empty() && blimps.len() != targets.len() {
        bail!(
            "--targets: {} targets for {} blimps (one per blimp, in roster order)",
            targets.len(),
            blimps.len()
        );
    }
    let goal_positions = lab.goal_positions();
    let goal_names: Vec<String> = lab.scene.goals.iter().map(|g| g.name.clone()).collect();
    let mut session = Session::open(lab, sim, plan, args.domain.as_deref(), &blimps)?;
    let mut outcomes = Vec::new();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(args.seed ^ 0x5eed_d4a3);
    let started = std::time::Instant::now();
    let trials = if draw > 0 {
        draw as usize
    } else {
        targets.len()
    };
    let mut last = None;
    for i in 0..trials {
        let lane = if blimps.is_empty() { 0 } else { i };
        let target = if draw > 0 {
            if for_s.is_some_and(|s| started.elapsed().as_secs_f64() >= s) {
                break;
            }
            let nearest = session.position(0).map(|p| {
                (0..goal_positions.len())
                    .min_by(|&a, &b| {
                        (goal_positions[a] - p)
                            .norm()
                            .total_cmp(&(goal_positions[b] - p).norm())
                    })
                    .expect("a scene has goals")
            });
            draw_target(&mut rng, &targets, last, nearest)
        } else {
            targets[i]
        };
        last = Some(target);
        session.set_strategy(strategies[i.min(strategies.len() - 1)]);
        let Some(outcome) = session.run_trial(i as u64, lane, target)? else {
            break; // asked to stop
        };
        println!("{}", outcome.line());
        outcomes.push(outcome);
        if let Some(path) = &args.summary_json {
            // After every trial, so a long session stopped early keeps its record.
            write_summary(path, &outcomes, None)?;
        }
    }
    let mut all_there = None;
    if !blimps.is_empty() && outcomes.len() == targets.len() {
        let there = |s: &Session, i: usize| {
            s.position(i)
                .is_some_and(|p| (p - goal_positions[targets[i]]).norm() <= args.reach_m)
        };
        let at_targets = |s: &Session| (0..targets.len()).all(|i| there(s, i));
        let mut waited = 0.0;
        while !at_targets(&session) && waited < args.settle_s {
            if !session.watch(0.5)? {
                break;
            }
            waited += 0.5;
        }
        let ok = at_targets(&session);
        for (i, id) in blimps.iter().enumerate() {
            let p = session.position(i);
            println!(
                "blimp {id}: target {} · at {} · {}",
                goal_names[targets[i]],
                p.map_or("?".into(), |p| format!("({:.2}, {:.2})", p.x, p.y)),
                if there(&session, i) {
                    "there"
                } else {
                    "NOT there"
                }
            );
        }
        println!(
            "{} blimps {} at their targets together",
            blimps.len(),
            if ok { "all" } else { "NOT all" }
        );
        all_there = Some(ok);
    }
    if let Some(path) = &args.summary_json {
        write_summary(path, &outcomes, all_there)?;
    }
    let reached = outcomes.iter().filter(|o| o.reached).count();
    println!(
        "{reached} of {} trials reached their target",
        outcomes.len()
    );
    Ok(())
}
