//! The simulated world as a service: each blimp follows its radio's
//! setpoints and takes the participant's shoves as they arrive; every mocap
//! frame (the tick) steps the physics and publishes each blimp's pose.
//! The loop is `hint_service::serve`; the tests run it on a mock clock.

use crate::config::Rate;
use hint_bus::{Bus, TopicPublisher, TopicSubscriber, Wakes};
use hint_msgs::{topics, BlimpId, Impulse, Pose, Setpoint, SetpointMode};
use hint_runtime::Roster;
use hint_service::Service;
use hint_sim::{Blimp, ContactTracker, Drive, LabScene, Mocap, SimConfig};
use nalgebra::Vector2;
use std::path::Path;
use tracing::{info, warn};

/// Like the Crazyflie firmware: without a fresh setpoint for this long the
/// blimp levels out and stops.
pub const SETPOINT_TIMEOUT_NS: u64 = 500_000_000;

/// One blimp's inputs.
pub struct BlimpPorts {
    setpoints: TopicSubscriber<Setpoint>,
    impulses: TopicSubscriber<Impulse>,
}

/// Every blimp's inputs, in roster order (the WaitSet's guards borrow them,
/// so they live apart from the world's state).
pub struct WorldPorts(Vec<BlimpPorts>);

impl hint_service::Ports for WorldPorts {
    /// A setpoint or a shove wakes the world (taken at once); the frames
    /// come from the deadline.
    fn wakers(&self) -> Vec<&dyn Wakes> {
        let mut inputs: Vec<&dyn Wakes> = Vec::new();
        for b in &self.0 {
            inputs.extend([&b.setpoints as &dyn Wakes, &b.impulses]);
        }
        inputs
    }
}

/// One simulated blimp.
pub struct SimBlimp {
    id: BlimpId,
    blimp: Blimp,
    mocap: Mocap,
    contacts: ContactTracker,
    drive: Drive,
    last_setpoint_ns: Option<u64>,
    poses: TopicPublisher<Pose>,
}

impl SimBlimp {
    /// Every waiting setpoint and shove, taken at `now_ns`.
    fn take_inputs(
        &mut self,
        ports: &BlimpPorts,
        sim: &SimConfig,
        now_ns: u64,
    ) -> anyhow::Result<()> {
        while let Some(sp) = ports.setpoints.receive()? {
            self.last_setpoint_ns = Some(now_ns);
            self.drive = match sp.mode() {
                Ok(SetpointMode::Yielding) => Drive::Yield(sim.radio_yield),
                Ok(_) => Drive::Track(Vector2::new(sp.velocity[0], sp.velocity[1])),
                Err(_) => Drive::Track(Vector2::zeros()),
            };
        }
        while let Some(imp) = ports.impulses.receive()? {
            info!(blimp = %self.id, delta_v = ?imp.delta_v, "shove");
            self.blimp
                .push(Vector2::new(imp.delta_v[0], imp.delta_v[1]));
        }
        Ok(())
    }

    /// One mocap frame at `now_ns` (`t` s into the run): the setpoint
    /// timeout, physics, a pose out.
    fn step(&mut self, w: &Physics, now_ns: u64, t: f64, frame: u64) -> anyhow::Result<()> {
        if self
            .last_setpoint_ns
            .is_some_and(|at| now_ns.saturating_sub(at) > SETPOINT_TIMEOUT_NS)
        {
            if self.drive != Drive::Track(Vector2::zeros()) {
                warn!(blimp = %self.id, "no setpoint for 500 ms: the blimp levels out and stops");
            }
            self.drive = Drive::Track(Vector2::zeros());
            self.last_setpoint_ns = None;
        }
        self.blimp.step(&w.sim.blimp, self.drive, w.dt);
        let before = self.contacts.collisions.len();
        self.contacts.update(
            t,
            &w.lab.obstacles,
            self.blimp.position,
            w.sim.blimp.body_radius_m,
        );
        for c in &self.contacts.collisions[before..] {
            warn!(blimp = %self.id, obstacle = c.obstacle, position = ?c.position, "collision");
        }
        let m = self.mocap.sample(t, &self.blimp);
        let mut pose = Pose::tracked(
            [m.position.x, m.position.y, w.height_m],
            [m.velocity.x, m.velocity.y, 0.0],
            m.heading,
        );
        pose.mocap_frame_id = frame;
        // A pose is its own origin (the bus stamps stamp_ns when it sends).
        pose.header.source_stamp_ns = now_ns;
        self.poses.publish(pose)?;
        Ok(())
    }
}

