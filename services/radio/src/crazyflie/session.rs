//! The link's async side, on the link's own thread: connect, stream what
//! the 50 Hz loop orders, watch the link, reconnect with backoff when it is
//! lost. The loop only ever queues orders, so it never waits on the radio.

use super::backoff::Backoff;
use super::connect::{connect, ConnectError, Connector};
use crazyflie_lib::Crazyflie;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, oneshot};
use tracing::{error, info, warn};

/// What the loop asks of the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// One tick's world-frame velocity (m/s) and yaw rate (deg/s, as the
    /// firmware takes it); vz is always 0 (the blimp holds its altitude).
    Velocity { v: [f32; 2], yawrate_deg_s: f32 },
    /// A mocap pose for the Crazyflie's estimator (m; quaternion qx, qy, qz, qw).
    Pose { position: [f32; 3], quat: [f32; 4] },
    /// The e-stop engaged (true) or released.
    EStop(bool),
    /// Zero, notify-setpoint-stop, close.
    Shutdown,
}

/// The link's timing (from the `[crazyflie]` config).
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    pub connect_timeout: Duration,
    /// A liveness ping (the link echo) this often…
    pub ping_period: Duration,
    /// …unanswered this long: the link is lost.
    pub link_timeout: Duration,
    pub reconnect_min: Duration,
    pub reconnect_max: Duration,
}

enum End {
    Shutdown,
    Lost(String),
}

/// State that outlives a connection.
struct Wanted {
    estop: bool,
}

/// Runs until `Order::Shutdown` (or the sender is dropped).
pub async fn run(
    connector: Arc<dyn Connector>,
    timing: Timing,
    mut orders: mpsc::UnboundedReceiver<Order>,
) {
    let uri = connector.describe();
    let mut wanted = Wanted { estop: false };
    let mut backoff = Backoff::new(timing.reconnect_min, timing.reconnect_max);
    let mut failures = 0u64;
    loop {
        let attempt = connect(connector.clone(), timing.connect_timeout);
        let Some(connected) = serve_offline(attempt, &mut orders, &mut wanted).await else {
            info!(%uri, "crazyflie link: shut down while not connected (nothing to stop)");
            return;
        };
        match connected {
            Ok(cf) => {
                failures = 0;
                backoff.reset();
                info!(%uri, estop = wanted.estop, "crazyflie connected");
                let cf = Arc::new(cf);
                let end = stream(&cf, &timing, &mut orders, &mut wanted).await;
                let _ = tokio::time::timeout(Duration::from_secs(1), cf.disconnect()).await;
                match end {
                    End::Shutdown => {
                        info!(%uri, "crazyflie link closed");
                        return;
                    }
                    End::Lost(reason) => warn!(%uri, %reason, "crazyflie link lost"),
                }
            }
            Err(e @ ConnectError::UsbPanicked(_)) => {
                error!(%uri, error = %e, "crazyflie link: no radio; setpoints go nowhere until hint-radio is restarted");
                // Nothing to retry: serve orders until the shutdown.
                let _ = serve_offline(std::future::pending::<()>(), &mut orders, &mut wanted).await;
                info!(%uri, "crazyflie link: shut down while not connected (nothing to stop)");
                return;
            }
            Err(e) => {
                failures += 1;
                // The first failure in full, then a reminder now and then.
                if failures == 1 || failures.is_multiple_of(20) {
                    if matches!(e, ConnectError::NoRadio(_)) {
                        error!(%uri, error = %e, attempts = failures, "crazyflie link: no radio");
                    } else {
                        warn!(%uri, error = %e, attempts = failures, "crazyflie link: connect failed");
                    }
                }
            }
        }
        let delay = backoff.next_delay();
        if failures <= 1 {
            info!(%uri, ?delay, "crazyflie link: reconnecting");
        }
        if serve_offline(tokio::time::sleep(delay), &mut orders, &mut wanted)
            .await
            .is_none()
        {
            info!(%uri, "crazyflie link: shut down while not connected (nothing to stop)");
            return;
        }
    }
}

