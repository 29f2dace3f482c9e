//! `hint-sim`: the simulated world. Owns the blimps' physics, follows each
//! one's radio setpoints, takes the simulated participant's shoves, and
//! publishes each blimp's poses at the mocap rate on the same topic and type
//! as `hint-mocap`. Blimps do not collide with each other (each one's
//! obstacles are the scene's). The loop is `hint_sim_world::world`.

use anyhow::{Context, Result};
use clap::Parser;
use hint_intent::SceneFile;
use hint_runtime::Roster;
use hint_service::{Clock, SystemClock};
use hint_sim::LabScene;
use hint_sim_world::cli::Args;
use hint_sim_world::config::SimFile;
use hint_sim_world::world::World;
use tracing::info;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    // Everything read and checked before anything opens.
    let rate = args.rate()?;
    let file: SceneFile = hint_runtime::load_toml(&args.scene)?;
    let lab =
        LabScene::from_file(&file).with_context(|| format!("scene {}", args.scene.display()))?;
    let SimFile(sim) = args.service.config()?;
    let roster_file = args.roster.as_deref();
    let roster = roster_file.map(Roster::load).transpose()?;
    info!(scene = %args.scene.display(), obstacles = lab.obstacles.len(),
        blimp = ?sim.blimp, mocap = ?sim.mocap, radio_yield = ?sim.radio_yield, "hint-sim: configured");
    let bus = args.service.open_bus("hint-sim")?;
    // Without a roster: the one blimp of `--blimp`, at the scene's start.
    let roster = roster.unwrap_or_else(|| Roster::single(bus.blimp().clone()));
    let now_ns = SystemClock.now_ns();
    let (mut world, ports) = World::open(&bus, sim, lab, &rate, &roster, roster_file, now_ns)?;
    hint_service::serve(&bus, &ports, &mut world, &SystemClock)
}
