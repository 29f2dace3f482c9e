//! The Crazyflie link against the fake Crazyflie, on tokio's paused clock:
//! a loop runs the real control law (`decide`) on every 120 Hz pose and
//! hands its orders to the link session as `hint-radio` does; the session
//! sends at the link's 50 Hz (the newest wins); the fake decodes what
//! arrives with the firmware's layouts and models its watchdog.

use hint_radio::command::{decide, ControlConfig, Inputs, IntentInput, PoseInput};
use hint_radio::crazyflie::fake::{Event, FakeCrazyflie, FlightState, Record, Uplink};
use hint_radio::crazyflie::{
    channel, session, velocity_order, CrazyflieConfig, Order, OrderSender,
};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::time::Instant;

const MS: u64 = 1_000_000;

/// What the test's loop feeds the control law.
#[derive(Debug, Clone, Copy)]
struct World {
    /// The filter is publishing (its estimate stays fresh).
    filter_alive: bool,
    estop: bool,
}

/// The session, a 50 Hz loop in front of it, and the fake behind it.
struct Rig {
    fake: FakeCrazyflie,
    orders: OrderSender,
    world: Arc<Mutex<World>>,
    session: tokio::task::JoinHandle<()>,
    ticker: tokio::task::JoinHandle<()>,
    t0: Instant,
}

/// The link session with the default timing, connected to `fake` in memory.
fn start_session(fake: &FakeCrazyflie) -> (OrderSender, tokio::task::JoinHandle<()>) {
    let (orders, rx) = channel();
    let timing = CrazyflieConfig::default().timing(50.0);
    (
        orders,
        tokio::spawn(session::run(fake.connector(), timing, rx)),
    )
}

impl Rig {
    fn start() -> Self {
        let fake = FakeCrazyflie::new();
        let (orders, session) = start_session(&fake);
        let world = Arc::new(Mutex::new(World {
            filter_alive: true,
            estop: false,
        }));
        let t0 = Instant::now();
        let ticker = tokio::spawn(tick_loop(orders.clone(), world.clone(), t0));
        Self {
            fake,
            orders,
            world,
            session,
            ticker,
            t0,
        }
    }

    fn set(&self, f: impl FnOnce(&mut World)) {
        f(&mut self.world.lock().unwrap());
    }

    /// Time since the fake booted (the fake's record clock).
    fn now(&self) -> Duration {
        Instant::now() - self.t0
    }
}

impl Drop for Rig {
    fn drop(&mut self) {
        self.ticker.abort();
        self.session.abort();
    }
}

/// The radio's loop, as `hint_radio::service` runs it: on every pose (120
/// Hz), decide and send. The robot sits at the origin facing +x; the
/// committed goal is (1, 1).
async fn tick_loop(orders: OrderSender, world: Arc<Mutex<World>>, t0: Instant) {
    let cfg = ControlConfig::default();
    let mut every = tokio::time::interval(Duration::from_nanos(1_000_000_000 / 120));
    let mut estimate_stamp = 0;
    let mut estop = false;
    loop {
        every.tick().await;
        let now_ns = 1_000 * MS + (Instant::now() - t0).as_nanos() as u64;
        let w = *world.lock().unwrap();
        if w.filter_alive {
            estimate_stamp = now_ns - 30 * MS;
        }
        if w.estop != estop {
            estop = w.estop;
            let _ = orders.send(Order::EStop(estop));
        }
        let inputs = Inputs {
            pose: Some(PoseInput {
                stamp_ns: now_ns - 5 * MS,
                received_ns: now_ns - 5 * MS,
                position: [0.0, 0.0],
                heading: 0.0,
                tracked: true,
            }),
            intent: Some(IntentInput {
                stamp_ns: estimate_stamp,
                commitments: 1,
                goal: [1.0, 1.0],
                a: [-1.0, 0.0, 0.0, -1.0],
                seq: 1,
            }),
            push: None,
            estop,
        };
        let cmd = decide(&cfg, now_ns, &inputs);
        if orders.send(velocity_order(&cmd, [0.0, 0.0])).is_err() {
            return;
        }
    }
}

/// An external pose the fake received: when, position, quaternion, raw bytes.
type SeenPose = (Duration, [f32; 3], [f32; 4], Vec<u8>);

