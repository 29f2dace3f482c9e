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

mod session;

use anyhow::{bail, Context, Result};
use clap::{Parser, ValueEnum};
use hint_intent::SceneFile;
use hint_msgs::BlimpId;
use hint_runtime::Roster;
use hint_sim::{LabScene, SimConfig, Strategy};
use session::{Session, TrialPlan};
use std::path::PathBuf;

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
    };
    let blimps: Vec<BlimpId> = match &args.roster {
        Some(path) => Roster::load(path)?.ids().cloned().collect(),
        None => Vec::new(),
    };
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
    for (i, &target) in targets.iter().enumerate() {
        let lane = if blimps.is_empty() { 0 } else { i };
        session.set_strategy(strategies[i.min(strategies.len() - 1)]);
        let Some(outcome) = session.run_trial(i as u64, lane, target)? else {
            break; // asked to stop
        };
        println!("{}", outcome.line());
        outcomes.push(outcome);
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
        let json = match all_there {
            None => serde_json::to_string_pretty(&outcomes)?,
            Some(ok) => serde_json::to_string_pretty(&serde_json::json!({
                "trials": outcomes,
                "all_at_targets": ok,
            }))?,
        };
        std::fs::write(path, json).with_context(|| format!("writing {}", path.display()))?;
    }
    let reached = outcomes.iter().filter(|o| o.reached).count();
    println!(
        "{reached} of {} trials reached their target",
        outcomes.len()
    );
    Ok(())
}
