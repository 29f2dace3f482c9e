//! The session's course: which target each trial gets (in turn, or drawn),
//! the trials one after another, and with a roster the wait for every blimp
//! to be at its target together; the lines printed and the JSON summary.

use crate::cli::{flag_or_env, Args};
use crate::session::{Outcome, Session, TrialPlan};
use anyhow::{bail, Context, Result};
use hint_msgs::BlimpId;
use hint_runtime::Roster;
use hint_sim::{LabScene, Strategy};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};

/// What the flags asked for, checked against the scene and the roster.
pub struct Course {
    /// Goal indices, in turn (or the pool drawn from).
    targets: Vec<usize>,
    /// One for every trial, or one per trial.
    strategies: Vec<Strategy>,
    /// The roster's blimps in order; empty for the one blimp of the bus.
    pub blimps: Vec<BlimpId>,
    /// Targets to draw at random (0: in turn).
    draw: u32,
    for_s: Option<f64>,
    seed: u64,
    reach_m: f64,
    settle_s: f64,
    summary_json: Option<PathBuf>,
    goal_positions: Vec<Vector2<f64>>,
    goal_names: Vec<String>,
}

impl Course {
    /// The course and each trial's plan; every error names its flag.
    pub fn new(args: &Args, lab: &LabScene) -> Result<(Self, TrialPlan)> {
        let mut targets = Vec::new();
        for name in &args.targets {
            match lab.scene.goals.iter().position(|g| &g.name == name) {
                Some(i) => targets.push(i),
                None => bail!("--targets: the scene has no goal `{name}`"),
            }
        }
        let strategies: Vec<Strategy> = args.strategy.iter().map(|&s| s.into()).collect();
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
        let course = Self {
            targets,
            strategies,
            blimps,
            draw,
            for_s,
            seed: args.seed,
            reach_m: args.reach_m,
            settle_s: args.settle_s,
            summary_json: args.summary_json.clone(),
            goal_positions: lab.goal_positions(),
            goal_names: lab.scene.goals.iter().map(|g| g.name.clone()).collect(),
        };
        Ok((course, plan))
    }

    /// Every trial, then (with a roster) every blimp at its target at once.
    pub fn run(&self, session: &mut Session) -> Result<()> {
        let (targets, goal_positions) = (&self.targets, &self.goal_positions);
        let mut outcomes = Vec::new();
        let mut rng = rand::rngs::SmallRng::seed_from_u64(self.seed ^ 0x5eed_d4a3);
        let started = std::time::Instant::now();
        let trials = if self.draw > 0 {
            self.draw as usize
        } else {
            targets.len()
        };
        let mut last = None;
        for i in 0..trials {
            let lane = if self.blimps.is_empty() { 0 } else { i };
            let target = if self.draw > 0 {
                if self
                    .for_s
                    .is_some_and(|s| started.elapsed().as_secs_f64() >= s)
                {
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
                draw_target(&mut rng, targets, last, nearest)
            } else {
                targets[i]
            };
            last = Some(target);
            session.set_strategy(self.strategies[i.min(self.strategies.len() - 1)]);
            let Some(outcome) = session.run_trial(i as u64, lane, target)? else {
                break; // asked to stop
            };
            println!("{}", outcome.line());
            outcomes.push(outcome);
            if let Some(path) = &self.summary_json {
                // After every trial, so a long session stopped early keeps its record.
                write_summary(path, &outcomes, None)?;
            }
        }
        let mut all_there = None;
        if !self.blimps.is_empty() && outcomes.len() == targets.len() {
            all_there = Some(self.settle(session)?);
        }
        if let Some(path) = &self.summary_json {
            write_summary(path, &outcomes, all_there)?;
        }
        let reached = outcomes.iter().filter(|o| o.reached).count();
        println!(
            "{reached} of {} trials reached their target",
            outcomes.len()
        );
        Ok(())
    }

    /// Waits up to `--settle-s` for every blimp to be at its target at once,
    /// and prints where each is; whether they all were.
    fn settle(&self, session: &mut Session) -> Result<bool> {
        let targets = &self.targets;
        let there = |s: &Session, i: usize| {
            s.position(i)
                .is_some_and(|p| (p - self.goal_positions[targets[i]]).norm() <= self.reach_m)
        };
        let at_targets = |s: &Session| (0..targets.len()).all(|i| there(s, i));
        let mut waited = 0.0;
        while !at_targets(session) && waited < self.settle_s {
            if !session.watch(0.5)? {
                break;
            }
            waited += 0.5;
        }
        let ok = at_targets(session);
        for (i, id) in self.blimps.iter().enumerate() {
            let p = session.position(i);
            println!(
                "blimp {id}: target {} · at {} · {}",
                self.goal_names[targets[i]],
                p.map_or("?".into(), |p| format!("({:.2}, {:.2})", p.x, p.y)),
                if there(session, i) {
                    "there"
                } else {
                    "NOT there"
                }
            );
        }
        println!(
            "{} blimps {} at their targets together",
            self.blimps.len(),
            if ok { "all" } else { "NOT all" }
        );
        Ok(ok)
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
