//! The link's async side, on the link's own thread: connect, stream what
//! the loop orders, watch the link, reconnect with backoff when it is lost.
//! The loop only ever fills slots ([`super::orders`]), so it never waits on
//! the radio. Setpoints go out at most once per `setpoint_period`, each the
//! newest, and only once the previous one has left ([`super::meter`]); an
//! e-stop is served before anything else.

use super::backoff::Backoff;
use super::connect::{connect, ConnectError, Connector};
use super::meter::{Handed, Meter, LOCALIZATION_PORT, SETPOINT_PORT};
use super::orders::{OrderReceiver, PoseFix, Urgent, Velocity};
use super::Timing;
use crazyflie_lib::Crazyflie;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{oneshot, watch};
use tokio::time::Instant;
use tracing::{error, info, warn};

enum End {
    Shutdown,
    Lost(String),
}

/// State that outlives a connection.
struct Wanted {
    estop: bool,
}

/// Runs until `Order::Shutdown` (or the sender is dropped).
pub async fn run(connector: Arc<dyn Connector>, timing: Timing, mut orders: OrderReceiver) {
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
            Ok((cf, meter)) => {
                failures = 0;
                backoff.reset();
                info!(%uri, estop = wanted.estop, "crazyflie connected");
                let cf = Arc::new(cf);
                let end = stream(&cf, meter, &timing, &mut orders, &mut wanted).await;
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

/// Awaits `work` while keeping up with the urgent lane (no link: the
/// e-stop is remembered; setpoints and poses wait in their slots, replaced
/// by newer ones). None: shut down.
async fn serve_offline<F: std::future::Future>(
    work: F,
    orders: &mut OrderReceiver,
    wanted: &mut Wanted,
) -> Option<F::Output> {
    tokio::pin!(work);
    loop {
        tokio::select! {
            done = &mut work => return Some(done),
            order = orders.urgent.recv() => match order {
                None | Some(Urgent::Shutdown) => return None,
                Some(Urgent::EStop(engaged)) => wanted.estop = engaged,
            },
        }
    }
}

/// What woke the stream.
enum Next {
    Urgent(Option<Urgent>),
    Lost(String),
    Setpoint(Result<Option<Velocity>, String>),
    Pose(Result<Option<PoseFix>, String>),
}

/// Waits until `port` has sent `handed` packets (what the library still
/// holds has left), then takes the slot's newest value. A link that keeps a
/// packet longer than `link_timeout` is lost. Cancel-safe: nothing is taken
/// from the slot until the very end.
async fn when_sent<T: Copy>(
    slot: &mut watch::Receiver<Option<T>>,
    meter: &mut Meter,
    port: u8,
    handed: u64,
    link_timeout: Duration,
) -> Result<Option<T>, String> {
    match tokio::time::timeout(link_timeout, meter.sent_at_least(port, handed)).await {
        Ok(true) => {}
        Ok(false) => return Err("the link closed".into()),
        Err(_) => {
            return Err(format!(
                "a packet took longer than {link_timeout:?} to go out"
            ))
        }
    }
    if slot.changed().await.is_err() {
        return Ok(None);
    }
    let newest = *slot.borrow_and_update();
    Ok(newest)
}

async fn stream(
    cf: &Arc<Crazyflie>,
    meter: Meter,
    timing: &Timing,
    orders: &mut OrderReceiver,
    wanted: &mut Wanted,
) -> End {
    let mut handed = Handed::default();
    if wanted.estop {
        // Reconnected while the e-stop holds: make sure the Crazyflie knows.
        if let Err(e) = engage_estop(cf, &mut handed).await {
            return End::Lost(format!("sending the emergency stop: {e}"));
        }
    }
    let (lost_tx, mut lost) = oneshot::channel();
    let liveness = tokio::spawn(watch_link(cf.clone(), *timing, lost_tx));
    let (mut setpoint_meter, mut pose_meter) = (meter.clone(), meter);
    let mut due = Instant::now();
    let timeout = timing.link_timeout;
    let end = loop {
        let setpoint = async {
            tokio::time::sleep_until(due).await;
            let n = handed.on(SETPOINT_PORT);
            when_sent(
                &mut orders.velocity,
                &mut setpoint_meter,
                SETPOINT_PORT,
                n,
                timeout,
            )
            .await
        };
        let n_poses = handed.on(LOCALIZATION_PORT);
        let pose = when_sent(
            &mut orders.pose,
            &mut pose_meter,
            LOCALIZATION_PORT,
            n_poses,
            timeout,
        );
        // `biased`: the urgent lane first, then a lost link, then the slots.
        let next = tokio::select! {
            biased;
            order = orders.urgent.recv() => Next::Urgent(order),
            reason = &mut lost => Next::Lost(reason.unwrap_or_else(|_| "liveness check ended".into())),
            v = setpoint => Next::Setpoint(v),
            p = pose => Next::Pose(p),
        };
        let sent = match next {
            Next::Urgent(Some(Urgent::EStop(true))) => {
                wanted.estop = true;
                engage_estop(cf, &mut handed).await
            }
            Next::Urgent(Some(Urgent::EStop(false))) => {
                wanted.estop = false;
                warn!("e-stop reset: setpoints flow again (a Crazyflie that got the emergency stop stays locked until it is rebooted)");
                Ok(())
            }
            Next::Urgent(None | Some(Urgent::Shutdown)) => {
                liveness.abort();
                stop_stream(cf, timing).await;
                break End::Shutdown;
            }
            Next::Lost(reason) | Next::Setpoint(Err(reason)) | Next::Pose(Err(reason)) => {
                break End::Lost(reason)
            }
            // The loop's side is gone: the urgent lane says so next.
            Next::Setpoint(Ok(None)) | Next::Pose(Ok(None)) => Ok(()),
            // The e-stop refuses setpoints until it is reset.
            Next::Setpoint(Ok(Some(_))) if wanted.estop => Ok(()),
            Next::Setpoint(Ok(Some((v, yawrate_deg_s)))) => {
                due = Instant::now() + timing.setpoint_period;
                handed.add(SETPOINT_PORT, 1);
                cf.commander
                    .setpoint_velocity_world(v[0], v[1], 0.0, yawrate_deg_s)
                    .await
            }
            Next::Pose(Ok(Some((position, quat)))) => {
                handed.add(LOCALIZATION_PORT, 1);
                cf.localization
                    .external_pose
                    .send_external_pose(position, quat)
                    .await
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

async fn engage_estop(cf: &Crazyflie, handed: &mut Handed) -> crazyflie_lib::Result<()> {
    handed.add(SETPOINT_PORT, 2); // zero velocity, notify-setpoint-stop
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
