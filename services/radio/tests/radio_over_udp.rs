//! The real `hint-radio` binary on the bus, with `link = "crazyflie"` and the
//! fake Crazyflie served on loopback `udp://`: a pose and estimate publisher
//! stands in for mocap and the filter. It streams the LDS velocity at 50 Hz
//! with the firmware's bytes, forwards every pose, obeys `hint-radio estop`,
//! and on SIGTERM sends zero, then notify-setpoint-stop.

use crate::support;

use hint_bus::{Domain, DOMAIN_ENV};
use hint_radio::crazyflie::fake::{Event, FakeCrazyflie, Record, Uplink};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::{publish_world, run_estop, wait_for, Cleanup};

fn velocities_after(records: &[Record], from: Duration) -> Vec<(Duration, Vec<u8>, bool)> {
    records
        .iter()
        .filter(|r| r.at >= from)
        .filter_map(|r| match r.event {
            Event::Received {
                uplink: Uplink::VelocityWorld { .. },
                raw,
                accepted,
            } => Some((r.at, raw.as_slice().to_vec(), accepted)),
            _ => None,
        })
        .collect()
}

#[test]
fn the_radio_binary_flies_the_fake_crazyflie_over_udp() {
    let fake = FakeCrazyflie::new();
    let addr = fake
        .serve_udp_in_background("127.0.0.1:0".parse().unwrap())
        .unwrap();
    let domain = Domain::new(&format!("t{}_radio_udp", std::process::id())).unwrap();
    let config = std::env::temp_dir().join(format!("hint-radio-udp-{}.toml", std::process::id()));
    std::fs::write(
        &config,
        format!("link = \"crazyflie\"\n\n[crazyflie]\nuri = \"udp://{addr}\"\n"),
    )
    .unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let world = publish_world(domain.clone(), stop.clone());
    let child = Command::new(env!("CARGO_BIN_EXE_hint-radio"))
        .args(["run", "--config"])
        .arg(&config)
        .env(DOMAIN_ENV, domain.name())
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting hint-radio");
    let mut run = Cleanup {
        child,
        stop_world: stop,
        world: Some(world),
        domain: domain.clone(),
        scratch: config.clone(),
    };
    let log = Arc::new(Mutex::new(String::new()));
    {
        let log = log.clone();
        let stderr = run.child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                eprintln!("hint-radio: {line}");
                log.lock().unwrap().push_str(&(line + "\n"));
            }
        });
    }

    // Streaming: once connected, 50 Hz of the LDS velocity with the firmware's
    // bytes (loose bounds: CI shares two cores; the exact rate is the paused-clock test's).
    wait_for("the connect handshake", Duration::from_secs(20), || {
        fake.records().iter().any(|r| r.event == Event::Connected)
    });
    let connected = fake
        .records()
        .iter()
        .find(|r| r.event == Event::Connected)
        .unwrap()
        .at;
    std::thread::sleep(Duration::from_millis(2000));
    let window = (
        connected + Duration::from_millis(500),
        connected + Duration::from_millis(1500),
    );
    let records = fake.records();
    let v: Vec<_> = velocities_after(&records, window.0)
        .into_iter()
        .filter(|(at, ..)| *at < window.1)
        .collect();
    eprintln!("{} setpoints in 1 s", v.len());
    assert!((40..=55).contains(&v.len()), "{} setpoints in 1 s", v.len());
    let each = (0.5 / 2f64.sqrt()) as f32;
    let mut want = vec![0x70, 8];
    for x in [each, each, 0.0, 45.0] {
        want.extend_from_slice(&x.to_le_bytes());
    }
    assert!(
        v.iter().all(|(_, raw, ok)| *raw == want && *ok),
        "{:?}",
        v[0]
    );
    let poses = records
        .iter()
        .filter(|r| r.at >= window.0 && r.at < window.1)
        .filter(|r| {
            matches!(
                r.event,
                Event::Received {
                    uplink: Uplink::ExternalPose { .. },
                    ..
                }
            )
        })
        .count();
    eprintln!("{poses} poses forwarded in 1 s");
    assert!(
        (90..=130).contains(&poses),
        "{poses} poses forwarded in 1 s"
    );

    // E-stop from the command line: zero, notify-stop, emergency stop; no setpoints.
    run_estop(&domain, false, &[]);
    wait_for("the emergency stop", Duration::from_secs(5), || {
        fake.records()
            .iter()
            .any(|r| r.is_received(Uplink::EmergencyStop))
    });
    let records = fake.records();
    let at = records
        .iter()
        .find(|r| r.is_received(Uplink::EmergencyStop))
        .unwrap()
        .at;
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        velocities_after(&fake.records(), at + Duration::from_millis(1)).is_empty(),
        "setpoints after the e-stop"
    );
    run_estop(&domain, true, &[]);
    std::thread::sleep(Duration::from_millis(500));

    // SIGTERM: zero velocity, then notify-setpoint-stop, then a clean exit.
    unsafe { libc::kill(run.child.id() as i32, libc::SIGTERM) };
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(s) = run.child.try_wait().unwrap() {
            break s;
        }
        assert!(
            Instant::now() < deadline,
            "hint-radio did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    run.stop_world();
    assert_eq!(status.code(), Some(0), "clean stop on SIGTERM");
    let ups: Vec<Uplink> = fake
        .records()
        .iter()
        .filter_map(|r| match r.event {
            Event::Received { uplink, .. } => Some(uplink),
            _ => None,
        })
        .collect();
    let n = ups.len();
    assert_eq!(
        ups[n - 2..],
        [Uplink::ZERO_VELOCITY, Uplink::NOTIFY_STOP_NOW]
    );
    let log = log.lock().unwrap().clone();
    for line in [
        "crazyflie connected",
        "e-stop sent",
        "e-stop reset",
        "notify-setpoint-stop sent",
    ] {
        assert!(log.contains(line), "log lacks {line:?}");
    }
    drop(run);
    assert!(
        hint_bus::stale_files(&domain).is_empty(),
        "nothing of the test's domain left in shared memory"
    );
}
