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
//! With `--strategy point` or `push+point` the person points: hand photos
//! turned towards the target, streamed into the camera FIFO `hint-gesture`
//! reads (`camera`).
//!
//! Layout: `cli` (the flags), `camera` (the pointing hand on the gesture
//! camera), `drive` (the session's course: targets, trials,
//! the summary), `person` (the participant plus what a person does when a
//! cue draws nothing), `trial` (one trial as logic, no bus), `session` (the
//! bus).

mod answer;
mod camera;
mod cli;
mod drive;
mod person;
mod session;
mod trial;

use anyhow::{Context, Result};
use clap::Parser;
use hint_intent::SceneFile;
use hint_sim::LabScene;
use session::Session;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = cli::Args::parse();
    let file: SceneFile = hint_runtime::load_toml(&args.scene)?;
    let lab =
        LabScene::from_file(&file).with_context(|| format!("scene {}", args.scene.display()))?;
    let sim = cli::sim_params(args.service.config.as_deref(), args.uncalibrated)?;
    let (course, plan) = drive::Course::new(&args, &lab)?;
    let hand = cli::pointing_hand(&args)?;
    let bus = args.service.open_bus("hint-participant")?;
    let mut session = Session::open(bus, lab, sim, plan, &course.blimps, hand)?;
    course.run(&mut session)
}
