//! hint-voice with the typed decoder on a private domain: the hint, the
//! transcript and the e-stop as another service reads them off the bus.

use crate::support;

use hint_bus::{Bus, BusConfig};
use hint_msgs::{topics, HintSource, Pose};
use std::io::Write;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::*;

#[test]
fn a_typed_go_right_is_a_hint_to_the_right_with_the_pose_and_a_stop_is_an_estop() {
    let domain = ScratchDomain::new("vtyped");
    let bus = Bus::open(&BusConfig::with_fixed_domain("test", domain.domain())).unwrap();
    let hints = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
    let transcripts = bus.subscriber(&topics::TRANSCRIPT).unwrap();
    let estops = bus.subscriber(&topics::ESTOP).unwrap();
    let poses = bus.publisher(&topics::POSE).unwrap();
    let mut voice = Proc::spawn(
        Command::new(voice_bin())
            .args(["--config", "deploy/lab/voice-typed.toml", "--typed"])
            .current_dir(repo_root())
            .env("HINT_DOMAIN", domain.name())
            .stdin(Stdio::piped()),
    );
    let pose = Pose::tracked([1.5, -0.5, 1.0], [0.0; 3], 0.25);
    // Poses at 50 Hz until hint-voice has one.
    let started = Instant::now();
    let mut said = false;
    let mut got = None;
    while started.elapsed() < Duration::from_secs(15) && got.is_none() {
        poses.publish(pose).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if !said && started.elapsed() > Duration::from_millis(1500) {
            let stdin = voice.0.stdin.as_mut().unwrap();
            writeln!(stdin, "go banana").unwrap();
            writeln!(stdin, "go right").unwrap();
            stdin.flush().unwrap();
            said = true;
        }
        got = hints.receive().unwrap();
    }
    let hint = got.expect("a hint within 15 s");
    assert_eq!(hint.direction, [0.0, 1.0]);
    assert_eq!(hint.position, [1.5, -0.5]);
    assert_eq!(hint.heading, 0.25);
    assert_eq!(hint.source(), Ok(HintSource::Typed));
    assert_eq!(hint.decoder.as_str(), Ok("typed-en"));
    assert_eq!(hint.confidence, 1.0);

    // Both lines have a transcript; only "go right" produced a hint.
    let mut seen = Vec::new();
    let until = Instant::now() + Duration::from_secs(3);
    while seen.len() < 2 && Instant::now() < until {
        while let Some(t) = transcripts.receive().unwrap() {
            seen.push((
                t.text.as_str().unwrap().to_string(),
                t.produced_hint,
                t.utterance_id,
            ));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        seen,
        vec![
            ("go banana".to_string(), 0, 1),
            ("go right".to_string(), 1, 2)
        ]
    );
    assert_eq!(hint.hint_id, 2, "the hint carries its utterance's id");

    let stdin = voice.0.stdin.as_mut().unwrap();
    writeln!(stdin, "stop").unwrap();
    stdin.flush().unwrap();
    let until = Instant::now() + Duration::from_secs(5);
    let mut estop = None;
    while estop.is_none() && Instant::now() < until {
        estop = estops.receive().unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(estop.expect("an e-stop").is_engaged());
    assert!(
        hints.receive().unwrap().is_none(),
        "stop is no directional hint"
    );

    drop(voice.0.stdin.take()); // EOF: hint-voice ends by itself
    assert!(voice
        .wait_exit(5)
        .expect("hint-voice exits at EOF")
        .success());
}

#[test]
fn a_standby_alone_on_the_bus_becomes_active() {
    let domain = ScratchDomain::new("valone");
    let bus = Bus::open(&BusConfig::with_fixed_domain("test", domain.domain())).unwrap();
    let hints = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
    let poses = bus.publisher(&topics::POSE).unwrap();
    let mut voice = Proc::spawn(
        Command::new(voice_bin())
            .args([
                "--config",
                "deploy/lab/voice-typed.toml",
                "--typed",
                "--standby",
            ])
            .current_dir(repo_root())
            .env("HINT_DOMAIN", domain.name())
            .stdin(Stdio::piped()),
    );
    let started = Instant::now();
    let mut got = None;
    let mut said = false;
    while started.elapsed() < Duration::from_secs(15) && got.is_none() {
        poses
            .publish(Pose::tracked([0.0; 3], [0.0; 3], 0.0))
            .unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if !said && started.elapsed() > Duration::from_secs(4) {
            let stdin = voice.0.stdin.as_mut().unwrap();
            writeln!(stdin, "left").unwrap();
            stdin.flush().unwrap();
            said = true;
        }
        got = hints.receive().unwrap();
    }
    assert_eq!(got.expect("the lone standby hints").direction, [0.0, -1.0]);
}