fn velocities(records: &[Record]) -> Vec<(Duration, [f32; 4], bool, Vec<u8>)> {
    records
        .iter()
        .filter_map(|r| match r.event {
            Event::Received {
                uplink:
                    Uplink::VelocityWorld {
                        vx,
                        vy,
                        vz,
                        yawrate_deg_s,
                    },
                accepted,
                raw,
            } => Some((
                r.at,
                [vx, vy, vz, yawrate_deg_s],
                accepted,
                raw.as_slice().to_vec(),
            )),
            _ => None,
        })
        .collect()
}

fn states(records: &[Record]) -> Vec<(Duration, FlightState)> {
    records
        .iter()
        .filter_map(|r| match r.event {
            Event::State(s) => Some((r.at, s)),
            _ => None,
        })
        .collect()
}

fn uplinks(records: &[Record]) -> Vec<Uplink> {
    records
        .iter()
        .filter_map(|r| match r.event {
            Event::Received { uplink, .. } => Some(uplink),
            _ => None,
        })
        .collect()
}

/// The bytes the firmware's velocity-world decoder reads: header (port 7,
/// channel 0), type 8, then vx, vy, vz, yawrate as little-endian f32.
fn firmware_bytes(v: [f32; 4]) -> Vec<u8> {
    let mut b = vec![0x70, 8];
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
    b
}

#[tokio::test(start_paused = true)]
async fn streams_the_lds_velocity_at_its_rate_with_the_firmware_bytes() {
    let rig = Rig::start();
    tokio::time::sleep(Duration::from_secs(2)).await;
    let records = rig.fake.records();
    assert!(
        matches!(records[0].event, Event::Connected),
        "{:?}",
        records[0]
    );
    let v = velocities(&records);
    // ẋ = A(x − x*) = (1, 1), clamped to 0.5 m/s; 45° off the heading, so
    // the yaw rate is at its 45 °/s limit.
    let each = (0.5 / 2f64.sqrt()) as f32;
    let want = firmware_bytes([each, each, 0.0, 45.0]);
    assert!(v.len() >= 95, "{} setpoints in 2 s", v.len());
    eprintln!("{} setpoints in 2 s", v.len());
    for (at, _, accepted, raw) in &v {
        assert_eq!(raw, &want, "at {at:?}");
        assert!(accepted);
    }
    let gaps: Vec<u128> = v
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).as_millis())
        .collect();
    assert!(gaps.iter().all(|&g| g == 20), "setpoint spacing {gaps:?}");
    assert!(matches!(rig.fake.state(), FlightState::Flying { .. }));
}

#[tokio::test(start_paused = true)]
async fn forwards_each_pose_to_the_estimator_at_the_mocap_rate() {
    let fake = FakeCrazyflie::new();
    let (orders, session) = start_session(&fake);
    tokio::time::sleep(Duration::from_millis(100)).await;
    let mut every = tokio::time::interval(Duration::from_nanos(1_000_000_000 / 120));
    let heading = std::f64::consts::FRAC_PI_2;
    for i in 0..120 {
        every.tick().await;
        let mut pose = hint_msgs::Pose::tracked([0.01 * i as f64, 2.0, 1.5], [0.0; 3], heading);
        pose.header.stamp_ns = 1;
        orders
            .send(hint_radio::crazyflie::pose_order(&pose))
            .unwrap();
    }
    tokio::time::sleep(Duration::from_millis(10)).await;
    let poses: Vec<SeenPose> = fake
        .records()
        .iter()
        .filter_map(|r| match r.event {
            Event::Received {
                uplink: Uplink::ExternalPose { position, quat },
                raw,
                ..
            } => Some((r.at, position, quat, raw.as_slice().to_vec())),
            _ => None,
        })
        .collect();
    assert_eq!(poses.len(), 120);
    let (_, p, q, raw) = &poses[7];
    assert_eq!(*p, [0.07f64 as f32, 2.0, 1.5]);
    // Yaw-only quaternion of ψ = 90°: (0, 0, sin 45°, cos 45°).
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert!((q[2] - h).abs() < 1e-6 && (q[3] - h).abs() < 1e-6 && q[0] == 0.0 && q[1] == 0.0);
    // Port 6, channel 1, type 8 (EXT_POSE), 7 floats: 30 bytes on the link.
    assert_eq!((raw.len(), raw[0], raw[1]), (30, 0x61, 8));
    let span = poses.last().unwrap().0 - poses[0].0;
    let rate = 119.0 / span.as_secs_f64();
    assert!((rate - 120.0).abs() < 0.5, "forwarded at {rate:.1} Hz");
    session.abort();
}

