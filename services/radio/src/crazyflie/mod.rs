//! The Crazyflie link (`link = "crazyflie"`): crazyflie-lib 0.8 over a
//! Crazyradio (`radio://`), USB (`usb://`) or UDP (`udp://host:port`, a
//! software-in-the-loop Crazyflie). tokio stays in here: the link runs a
//! runtime on a thread of its own ([`session`]) and the sync 50 Hz loop
//! hands it orders over a channel, never waiting for the radio.

pub mod backoff;
pub mod connect;
pub mod fake;
pub mod session;
pub mod udp;
pub mod usb_panics;

use crate::command::Command;
use crate::link::SetpointLink;
use anyhow::Context;
use connect::{Connector, UriConnector};
use hint_msgs::Pose;
use serde::{Deserialize, Serialize};
pub use session::{Order, Timing};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// The `[crazyflie]` table of the radio config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrazyflieConfig {
    /// `radio://0/80/2M/E7E7E7E7E7`, `usb://0` or `udp://127.0.0.1:19850`.
    pub uri: String,
    /// Link open plus crazyflie-lib's handshake (ms).
    pub connect_timeout_ms: u64,
    /// A liveness ping (the link echo) this often (ms)…
    pub ping_period_ms: u64,
    /// …unanswered this long: the link is lost (ms).
    pub link_timeout_ms: u64,
    /// Reconnect backoff: the first delay, doubling up to the last (ms).
    pub reconnect_min_ms: u64,
    pub reconnect_max_ms: u64,
}

impl Default for CrazyflieConfig {
    fn default() -> Self {
        Self {
            uri: "radio://0/80/2M/E7E7E7E7E7".into(),
            connect_timeout_ms: 5000,
            ping_period_ms: 200,
            link_timeout_ms: 300,
            reconnect_min_ms: 100,
            reconnect_max_ms: 2000,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CrazyflieConfigError {
    #[error("`crazyflie.uri` = {0:?}: expected radio://N/CHANNEL/RATE/ADDRESS, usb://N or udp://HOST:PORT")]
    Uri(String),
    #[error(transparent)]
    Range(#[from] hint_runtime::OutOfRange),
}

impl CrazyflieConfig {
    pub fn validate(&self) -> Result<(), CrazyflieConfigError> {
        let scheme_ok = ["radio://", "usb://", "udp://"]
            .iter()
            .any(|s| self.uri.starts_with(s));
        let udp_ok = self.uri.strip_prefix("udp://").is_none_or(|hp| {
            hp.rsplit_once(':')
                .is_some_and(|(_, p)| p.parse::<u16>().is_ok())
        });
        if !(scheme_ok && udp_ok) {
            return Err(CrazyflieConfigError::Uri(self.uri.clone()));
        }
        let ms = |v: u64| v as f64;
        hint_runtime::check_ranges(&[
            (
                "crazyflie.connect_timeout_ms",
                ms(self.connect_timeout_ms),
                self.connect_timeout_ms >= 100,
                ">= 100",
            ),
            (
                "crazyflie.ping_period_ms",
                ms(self.ping_period_ms),
                self.ping_period_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.link_timeout_ms",
                ms(self.link_timeout_ms),
                self.link_timeout_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.reconnect_min_ms",
                ms(self.reconnect_min_ms),
                self.reconnect_min_ms > 0,
                "> 0",
            ),
            (
                "crazyflie.reconnect_max_ms",
                ms(self.reconnect_max_ms),
                self.reconnect_max_ms >= self.reconnect_min_ms,
                ">= reconnect_min_ms",
            ),
        ])?;
        Ok(())
    }

    pub fn timing(&self) -> Timing {
        let ms = Duration::from_millis;
        Timing {
            connect_timeout: ms(self.connect_timeout_ms),
            ping_period: ms(self.ping_period_ms),
            link_timeout: ms(self.link_timeout_ms),
            reconnect_min: ms(self.reconnect_min_ms),
            reconnect_max: ms(self.reconnect_max_ms),
        }
    }
}

/// What a tick's command becomes on the Crazyflie. Coasting (no velocity)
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

/// The sync side of the link: queues orders for the link thread.
pub struct CrazyflieLink {
    orders: mpsc::UnboundedSender<Order>,
    thread: Option<std::thread::JoinHandle<()>>,
    measured: [f64; 2],
}

impl CrazyflieLink {
    /// Starts the link thread for `config.uri`; it connects in the background.
    pub fn start(config: &CrazyflieConfig) -> anyhow::Result<Self> {
        Self::start_with(Arc::new(UriConnector::new(&config.uri)), config.timing())
    }

    pub fn start_with(connector: Arc<dyn Connector>, timing: Timing) -> anyhow::Result<Self> {
        let (orders, rx) = mpsc::unbounded_channel();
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
        self.orders
            .send(order)
            .map_err(|_| anyhow::anyhow!("the Crazyflie link thread has ended"))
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
