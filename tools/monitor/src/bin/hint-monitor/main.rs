//! `hint-monitor`: the lab in a terminal (works over SSH), or a snapshot of
//! the scene as PNG/SVG, or the screen once as text.
//!
//! Layout: `cli` (the flags), `once` (`--snapshot`, `--print`),
//! `interactive` (the screen and its keys).

mod cli;
mod interactive;
mod once;

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig, Domain};
use hint_monitor::state::{MonitorState, SceneInfo};
use hint_observe::Tap;
use std::cell::RefCell;

const NODE_NAME: &str = "hint-monitor";

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let cli = cli::Cli::parse();
    hint_runtime::check_ranges(&[("--watch", cli.watch, cli.watch >= 0.0, ">= 0 s")])?;
    let scene = match &cli.scene {
        Some(path) => {
            let file: hint_intent::SceneFile = hint_runtime::load_toml(path)?;
            let lab = hint_sim::LabScene::from_file(&file)
                .with_context(|| format!("scene {}", path.display()))?;
            SceneInfo::from_lab(&lab)
        }
        None => SceneInfo::default(),
    };
    let bus = match &cli.domain {
        Some(d) => Bus::open(&BusConfig::with_fixed_domain(NODE_NAME, &Domain::new(d)?)),
        None => Bus::open(&BusConfig::new(NODE_NAME, None)),
    }
    .context("joining the bus")?;
    let tap = Tap::open(&bus, |_| true).context("subscribing to every topic")?;
    let state = RefCell::new(MonitorState::new(
        bus.domain().name(),
        scene,
        tap.topics().iter().map(|t| t.name),
    ));
    if cli.snapshot.is_some() || cli.print {
        return once::once(&cli, &bus, &tap, state);
    }
    interactive::interactive(&bus, &tap, &state)
}