/// Awaits `work` while keeping up with orders that arrive meanwhile (no link:
/// setpoints and poses are dropped, the e-stop is remembered). None: shut down.
async fn serve_offline<F: std::future::Future>(
    work: F,
    orders: &mut mpsc::UnboundedReceiver<Order>,
    wanted: &mut Wanted,
) -> Option<F::Output> {
    tokio::pin!(work);
    loop {
        tokio::select! {
            done = &mut work => return Some(done),
            order = orders.recv() => match order {
                None | Some(Order::Shutdown) => return None,
                Some(Order::EStop(engaged)) => wanted.estop = engaged,
                Some(_) => {}
            },
        }
    }
}

async fn stream(
    cf: &Arc<Crazyflie>,
    timing: &Timing,
    orders: &mut mpsc::UnboundedReceiver<Order>,
    wanted: &mut Wanted,
) -> End {
    if wanted.estop {
        // Reconnected while the e-stop holds: make sure the Crazyflie knows.
        if let Err(e) = engage_estop(cf).await {
            return End::Lost(format!("sending the emergency stop: {e}"));
        }
    }
    let (lost_tx, mut lost) = oneshot::channel();
    let liveness = tokio::spawn(watch_link(cf.clone(), *timing, lost_tx));
    let end = loop {
        let order = tokio::select! {
            order = orders.recv() => order,
            reason = &mut lost => break End::Lost(reason.unwrap_or_else(|_| "liveness check ended".into())),
        };
        let sent = match order {
            Some(Order::Velocity { v, yawrate_deg_s }) if !wanted.estop => {
                cf.commander
                    .setpoint_velocity_world(v[0], v[1], 0.0, yawrate_deg_s)
                    .await
            }
            // The e-stop refuses setpoints until it is reset.
            Some(Order::Velocity { .. }) => Ok(()),
            Some(Order::Pose { position, quat }) => {
                cf.localization
                    .external_pose
                    .send_external_pose(position, quat)
                    .await
            }
            Some(Order::EStop(true)) => {
                wanted.estop = true;
                engage_estop(cf).await
            }
            Some(Order::EStop(false)) => {
                wanted.estop = false;
                warn!("e-stop reset: setpoints flow again (a Crazyflie that got the emergency stop stays locked until it is rebooted)");
                Ok(())
            }
            None | Some(Order::Shutdown) => {
                liveness.abort();
                stop_stream(cf, timing).await;
                break End::Shutdown;
            }
        };
        if let Err(e) = sent {
            break End::Lost(format!("send failed: {e}"));
        }
    };
    liveness.abort();
    end
}

/// Zero velocity, then notify-setpoint-stop, then wait until both went out
/// (a link echo behind them), so nothing is left in the queue at close.
async fn stop_stream(cf: &Crazyflie, timing: &Timing) {
    let sent = async {
        cf.commander
            .setpoint_velocity_world(0.0, 0.0, 0.0, 0.0)
            .await?;
        cf.commander.notify_setpoint_stop(0).await
    }
    .await;
    let flushed = tokio::time::timeout(timing.link_timeout, cf.link_service.ping()).await;
    match (sent, flushed) {
        (Ok(()), Ok(Ok(_))) => info!("crazyflie: zero velocity and notify-setpoint-stop sent"),
        (sent, flushed) => warn!(
            ?sent,
            flushed = flushed.is_ok_and(|f| f.is_ok()),
            "crazyflie: could not confirm the stop went out"
        ),
    }
}

async fn engage_estop(cf: &Crazyflie) -> crazyflie_lib::Result<()> {
    cf.commander
        .setpoint_velocity_world(0.0, 0.0, 0.0, 0.0)
        .await?;
    cf.commander.notify_setpoint_stop(0).await?;
    cf.supervisor.send_emergency_stop().await?;
    warn!("crazyflie: e-stop sent (zero velocity, notify-setpoint-stop, the supervisor's emergency stop); setpoints refused until reset");
    Ok(())
}

/// Pings (the link echo) every `ping_period`; reports the link lost when an
/// answer takes longer than `link_timeout`.
async fn watch_link(cf: Arc<Crazyflie>, timing: Timing, lost: oneshot::Sender<String>) {
    let mut every = tokio::time::interval(timing.ping_period);
    every.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        every.tick().await;
        match tokio::time::timeout(timing.link_timeout, cf.link_service.ping()).await {
            Ok(Ok(_)) => {}
            Ok(Err(e)) => {
                let _ = lost.send(format!("link echo failed: {e}"));
                return;
            }
            Err(_) => {
                let _ = lost.send(format!("no link echo within {:?}", timing.link_timeout));
                return;
            }
        }
    }
}
