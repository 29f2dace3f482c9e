//! `hint-sim`: the simulated world. Owns the blimps' physics, follows each
//! one's radio setpoints, takes the simulated participant's shoves, and
//! publishes each blimp's poses at the mocap rate on the same topic and type
//! as `hint-mocap`. Blimps do not collide with each other (each one's
//! obstacles are the scene's).

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig, TopicPublisher, TopicSubscriber};
use hint_intent::SceneFile;
use hint_msgs::{monotonic_ns, topics, BlimpId, Impulse, Pose, Setpoint, SetpointMode};
use hint_runtime::Roster;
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
    /// The lab's blimps (deploy/lab/multi/blimps.toml), each with a
    /// `start`; without it one blimp (`--blimp`, else $HINT_BLIMP, else
    /// "one") at the scene's `[start]`.
    #[arg(long)]
    roster: Option<PathBuf>,
    /// The one blimp's id when there is no roster.
    #[arg(long)]
    blimp: Option<String>,
}

/// One simulated blimp with its ports.
struct SimBlimp {
    id: BlimpId,
    blimp: Blimp,
    mocap: Mocap,
    contacts: ContactTracker,
    drive: Drive,
    last_setpoint: Option<Instant>,
    setpoints: TopicSubscriber<Setpoint>,
    impulses: TopicSubscriber<Impulse>,
    poses: TopicPublisher<Pose>,
}

impl SimBlimp {
    /// One mocap period: setpoints and shoves in, physics, a pose out.
    fn step(
        &mut self,
        sim: &SimConfig,
        lab: &LabScene,
        args: &Args,
        t: f64,
        frame: u64,
    ) -> Result<()> {
        let dt = 1.0 / args.rate_hz;
        while let Some(sp) = self.setpoints.receive()? {
            self.last_setpoint = Some(Instant::now());
            self.drive = match sp.mode() {
                Ok(SetpointMode::Yielding) => Drive::Yield(sim.radio_yield),
                Ok(_) => Drive::Track(Vector2::new(sp.velocity[0], sp.velocity[1])),
                Err(_) => Drive::Track(Vector2::zeros()),
            };
        }
        if self
            .last_setpoint
            .is_some_and(|t| t.elapsed() > SETPOINT_TIMEOUT)
        {
            if self.drive != Drive::Track(Vector2::zeros()) {
                warn!(blimp = %self.id, "no setpoint for 500 ms: the blimp levels out and stops");
            }
            self.drive = Drive::Track(Vector2::zeros());
            self.last_setpoint = None;
        }
        while let Some(imp) = self.impulses.receive()? {
            info!(blimp = %self.id, delta_v = ?imp.delta_v, "shove");
            self.blimp
                .push(Vector2::new(imp.delta_v[0], imp.delta_v[1]));
        }
        self.blimp.step(&sim.blimp, self.drive, dt);
        let before = self.contacts.collisions.len();
        self.contacts.update(
            t,
            &lab.obstacles,
            self.blimp.position,
            sim.blimp.body_radius_m,
        );
        for c in &self.contacts.collisions[before..] {
            warn!(blimp = %self.id, obstacle = c.obstacle, position = ?c.position, "collision");
        }
        let m = self.mocap.sample(t, &self.blimp);
        let mut pose = Pose::tracked(
            [m.position.x, m.position.y, args.height_m],
            [m.velocity.x, m.velocity.y, 0.0],
            m.heading,
        );
        pose.mocap_frame_id = frame;
        // A pose is its own origin (the bus stamps stamp_ns when it sends).
        pose.header.source_stamp_ns = monotonic_ns();
        self.poses.publish(pose)?;
        Ok(())
    }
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
    let bus = Bus::open(
        &BusConfig::new("hint-sim", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let roster = match &args.roster {
        Some(path) => Roster::load(path)?,
        None => Roster::single(bus.blimp().clone()),
    };
    let mut blimps = Vec::new();
    for (i, b) in roster.blimps.iter().enumerate() {
        let (position, heading) = match (b.start, &args.roster) {
            (Some((x, y, h)), _) => (Vector2::new(x, y), h),
            (None, None) => (lab.start_position, lab.start_heading),
            (None, Some(path)) => anyhow::bail!(
                "{}: blimp {} has no `start` (the simulator needs one per blimp)",
                path.display(),
                b.id
            ),
        };
        blimps.push(SimBlimp {
            id: b.id.clone(),
            blimp: Blimp::at_rest(position, heading),
            // Each blimp's mocap noise is its own stream of the seed.
            mocap: Mocap::new(sim.mocap, args.seed.wrapping_add(i as u64)),
            contacts: ContactTracker::new(lab.obstacles.len()),
            drive: Drive::Track(Vector2::zeros()),
            last_setpoint: None,
            setpoints: bus.subscriber_for(&topics::SETPOINT, &b.id)?,
            impulses: bus.subscriber_for(&topics::SIM_IMPULSE, &b.id)?,
            poses: bus.publisher_for(&topics::POSE, &b.id)?,
        });
        info!(blimp = %b.id, start = ?position, heading_deg = heading.to_degrees(), "hint-sim: blimp");
    }
    info!(scene = %args.scene.display(), obstacles = lab.obstacles.len(),
        blimp = ?sim.blimp, mocap = ?sim.mocap, radio_yield = ?sim.radio_yield, "hint-sim: configured");

    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let mut frame: u64 = 0;
    let mut next = Instant::now();
    let start = Instant::now();
    info!(
        domain = bus.domain().name(),
        rate_hz = args.rate_hz,
        blimps = blimps.len(),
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
        frame += 1;
        let t = start.elapsed().as_secs_f64();
        for b in &mut blimps {
            b.step(&sim, &lab, &args, t, frame)?;
        }
        bus.maintain();
    }
}
