//! hint-monitor against the running simulated lab (supervisord, the
//! participant flying to the window): the screen lists every service alive
//! and the topics at their rates; the snapshot shows the scene (decoded PNG
//! with the blimp, the goals and the committed field in it; the SVG names
//! the goals); the e-stop sent the way the key sends it stops the radio.

use hint_monitor::estop::EStopButton;
use hint_msgs::SetpointMode;
use hint_system_tests::lab::{wait_until, Lab, LabOptions};
use hint_system_tests::repo_root;
use std::collections::HashSet;
use std::process::Command;
use std::time::Duration;

fn monitor(lab: &Lab, args: &[&str]) -> String {
    let scene = repo_root().join("deploy/scenes/sim_lab.toml");
    let mut command = Command::new(env!("CARGO_BIN_EXE_hint-monitor"));
    command
        .args(["--domain", lab.domain.name(), "--scene"])
        .arg(&scene)
        .args(args)
        .env_remove("RUST_LOG");
    let out = hint_system_tests::output_ok(&mut command, &format!("hint-monitor {args:?}"));
    String::from_utf8(out.stdout).unwrap()
}

/// The RGB pixels of a PNG, decoded by the `png` crate (not by what drew it).
fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "plotters writes RGB");
    let px = buf[..info.buffer_size()]
        .chunks(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

#[test]
fn the_monitor_shows_the_running_lab_draws_its_scene_and_stops_it() {
    let lab = Lab::start("monitor", LabOptions::default());
    // Let the participant push, so there is a commitment and a trail.
    assert!(
        wait_until(Duration::from_secs(60), || lab.probe().with(|r| {
            r.estimates.last().is_some_and(|e| e.msg.commitments >= 1)
        })),
        "the lab never committed"
    );

    let screen = monitor(&lab, &["--print", "--watch", "2", "--size", "130x42"]);
    for service in ["hint-sim", "hint-filter", "hint-push", "hint-radio"] {
        let line = screen
            .lines()
            .find(|l| l.contains(service))
            .unwrap_or_else(|| panic!("{service} not listed:\n{screen}"));
        assert!(line.contains("alive"), "{service} not alive:\n{screen}");
    }
    assert!(screen.contains("committed goal"), "{screen}");
    for goal in ["door", "window", "desk", "shelf"] {
        assert!(
            screen.contains(goal),
            "posterior bar for {goal} missing:\n{screen}"
        );
    }
    let pose_line = screen
        .lines()
        .find(|l| l.contains("hint/mocap/pose"))
        .unwrap();
    let after = &pose_line[pose_line.find("hint/mocap/pose").unwrap() + "hint/mocap/pose".len()..];
    let hz: f64 = after
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or(-1.0);
    assert!(
        (90.0..=140.0).contains(&hz),
        "pose rate {hz} in {pose_line:?}"
    );

    let dir = std::env::temp_dir().join(format!("hint-monitor-snap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("monitor.png");
    let svg = dir.join("monitor.svg");
    monitor(&lab, &["--snapshot", png.to_str().unwrap(), "--watch", "3"]);
    monitor(&lab, &["--snapshot", svg.to_str().unwrap(), "--watch", "1"]);
    let (w, h, px) = decode_png(&png);
    assert_eq!((w, h), hint_monitor::snapshot::SIZE);
    let colours: HashSet<[u8; 3]> = px.iter().copied().collect();
    assert!(
        colours.len() > 50,
        "a near-empty picture: {} colours",
        colours.len()
    );
    let count = |rgb: [u8; 3]| px.iter().filter(|p| **p == rgb).count();
    // The blimp's marker, the committed goal and the field's arrows, in their palette colours.
    let (blimp, goal, field) = (
        count([204, 121, 167]),
        count([0, 158, 115]),
        count([120, 150, 200]),
    );
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    let names_missing: Vec<&str> = [
        "door",
        "window",
        "desk",
        "shelf",
        "goal posterior now",
        "blimp",
    ]
    .into_iter()
    .filter(|n| !svg_text.contains(n))
    .collect();
    let ok = blimp > 100 && goal > 50 && field > 200 && names_missing.is_empty();
    if ok && std::env::var_os("HINT_KEEP_SNAPSHOT").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        ok,
        "pixels: blimp {blimp}, committed goal {goal}, field {field}; not in the SVG: {names_missing:?}; kept in {}",
        dir.display()
    );

    // The key's e-stop: the radio answers with e-stop setpoints, and runs again on release.
    {
        let bus = lab.bus("test-monitor-estop");
        let mut button = EStopButton::open(&bus).unwrap();
        button.press(true).unwrap();
        assert!(
            wait_until(Duration::from_secs(5), || lab.probe().with(|r| r
                .setpoints
                .last()
                .is_some_and(|s| s.msg.mode() == Ok(SetpointMode::EStop)))),
            "the radio did not stop"
        );
        button.press(false).unwrap();
        assert!(
            wait_until(Duration::from_secs(5), || lab.probe().with(|r| r
                .setpoints
                .last()
                .is_some_and(|s| s.msg.mode() != Ok(SetpointMode::EStop)))),
            "the radio did not resume"
        );
    }
    lab.finish();
}
