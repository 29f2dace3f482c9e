//! `hint-sim`: the simulated world. Owns the blimp's physics, follows the
//! radio's setpoints, takes the simulated participant's shoves, and publishes
//! poses at the mocap rate on the same topic and type as `hint-mocap`.

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig};
use hint_intent::SceneFile;
use hint_msgs::{monotonic_ns, topics, Pose, SetpointMode};
use hint_sim::{Blimp, ContactTracker, Drive, LabScene, Mocap, SimConfig};
use nalgebra::Vector2;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// The simulated lab's world: blimp physics and mocap, in real time.
#[derive(Parser, Debug)]
#[command(version, about, long_about = None)]
struct Args {
    /// Scene file: goals, `[[obstacle]]` circles and the `[start]` pose.
    #[arg(long)]
    scene: PathBuf,
    /// Sim parameters (TOML: `[blimp]`, `[mocap]`, `radio_yield`, ...).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Seed of the mocap noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Mocap rate f_m, Hz.
    #[arg(long, default_value_t = 120.0)]
    rate_hz: f64,
    /// Hover height reported in the pose's z (m).
    #[arg(long, default_value_t = 1.0)]
    height_m: f64,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
}

/// Like the Crazyflie firmware: without a fresh setpoint for this long the
/// blimp levels out and stops.
const SETPOINT_TIMEOUT: Duration = Duration::from_millis(500);

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    anyhow::ensure!(
        args.rate_hz > 0.0 && args.rate_hz.is_finite(),
        "--rate-hz must be > 0"
    );
    let file: SceneFile = hint_runtime::load_toml(&args.scene)?;
    let lab =
        LabScene::from_file(&file).with_context(|| format!("scene {}", args.scene.display()))?;
    let sim: SimConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    sim.validate().context("sim parameters")?;
    info!(scene = %args.scene.display(), start = ?lab.start_position, obstacles = lab.obstacles.len(),
        blimp = ?sim.blimp, mocap = ?sim.mocap, radio_yield = ?sim.radio_yield, "hint-sim: configured");

    let bus = Bus::open(&BusConfig::new("hint-sim", args.domain.as_deref()))
        .context("opening the bus")?;
    let setpoints = bus.subscriber(&topics::SETPOINT)?;
    let impulses = bus.subscriber(&topics::SIM_IMPULSE)?;
    let poses = bus.publisher(&topics::POSE)?;

    let mut blimp = Blimp::at_rest(lab.start_position, lab.start_heading);
    let mut mocap = Mocap::new(sim.mocap, args.seed);
    let mut contacts = ContactTracker::new(lab.obstacles.len());
    let dt = 1.0 / args.rate_hz;
    let period = Duration::from_secs_f64(dt);
    let mut drive = Drive::Track(Vector2::zeros());
    let mut last_setpoint: Option<Instant> = None;
    let mut frame: u64 = 0;
    let mut next = Instant::now();
    let start = Instant::now();
    info!(
        domain = bus.domain().name(),
        rate_hz = args.rate_hz,
        "hint-sim: running"
    );
    loop {
        next += period;
        let now = Instant::now();
        if next < now {
            next = now;
        }
        if bus.node().wait(next - now).is_err() {
            info!("hint-sim: stopping");
            return Ok(());
        }
        while let Some(sp) = setpoints.receive()? {
            last_setpoint = Some(Instant::now());
            drive = match sp.mode() {
                Ok(SetpointMode::Yielding) => Drive::Yield(sim.radio_yield),
                Ok(_) => Drive::Track(Vector2::new(sp.velocity[0], sp.velocity[1])),
                Err(_) => Drive::Track(Vector2::zeros()),
            };
        }
        if last_setpoint.is_some_and(|t| t.elapsed() > SETPOINT_TIMEOUT) {
            if drive != Drive::Track(Vector2::zeros()) {
                warn!("no setpoint for 500 ms: the blimp levels out and stops");
            }
            drive = Drive::Track(Vector2::zeros());
            last_setpoint = None;
        }
        while let Some(imp) = impulses.receive()? {
            info!(delta_v = ?imp.delta_v, "shove");
            blimp.push(Vector2::new(imp.delta_v[0], imp.delta_v[1]));
        }
        blimp.step(&sim.blimp, drive, dt);
        frame += 1;
        let t = start.elapsed().as_secs_f64();
        let before = contacts.collisions.len();
        contacts.update(t, &lab.obstacles, blimp.position, sim.blimp.body_radius_m);
        for c in &contacts.collisions[before..] {
            warn!(obstacle = c.obstacle, position = ?c.position, "collision");
        }
        let m = mocap.sample(t, &blimp);
        let mut pose = Pose::tracked(
            [m.position.x, m.position.y, args.height_m],
            [m.velocity.x, m.velocity.y, 0.0],
            m.heading,
        );
        pose.mocap_frame_id = frame;
        // A pose is its own origin (the bus stamps stamp_ns when it sends).
        pose.header.source_stamp_ns = monotonic_ns();
        poses.publish(pose)?;
        bus.maintain();
    }
}
