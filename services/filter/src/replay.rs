//! `hint-filter replay`: JSON Lines in, JSON Lines out, one answer per line.

use crate::settings::FilterSettings;
use anyhow::{Context, Result};
use hint_intent::{DirectionalHint, HintSource, IntentFilter, PushIncrement};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub filter: FilterSettings,
    /// Filter parameters (TOML; any field omitted keeps its default; a
    /// `[task]` table is accepted and unused). `run` takes the same file.
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
}

/// One input line.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum Evidence {
    Push {
        x: Vec<[f64; 2]>,
        v: Vec<[f64; 2]>,
        #[serde(default)]
        last: bool,
    },
    Dir {
        #[serde(default = "default_source")]
        source: HintSource,
        d: [f64; 2],
        pos: [f64; 2],
        heading_deg: f64,
    },
}

fn default_source() -> HintSource {
    HintSource::Voice
}

#[derive(Debug, Serialize)]
struct Answer<'a> {
    step: u64,
    committed: bool,
    goal: usize,
    goal_name: &'a str,
    posterior: &'a [f64],
    provisional_goal: usize,
    theta1_deg: f64,
    theta2_deg: f64,
    r: f64,
    #[serde(rename = "A")]
    a: [[f64; 2]; 2],
    varsigma: f64,
}

#[derive(Debug, Serialize)]
struct Refusal {
    step: u64,
    error: String,
}

fn vectors(points: &[[f64; 2]]) -> Vec<Vector2<f64>> {
    points.iter().map(|p| Vector2::new(p[0], p[1])).collect()
}

/// Apply one line; Ok(committed) or the reason it was refused.
fn apply(filter: &mut IntentFilter, line: &str) -> Result<bool, String> {
    let evidence: Evidence = serde_json::from_str(line).map_err(|e| e.to_string())?;
    let outcome = match evidence {
        Evidence::Push { x, v, last } => {
            let (positions, velocities) = (vectors(&x), vectors(&v));
            filter.push(&PushIncrement {
                positions: &positions,
                velocities: &velocities,
                last,
            })
        }
        Evidence::Dir {
            source,
            d,
            pos,
            heading_deg,
        } => filter.direction(&DirectionalHint {
            direction: Vector2::new(d[0], d[1]),
            position: Vector2::new(pos[0], pos[1]),
            heading: heading_deg.to_radians(),
            source,
        }),
    };
    outcome.map(|o| o.committed).map_err(|e| e.to_string())
}

fn answer(filter: &IntentFilter, committed: bool) -> Answer<'_> {
    let est = filter.committed();
    let a = est.matrix();
    Answer {
        step: filter.step(),
        committed,
        goal: est.goal,
        goal_name: &filter.scene().goals[est.goal].name,
        posterior: filter.posterior(),
        provisional_goal: filter.provisional().goal,
        theta1_deg: est.shape.theta1.to_degrees(),
        theta2_deg: est.shape.theta2.to_degrees(),
        r: est.shape.r,
        a: [[a[(0, 0)], a[(0, 1)]], [a[(1, 0)], a[(1, 1)]]],
        varsigma: filter.varsigma(),
    }
}

pub fn run(args: ReplayArgs) -> Result<()> {
    let resolved = args.filter.resolve(args.config.as_deref())?;
    tracing::info!(
        scene = %args.filter.scene.display(),
        goals = resolved.scene.len(),
        seed = args.filter.seed,
        config = ?resolved.config,
        "replay: filter configured"
    );
    let mut filter = IntentFilter::new(resolved.scene, resolved.params, args.filter.seed)?;
    let stdin = std::io::stdin().lock();
    let mut stdout = std::io::stdout().lock();
    for (number, line) in stdin.lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let text = match apply(&mut filter, &line) {
            Ok(committed) => serde_json::to_string(&answer(&filter, committed)),
            Err(error) => {
                tracing::warn!(line = number + 1, %error, "replay: line refused");
                serde_json::to_string(&Refusal {
                    step: filter.step(),
                    error,
                })
            }
        }?;
        // A driver may wait for each answer before it writes the next line.
        writeln!(stdout, "{text}")?;
        stdout.flush()?;
    }
    Ok(())
}
