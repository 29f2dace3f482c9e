//! From the radio's loop to the link thread: the newest setpoint and the
//! newest pose each in a slot of one (a new one replaces the old, so a slow
//! link never works through a backlog), and the e-stop and the shutdown on
//! a lane of their own that the session serves before anything else.

use tokio::sync::{mpsc, watch};

/// What the loop asks of the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// A world-frame velocity (m/s) and yaw rate (deg/s, as the firmware
    /// takes it); vz is always 0 (the blimp holds its altitude).
    Velocity { v: [f32; 2], yawrate_deg_s: f32 },
    /// A mocap pose for the Crazyflie's estimator (m; quaternion qx, qy, qz, qw).
    Pose { position: [f32; 3], quat: [f32; 4] },
    /// The e-stop engaged (true) or released.
    EStop(bool),
    /// Zero, notify-setpoint-stop, close.
    Shutdown,
}

/// The orders that must not wait: served first, in order, never dropped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Urgent {
    EStop(bool),
    Shutdown,
}

pub type Velocity = ([f32; 2], f32);
pub type PoseFix = ([f32; 3], [f32; 4]);

/// The loop's side (cheap to clone; every call returns at once).
#[derive(Clone)]
pub struct OrderSender {
    velocity: std::sync::Arc<watch::Sender<Option<Velocity>>>,
    pose: std::sync::Arc<watch::Sender<Option<PoseFix>>>,
    urgent: mpsc::UnboundedSender<Urgent>,
}

/// The link thread has ended: nobody takes orders.
#[derive(Debug, thiserror::Error)]
#[error("the Crazyflie link thread has ended")]
pub struct LinkEnded;

impl OrderSender {
    pub fn send(&self, order: Order) -> Result<(), LinkEnded> {
        if self.urgent.is_closed() {
            return Err(LinkEnded);
        }
        match order {
            Order::Velocity { v, yawrate_deg_s } => {
                self.velocity.send_replace(Some((v, yawrate_deg_s)));
            }
            Order::Pose { position, quat } => {
                self.pose.send_replace(Some((position, quat)));
            }
            Order::EStop(engaged) => self
                .urgent
                .send(Urgent::EStop(engaged))
                .map_err(|_| LinkEnded)?,
            Order::Shutdown => self.urgent.send(Urgent::Shutdown).map_err(|_| LinkEnded)?,
        }
        Ok(())
    }
}

/// The link thread's side.
pub struct OrderReceiver {
    pub(crate) velocity: watch::Receiver<Option<Velocity>>,
    pub(crate) pose: watch::Receiver<Option<PoseFix>>,
    pub(crate) urgent: mpsc::UnboundedReceiver<Urgent>,
}

/// A new pair of slots and lane.
pub fn channel() -> (OrderSender, OrderReceiver) {
    let (velocity_tx, velocity) = watch::channel(None);
    let (pose_tx, pose) = watch::channel(None);
    let (urgent_tx, urgent) = mpsc::unbounded_channel();
    (
        OrderSender {
            velocity: std::sync::Arc::new(velocity_tx),
            pose: std::sync::Arc::new(pose_tx),
            urgent: urgent_tx,
        },
        OrderReceiver {
            velocity,
            pose,
            urgent,
        },
    )
}
