//! `hint-participant`: the simulated participant of `shared/sim` as its own
//! process, so the live service set can be driven through whole trials with
//! no human. It watches poses and estimates, shoves the blimp through
//! `hint-sim`, and speaks by publishing directional hints (source voice) after
//! the recognizer model's latency and errors.

mod session;

use anyhow::{bail, Context, Result};
use clap::{Parser, ValueEnum};
use hint_intent::SceneFile;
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
    /// Goals to send the blimp to, in turn, by name (e.g. `--targets left,right`).
    #[arg(long, value_delimiter = ',', required = true)]
    targets: Vec<String>,
    #[arg(long, value_enum, default_value_t = StrategyArg::Combined)]
    strategy: StrategyArg,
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
    let strategy = match args.strategy {
        StrategyArg::Push => Strategy::Push,
        StrategyArg::Voice => Strategy::Voice,
        StrategyArg::Combined => Strategy::Combined,
    };
    let plan = TrialPlan {
        strategy,
        max_cues: args.max_cues,
        timeout_s: args.trial_timeout_s,
        reach_m: args.reach_m,
        seed: args.seed,
    };
    let mut session = Session::open(lab, sim, plan, args.domain.as_deref())?;
    let mut outcomes = Vec::new();
    for (i, &target) in targets.iter().enumerate() {
        let Some(outcome) = session.run_trial(i as u64, target)? else {
            break; // asked to stop
        };
        println!("{}", outcome.line());
        outcomes.push(outcome);
    }
    if let Some(path) = &args.summary_json {
        std::fs::write(path, serde_json::to_string_pretty(&outcomes)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    let reached = outcomes.iter().filter(|o| o.reached).count();
    println!(
        "{reached} of {} trials reached their target",
        outcomes.len()
    );
    Ok(())
}