/// What every blimp's frame needs of the world.
struct Physics {
    sim: SimConfig,
    lab: LabScene,
    dt: f64,
    height_m: f64,
}

/// The world: its blimps and the frame clock.
pub struct World {
    physics: Physics,
    blimps: Vec<SimBlimp>,
    period_ns: u64,
    start_ns: u64,
    next_ns: u64,
    frame: u64,
}

impl World {
    /// The world of `roster`'s blimps (each at its `start`; without a
    /// roster file, `roster` is the one blimp at the scene's `[start]`),
    /// and its ports on `bus`, its first frame one period after `now_ns`.
    pub fn open(
        bus: &Bus,
        sim: SimConfig,
        lab: LabScene,
        rate: &Rate,
        roster: &Roster,
        roster_file: Option<&Path>,
        now_ns: u64,
    ) -> anyhow::Result<(Self, WorldPorts)> {
        let mut blimps = Vec::new();
        let mut ports = Vec::new();
        for (i, b) in roster.blimps.iter().enumerate() {
            let (position, heading) = match (b.start, roster_file) {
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
                mocap: Mocap::new(sim.mocap, rate.seed.wrapping_add(i as u64)),
                contacts: ContactTracker::new(lab.obstacles.len()),
                drive: Drive::Track(Vector2::zeros()),
                last_setpoint_ns: None,
                poses: bus.publisher_for(&topics::POSE, &b.id)?,
            });
            ports.push(BlimpPorts {
                setpoints: bus.subscriber_for(&topics::SETPOINT, &b.id)?,
                impulses: bus.subscriber_for(&topics::SIM_IMPULSE, &b.id)?,
            });
            info!(blimp = %b.id, start = ?position, heading_deg = heading.to_degrees(), "hint-sim: blimp");
        }
        let period_ns = rate.period_ns();
        info!(
            domain = bus.domain().name(),
            rate_hz = rate.rate_hz,
            blimps = blimps.len(),
            "hint-sim: running"
        );
        let world = World {
            physics: Physics {
                sim,
                lab,
                dt: 1.0 / rate.rate_hz,
                height_m: rate.height_m,
            },
            blimps,
            period_ns,
            start_ns: now_ns,
            next_ns: now_ns + period_ns,
            frame: 0,
        };
        Ok((world, WorldPorts(ports)))
    }
}

impl Service for World {
    type Ports = WorldPorts;

    /// The next mocap frame.
    fn deadline_ns(&self) -> u64 {
        self.next_ns
    }

    fn on_wake(&mut self, ports: &WorldPorts, now_ns: u64) -> anyhow::Result<()> {
        for (b, p) in self.blimps.iter_mut().zip(&ports.0) {
            b.take_inputs(p, &self.physics.sim, now_ns)?;
        }
        Ok(())
    }

    /// One frame for every blimp. A late frame is not caught up (the world
    /// runs in real time): the next is due a period after the last, or now.
    fn on_tick(&mut self, _ports: &WorldPorts, now_ns: u64) -> anyhow::Result<()> {
        self.frame += 1;
        let t = now_ns.saturating_sub(self.start_ns) as f64 / 1e9;
        for b in &mut self.blimps {
            b.step(&self.physics, now_ns, t, self.frame)?;
        }
        self.next_ns = (self.next_ns + self.period_ns).max(now_ns);
        Ok(())
    }

    fn on_stop(&mut self, _ports: &WorldPorts) -> anyhow::Result<()> {
        info!("hint-sim: stopping");
        Ok(())
    }
}

#[cfg(test)]
mod tests;