#[tokio::test(start_paused = true)]
async fn stopping_the_estimate_gives_zero_setpoints_within_the_watchdog_bound() {
    let rig = Rig::start();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let stopped_at = rig.now();
    rig.set(|w| w.filter_alive = false);
    tokio::time::sleep(Duration::from_secs(3)).await;
    let records = rig.fake.records();
    let v = velocities(&records);
    let first_zero = v
        .iter()
        .find(|(at, v, ..)| *at > stopped_at && v[..2] == [0.0, 0.0])
        .expect("zero setpoints after the estimate stopped")
        .0;
    // The estimate was 30 ms old when it stopped; it goes stale at 500 ms.
    let bound = Duration::from_millis(500 - 30 + 20);
    eprintln!(
        "zero setpoints {:?} after the estimate stopped",
        first_zero - stopped_at
    );
    assert!(
        first_zero - stopped_at <= bound,
        "zero after {:?}",
        first_zero - stopped_at
    );
    assert!(
        v.iter()
            .filter(|(at, ..)| *at >= first_zero)
            .all(|(_, v, ..)| *v == [0.0; 4]),
        "only zeros once stale"
    );
    // The stream of (zero) setpoints never stopped: the firmware never levelled out.
    assert!(
        !states(&records)
            .iter()
            .any(|(_, s)| matches!(s, FlightState::LevelOut | FlightState::WatchdogLocked)),
        "{:?}",
        states(&records)
    );
}

#[tokio::test(start_paused = true)]
async fn estop_sends_the_emergency_stop_and_blocks_setpoints() {
    let rig = Rig::start();
    tokio::time::sleep(Duration::from_millis(500)).await;
    rig.set(|w| w.estop = true);
    tokio::time::sleep(Duration::from_millis(100)).await;
    // Even a non-zero order is refused while the e-stop holds.
    rig.orders
        .send(Order::Velocity {
            v: [0.3, 0.0],
            yawrate_deg_s: 0.0,
        })
        .unwrap();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let records = rig.fake.records();
    let ups = uplinks(&records);
    let estop_at = ups
        .iter()
        .position(|u| *u == Uplink::EmergencyStop)
        .expect("the supervisor's emergency stop");
    assert_eq!(
        ups[estop_at - 2..=estop_at],
        [
            Uplink::ZERO_VELOCITY,
            Uplink::NOTIFY_STOP_NOW,
            Uplink::EmergencyStop
        ]
    );
    assert!(
        !ups[estop_at + 1..]
            .iter()
            .any(|u| matches!(u, Uplink::VelocityWorld { .. })),
        "no setpoint after the e-stop: {:?}",
        &ups[estop_at + 1..]
    );
    assert_eq!(rig.fake.state(), FlightState::EmergencyStopped);
    // Reset: setpoints flow again (the locked Crazyflie ignores them until rebooted).
    rig.set(|w| w.estop = false);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let after = velocities(&rig.fake.records()[records.len()..]);
    assert!(
        after.len() >= 8,
        "{} setpoints after the reset",
        after.len()
    );
    assert!(after.iter().all(|(_, _, accepted, _)| !accepted));
}

#[tokio::test(start_paused = true)]
async fn shutdown_sends_zero_then_notify_stop() {
    let mut rig = Rig::start();
    tokio::time::sleep(Duration::from_millis(500)).await;
    rig.ticker.abort();
    rig.orders.send(Order::Shutdown).unwrap();
    tokio::time::timeout(Duration::from_secs(3), &mut rig.session)
        .await
        .expect("the session ends after a shutdown")
        .unwrap();
    let ups = uplinks(&rig.fake.records());
    let n = ups.len();
    assert_eq!(
        ups[n - 2..],
        [Uplink::ZERO_VELOCITY, Uplink::NOTIFY_STOP_NOW]
    );
    assert_eq!(rig.fake.state(), FlightState::Stopped);
}

