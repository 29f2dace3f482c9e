//! The real `hint-radio` binary (sim link) with `--estop-latch`: an e-stop
//! engaged from the command line survives kill -9 and a restart of the radio
//! (the command's publisher has long left, so only the latch remembers), and
//! only `hint-radio estop --reset` lets it fly again. The command given the
//! same file engages a radio that is down when the e-stop is pressed.

use crate::support;

use hint_bus::{Bus, BusConfig, Domain, TopicSubscriber, DOMAIN_ENV};
use hint_msgs::{topics, Setpoint, SetpointMode};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};
use support::{publish_world, run_estop, wait_for, Cleanup};

fn start_radio(domain: &Domain, latch: &Path, log: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hint-radio"))
        .arg("run")
        .arg("--estop-latch")
        .arg(latch)
        .env(DOMAIN_ENV, domain.name())
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .expect("starting hint-radio")
}

/// The modes of the setpoints that arrive within `window`.
fn modes_for(setpoints: &TopicSubscriber<Setpoint>, window: Duration) -> Vec<SetpointMode> {
    let until = Instant::now() + window;
    let mut modes = Vec::new();
    while Instant::now() < until {
        while let Some(s) = setpoints.receive().unwrap() {
            modes.push(s.mode().unwrap());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    modes
}

fn wait_mode(setpoints: &TopicSubscriber<Setpoint>, mode: SetpointMode) {
    wait_for(
        &format!("a {mode:?} setpoint"),
        Duration::from_secs(20),
        || std::iter::from_fn(|| setpoints.receive().unwrap()).any(|s| s.mode() == Ok(mode)),
    );
}

/// After a restart: wait for the new radio's first setpoint, then every
/// setpoint of the next second must be an e-stop (none streams, not one).
fn assert_comes_back_stopped(setpoints: &TopicSubscriber<Setpoint>, what: &str) {
    wait_for(
        "the restarted radio's first setpoint",
        Duration::from_secs(20),
        || setpoints.receive().unwrap().is_some(),
    );
    let modes = modes_for(setpoints, Duration::from_secs(1));
    assert!(
        modes.len() >= 20,
        "{what}: {} setpoints in 1 s",
        modes.len()
    );
    assert!(
        modes.iter().all(|m| *m == SetpointMode::EStop),
        "{what}: the restarted radio did not stay stopped: {modes:?}"
    );
}

#[test]
fn an_engaged_estop_survives_a_radio_restart_until_reset() {
    let domain = Domain::new(&format!("t{}_radio_latch", std::process::id())).unwrap();
    let dir = std::env::temp_dir().join(format!("hint-radio-latch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let latch = dir.join("radio-one.estop");
    let stop = Arc::new(AtomicBool::new(false));
    let world = publish_world(domain.clone(), stop.clone());
    let mut run = Cleanup {
        child: start_radio(&domain, &latch, &dir.join("radio-1.log")),
        stop_world: stop,
        world: Some(world),
        domain: domain.clone(),
        scratch: dir.clone(),
    };
    let bus = Bus::open(&BusConfig::with_fixed_domain("test-probe", &domain)).unwrap();
    let setpoints = bus.subscriber(&topics::SETPOINT).unwrap();
    wait_mode(&setpoints, SetpointMode::Streaming);

    // Engaged from the command line (no latch given there): the radio latches it.
    run_estop(&domain, false, &[]);
    wait_mode(&setpoints, SetpointMode::EStop);
    wait_for("the latch file", Duration::from_secs(5), || latch.exists());

    // kill -9 long after the command left: the successor comes back stopped.
    run.kill_radio();
    std::thread::sleep(Duration::from_millis(500));
    while setpoints.receive().unwrap().is_some() {}
    run.child = start_radio(&domain, &latch, &dir.join("radio-2.log"));
    assert_comes_back_stopped(&setpoints, "after kill -9");
    let log = std::fs::read_to_string(dir.join("radio-2.log")).unwrap();
    assert!(
        log.contains("e-stop engaged before this radio started"),
        "the restarted radio does not say why it is stopped:\n{log}"
    );

    // Only a reset lets it stream again, and the latch is gone.
    run_estop(&domain, true, &[]);
    wait_mode(&setpoints, SetpointMode::Streaming);
    wait_for("the latch file to go", Duration::from_secs(5), || {
        !latch.exists()
    });

    // Pressed while the radio is down, with the latch given to the command:
    // the radio started afterwards is stopped, and the reset frees it.
    run.kill_radio();
    run_estop(
        &domain,
        false,
        &["--estop-latch".as_ref(), latch.as_os_str()],
    );
    assert!(latch.exists(), "the command wrote no latch");
    std::thread::sleep(Duration::from_millis(500));
    while setpoints.receive().unwrap().is_some() {}
    run.child = start_radio(&domain, &latch, &dir.join("radio-3.log"));
    assert_comes_back_stopped(&setpoints, "pressed while down");
    run_estop(
        &domain,
        true,
        &["--estop-latch".as_ref(), latch.as_os_str()],
    );
    wait_mode(&setpoints, SetpointMode::Streaming);
    assert!(!latch.exists(), "the reset left the latch");

    drop(setpoints);
    drop(bus);
    run.kill_radio();
    run.stop_world();
}
