//! The Crazyflie link (`link = "crazyflie"`): crazyflie-lib 0.8 over a
//! Crazyradio (`radio://`), USB (`usb://`) or UDP (`udp://host:port`, a
//! software-in-the-loop Crazyflie). tokio stays in here: the link runs a
//! runtime on a thread of its own ([`session`]) and the sync loop hands it
//! orders through newest-wins slots ([`orders`]), never waiting for the radio.

pub mod backoff;
pub mod connect;
pub mod fake;
pub mod meter;
pub mod orders;
pub mod session;
pub mod udp;
pub mod usb_panics;

use crate::command::Command;
pub use crate::crazyflie_config::{CrazyflieConfig, CrazyflieConfigError, Timing};
use crate::link::SetpointLink;
use anyhow::Context;
use connect::{Connector, UriConnector};
use hint_msgs::Pose;
pub use orders::{channel, Order, OrderSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What a command becomes on the Crazyflie. Coasting (no velocity)
/// streams the blimp's own measured velocity: the onboard controller then
/// neither brakes nor pushes, and the firmware's 500 ms / 2 s watchdog,
/// which would level out and lock a silent Crazyflie, never fires.
pub fn velocity_order(command: &Command, measured: [f64; 2]) -> Order {
    let (v, yaw) = match command.velocity {
        Some(v) => (v, command.yaw_rate),
        None => (measured, 0.0),
    };
    Order::Velocity {
        v: [v[0] as f32, v[1] as f32],
        yawrate_deg_s: yaw.to_degrees() as f32,
    }
}

/// A tracked pose for the estimator. `Pose` carries the heading only, so
/// the quaternion is yaw-only (a blimp hangs level; roll and pitch ≈ 0).
pub fn pose_order(pose: &Pose) -> Order {
    let half = pose.heading / 2.0;
    Order::Pose {
        position: pose.position.map(|p| p as f32),
        quat: [0.0, 0.0, half.sin() as f32, half.cos() as f32],
    }
}

/// The sync side of the link: fills the link thread's slots.
pub struct CrazyflieLink {
    orders: OrderSender,
    thread: Option<std::thread::JoinHandle<()>>,
    measured: [f64; 2],
}

impl CrazyflieLink {
    /// Starts the link thread for `config.uri`, sending setpoints at
    /// `rate_hz` at most; it connects in the background.
    pub fn start(config: &CrazyflieConfig, rate_hz: f64) -> anyhow::Result<Self> {
        Self::start_with(
            Arc::new(UriConnector::new(&config.uri)),
            config.timing(rate_hz),
        )
    }

    pub fn start_with(connector: Arc<dyn Connector>, timing: Timing) -> anyhow::Result<Self> {
        let (orders, rx) = channel();
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .context("starting the Crazyflie link's runtime")?;
        let thread = std::thread::Builder::new()
            .name("crazyflie-link".into())
            .spawn(move || runtime.block_on(session::run(connector, timing, rx)))
            .context("starting the Crazyflie link's thread")?;
        Ok(Self {
            orders,
            thread: Some(thread),
            measured: [0.0, 0.0],
        })
    }

    fn order(&self, order: Order) -> anyhow::Result<()> {
        Ok(self.orders.send(order)?)
    }
}

impl SetpointLink for CrazyflieLink {
    fn name(&self) -> &'static str {
        "crazyflie"
    }

    fn send(&mut self, command: &Command) -> anyhow::Result<()> {
        self.order(velocity_order(command, self.measured))
    }

    fn forward_pose(&mut self, pose: &Pose) -> anyhow::Result<()> {
        if !pose.is_tracked() {
            return Ok(()); // never feed the estimator a lost pose
        }
        self.measured = [pose.velocity[0], pose.velocity[1]];
        self.order(pose_order(pose))
    }

    fn estop(&mut self, engaged: bool) -> anyhow::Result<()> {
        self.order(Order::EStop(engaged))
    }

    /// Waits (at most 3 s) for zero, notify-setpoint-stop and the close.
    fn shutdown(&mut self) -> anyhow::Result<()> {
        let _ = self.orders.send(Order::Shutdown);
        let Some(thread) = self.thread.take() else {
            return Ok(());
        };
        let deadline = Instant::now() + Duration::from_secs(3);
        while !thread.is_finished() {
            if Instant::now() > deadline {
                anyhow::bail!("the Crazyflie link did not close within 3 s");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        thread
            .join()
            .map_err(|_| anyhow::anyhow!("the Crazyflie link thread panicked"))
    }
}

impl Drop for CrazyflieLink {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