#[tokio::test(start_paused = true)]
async fn losing_the_link_and_getting_it_back_resumes_streaming() {
    let rig = Rig::start();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let cut_at = rig.now();
    rig.fake.cut_link();
    // 650 ms: off the backoff's attempt times (0.1, 0.3, 0.7 s after the loss).
    tokio::time::sleep(Duration::from_millis(650)).await;
    let restored_at = rig.now();
    rig.fake.restore_link();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let records = rig.fake.records();
    let connects: Vec<Duration> = records
        .iter()
        .filter(|r| r.event == Event::Connected)
        .map(|r| r.at)
        .collect();
    assert_eq!(
        connects.len(),
        2,
        "connected, then reconnected: {connects:?}"
    );
    eprintln!(
        "reconnected {:?} after the restore",
        connects[1] - restored_at
    );
    // Backoff 100, 200, 400 ms…: back within the step that spans the restore.
    assert!(
        connects[1] >= restored_at && connects[1] - restored_at <= Duration::from_millis(450),
        "reconnected at {:?}, restored at {restored_at:?}",
        connects[1]
    );
    let v = velocities(&records);
    assert!(v.iter().all(|(at, ..)| *at < cut_at || *at >= connects[1]));
    let after: Vec<_> = v.iter().filter(|(at, ..)| *at > connects[1]).collect();
    assert!(
        after.len() >= 20,
        "{} setpoints after reconnecting",
        after.len()
    );
    let gaps: Vec<u128> = after
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).as_millis())
        .collect();
    assert!(gaps.iter().all(|&g| g == 20), "{gaps:?}");
    // Silent for 0.7 s: the firmware levelled out, was never locked, and flies again.
    let s = states(&records);
    assert!(s.iter().any(|(_, s)| *s == FlightState::LevelOut), "{s:?}");
    assert!(
        !s.iter().any(|(_, s)| *s == FlightState::WatchdogLocked),
        "{s:?}"
    );
    assert!(matches!(rig.fake.state(), FlightState::Flying { .. }));
}

/// On a link slower than what the loop asks of it (25 ms a packet: 40 a
/// second, against 50 setpoints and 120 poses), each setpoint that goes out
/// is the newest, and an e-stop goes ahead of everything still waiting.
#[tokio::test(start_paused = true)]
async fn on_a_slow_link_the_newest_setpoint_goes_and_the_estop_first() {
    let fake = FakeCrazyflie::new();
    let booted = Instant::now();
    let (orders, session) = start_session(&fake);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let each = Duration::from_millis(25);
    fake.slow_link(each);
    let tick = Duration::from_nanos(1_000_000_000 / 120);
    let mut every = tokio::time::interval(tick);
    let first_tick = Instant::now();
    // 2 s of what the radio's loop does per pose: a setpoint (numbered by
    // its tick, in vx) and the pose.
    for k in 0..240u32 {
        every.tick().await;
        let v = [k as f32 * 1e-3, 0.0];
        orders
            .send(Order::Velocity {
                v,
                yawrate_deg_s: 0.0,
            })
            .unwrap();
        let pose = hint_msgs::Pose::tracked([0.0, 0.0, 1.0], [0.0; 3], 0.0);
        orders
            .send(hint_radio::crazyflie::pose_order(&pose))
            .unwrap();
    }
    let asked = Instant::now() - booted;
    orders.send(Order::EStop(true)).unwrap();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let records = fake.records();
    let estop = records
        .iter()
        .find(|r| r.is_received(Uplink::EmergencyStop))
        .expect("the emergency stop")
        .at;
    // The loop's setpoints (the e-stop's own zero velocity excluded).
    let v: Vec<_> = velocities(&records)
        .into_iter()
        .filter(|(at, ..)| *at > first_tick - booted && *at < asked)
        .collect();
    // The library holds at most one setpoint, one pose and one ping, so a
    // setpoint leaves within three packets of being taken, as the newest.
    let ages: Vec<Duration> = v
        .iter()
        .map(|(at, x, ..)| {
            let k = (x[0] * 1e3).round() as u32;
            *at - (first_tick - booted + tick * k)
        })
        .collect();
    eprintln!(
        "{} setpoints in 2 s on the slow link, oldest {:?} at arrival",
        v.len(),
        ages.iter().max()
    );
    assert!(v.len() >= 20, "{} setpoints in 2 s", v.len());
    assert!(
        ages.iter().all(|a| *a <= tick + 3 * each),
        "setpoints arrived this old: {ages:?}"
    );
    // Ahead of it at most the three queued packets, then zero, notify-stop, itself.
    eprintln!("emergency stop {:?} after it was asked for", estop - asked);
    assert!(estop - asked <= 6 * each, "{:?}", estop - asked);
    assert_eq!(
        records
            .iter()
            .filter(|r| r.event == Event::Connected)
            .count(),
        1,
        "the slow link was never taken for lost"
    );
    session.abort();
}

/// Real time from here on: sockets and USB do not run on a paused clock.
#[tokio::test]
async fn the_udp_link_streams_to_the_fake_on_loopback() {
    let fake = FakeCrazyflie::new();
    let addr = fake
        .serve_udp("127.0.0.1:0".parse().unwrap())
        .await
        .unwrap();
    let connector = Arc::new(hint_radio::crazyflie::connect::UriConnector::new(&format!(
        "udp://{addr}"
    )));
    let (orders, rx) = channel();
    let session = tokio::spawn(session::run(
        connector,
        CrazyflieConfig::default().timing(50.0),
        rx,
    ));
    let deadline = Instant::now() + Duration::from_secs(10);
    while !fake.records().iter().any(|r| r.event == Event::Connected) {
        assert!(Instant::now() < deadline, "no handshake over udp");
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    for _ in 0..10 {
        orders
            .send(Order::Velocity {
                v: [0.25, -0.5],
                yawrate_deg_s: 10.0,
            })
            .unwrap();
        // Slower than the link's 50 Hz, so none replaces another in its slot.
        tokio::time::sleep(Duration::from_millis(40)).await;
    }
    orders.send(Order::Shutdown).unwrap();
    tokio::time::timeout(Duration::from_secs(3), session)
        .await
        .expect("closes")
        .unwrap();
    let records = fake.records();
    let v = velocities(&records);
    let want = firmware_bytes([0.25, -0.5, 0.0, 10.0]);
    assert_eq!(v.iter().filter(|(.., raw)| *raw == want).count(), 10);
    let ups = uplinks(&records);
    assert_eq!(ups[ups.len() - 1], Uplink::NOTIFY_STOP_NOW);
}

#[tokio::test]
async fn a_machine_without_a_radio_gets_a_clear_error_not_a_panic() {
    use hint_radio::crazyflie::connect::{connect, ConnectError, UriConnector};
    let connector = Arc::new(UriConnector::new("radio://0/80/2M/E7E7E7E7E7"));
    let e = connect(connector, Duration::from_secs(5))
        .await
        .err()
        .expect("no Crazyradio on a test machine");
    // Without USB at all (as here) rusb panics: caught, and named.
    assert!(
        matches!(e, ConnectError::NoRadio(_) | ConnectError::UsbPanicked(_)),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("no radio: radio://0/80/2M/E7E7E7E7E7"),
        "{e}"
    );
}

#[tokio::test]
async fn a_crazyflie_answering_garbage_is_a_connect_error_not_a_crash() {
    use hint_radio::crazyflie::connect::{connect, ConnectError, UriConnector};
    // Answers every packet with a bare header on its port and channel: the
    // library's handshake indexes past the end (a panic inside its task).
    let socket = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = socket.local_addr().unwrap();
    tokio::spawn(async move {
        let mut buf = [0u8; 64];
        while let Ok((n, from)) = socket.recv_from(&mut buf).await {
            if n > 0 {
                let _ = socket.send_to(&buf[..1], from).await;
            }
        }
    });
    let connector = Arc::new(UriConnector::new(&format!("udp://{addr}")));
    let e = connect(connector, Duration::from_secs(2))
        .await
        .err()
        .expect("garbage is no Crazyflie");
    assert!(matches!(e, ConnectError::Handshake(_)), "{e}");
}
