//! The whole service over the bus: an MJPG video made from the photos with
//! OpenCV's VideoWriter, poses published by the test, and the hints that
//! come out (exactly one, in the direction the calibration implies).

use crate::support;

use support::{fixture, padded_to, side_by_side, turned};

use hint_bus::{Bus, BusConfig};
use hint_msgs::{topics, DirectionalHint, HintSource, Pose};
use hint_service::testing::ScratchDomain;
use opencv::core::{Mat, Size};
use opencv::prelude::*;
use opencv::videoio;
use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// `frames` as an MJPG video at 15 fps (OpenCV's VideoWriter; every frame
/// the size of the first).
fn write_frames(path: &Path, frames: &[&Mat]) -> usize {
    let size = Size::new(frames[0].cols(), frames[0].rows());
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut w = videoio::VideoWriter::new(path, fourcc, 15.0, size, true).unwrap();
    assert!(w.is_opened().unwrap(), "VideoWriter cannot write MJPG");
    for f in frames {
        assert_eq!((f.cols(), f.rows()), (size.width, size.height));
        w.write(*f).unwrap();
    }
    w.release().unwrap();
    frames.len()
}

/// 0.5 s without a hand, 1.6 s of the open hand (both photos), 0.5 s
/// without: at 15 fps, one hold of 0.5 s and a 2 s refractory period after it.
fn write_video(path: &Path) -> usize {
    let hand_a = fixture("handSrc.jpg");
    let hand_b = fixture("handDst.jpg");
    let mut empty = Mat::default();
    opencv::imgproc::resize(
        &fixture("fruits.jpg"),
        &mut empty,
        Size::new(hand_a.cols(), hand_a.rows()),
        0.0,
        0.0,
        opencv::imgproc::INTER_AREA,
    )
    .unwrap();
    let frames: Vec<&Mat> = std::iter::repeat_n(&empty, 8)
        .chain(std::iter::repeat_n(&hand_a, 12))
        .chain(std::iter::repeat_n(&hand_b, 12))
        .chain(std::iter::repeat_n(&empty, 8))
        .collect();
    write_frames(path, &frames)
}

struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// What hint-gesture made of a video: the hints it published, its log.
struct VideoRun {
    hints: Vec<DirectionalHint>,
    log: String,
}

/// Runs hint-gesture on `video` with `config` (TOML) on a private domain,
/// publishing `pose` as the robot's, until the video ends; `debug_dir`
/// gets the annotated hint frames.
fn run_video(tag: &str, video: &Path, config: &str, pose: Pose, debug_dir: &Path) -> VideoRun {
    let domain = ScratchDomain::new(&format!("g{tag}"));
    let bus = Bus::open(&BusConfig::with_fixed_domain("test", domain.domain())).unwrap();
    let hints = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
    let poses = bus.publisher(&topics::POSE).unwrap();
    let config_path = video.with_extension("toml");
    std::fs::write(&config_path, config).unwrap();
    poses.publish(pose).unwrap();
    let mut gesture = Proc(
        Command::new(env!("CARGO_BIN_EXE_hint-gesture"))
            .arg("--config")
            .arg(&config_path)
            .arg("--source")
            .arg(video)
            .arg("--debug-dir")
            .arg(debug_dir)
            .arg("--realtime")
            .env("HINT_DOMAIN", domain.name())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut got = Vec::new();
    let started = Instant::now();
    let mut exited = None;
    while started.elapsed() < Duration::from_secs(60) {
        poses.publish(pose).unwrap();
        while let Some(h) = hints.receive().unwrap() {
            got.push(h);
        }
        if exited.is_none() {
            exited = gesture.0.try_wait().unwrap();
        } else {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = exited.expect("hint-gesture ends with the video");
    let mut log = String::new();
    gesture
        .0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut log)
        .unwrap();
    assert!(status.success(), "{log}");
    VideoRun { hints: got, log }
}

#[test]
fn a_video_of_a_held_open_hand_gives_exactly_one_hint_to_the_calibrated_side() {
    let dir = std::env::temp_dir().join(format!("hint-gesture-video-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let video = dir.join("open-hand.avi");
    let n = write_video(&video);
    // The video reads back frame for frame.
    let mut cap = videoio::VideoCapture::from_file(&video, videoio::CAP_ANY).unwrap();
    assert_eq!(cap.get(videoio::CAP_PROP_FRAME_COUNT).unwrap() as usize, n);
    cap.release().unwrap();

    // The camera's image top is world +y (north); the robot faces north-east.
    let config = "decoder_id = \"test-gesture\"\n[calibration]\ncamera_yaw_deg = 90.0\n";
    let heading = 45f64.to_radians();
    let pose = Pose::tracked([1.0, 2.0, 1.0], [0.0; 3], heading);
    let debug_dir = dir.join("debug");
    let VideoRun { hints: got, log } = run_video("video", &video, config, pose, &debug_dir);
    assert!(
        log.contains(&format!("frames={n}")),
        "every frame captured: {log}"
    );
    assert_eq!(got.len(), 1, "exactly one hint: {got:?}\n{log}");
    let h = got[0];
    assert_eq!(h.source(), Ok(HintSource::Gesture));
    assert_eq!(h.decoder.as_str(), Ok("test-gesture"));
    assert_eq!(h.position, [1.0, 2.0]);
    assert_eq!(h.heading, heading);
    // Fingers to the image's right = world east (image top is north). A
    // robot facing north-east has east 45° to its right: (cos 45°, sin 45°).
    let bearing = h.direction[1].atan2(h.direction[0]).to_degrees();
    eprintln!("hint bearing {bearing:.1}° (positive = right)");
    assert!(
        (bearing - 45.0).abs() <= 15.0,
        "bearing {bearing:.1}° (positive = right), expected 45°"
    );
    assert!(
        debug_dir.join("hint-0001.jpg").is_file(),
        "the hint's frame is written for a person to see"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn two_people_pointing_different_ways_give_no_hint_until_they_agree() {
    let dir = std::env::temp_dir().join(format!("hint-gesture-two-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let hand = fixture("handSrc.jpg");
    let up = turned(&hand, 90.0);
    // 1.6 s of one person pointing right and one up, then 0.8 s of both
    // pointing up. Were the first part taken for either hand, its hint
    // would come at 0.5 s and the refractory 2 s would swallow the second.
    let differ = side_by_side(&hand, &up);
    let agree = side_by_side(&up, &up);
    let (w, h) = (
        differ.cols().max(agree.cols()),
        differ.rows().max(agree.rows()),
    );
    let (differ, agree) = (padded_to(&differ, w, h), padded_to(&agree, w, h));
    let frames: Vec<&Mat> = std::iter::repeat_n(&differ, 24)
        .chain(std::iter::repeat_n(&agree, 12))
        .collect();
    let video = dir.join("two-hands.avi");
    let n = write_frames(&video, &frames);
    // Image top is world +x, the robot's heading: up in the image is forward.
    let pose = Pose::tracked([0.0, 0.0, 1.0], [0.0; 3], 0.0);
    let run = run_video("two", &video, "", pose, &dir.join("debug"));
    let log = &run.log;
    assert!(log.contains(&format!("frames={n}")), "{log}");
    assert_eq!(
        log.matches("hands point different ways").count(),
        1,
        "logged once, when they began to disagree: {log}"
    );
    assert_eq!(run.hints.len(), 1, "{:?}\n{log}", run.hints);
    let d = run.hints[0].direction;
    let bearing = d[1].atan2(d[0]).to_degrees();
    assert!(
        bearing.abs() <= 10.0,
        "forward, where both pointed in the end: {bearing:.1}°\n{log}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Starts hint-gesture with `config`, lets it run `secs`, stops it with
/// SIGTERM; returns whether it was still running then, its exit and its log.
fn run_briefly(tag: &str, config: &str, secs: u64) -> (bool, bool, String) {
    let dir = std::env::temp_dir().join(format!("hint-gesture-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("gesture.toml");
    std::fs::write(&path, config.replace("@DIR@", &dir.display().to_string())).unwrap();
    let domain = ScratchDomain::new(&format!("g{tag}"));
    let mut p = Proc(
        Command::new(env!("CARGO_BIN_EXE_hint-gesture"))
            .arg("--config")
            .arg(&path)
            .env("HINT_DOMAIN", domain.name())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    std::thread::sleep(Duration::from_secs(secs));
    let alive = p.0.try_wait().unwrap().is_none();
    unsafe { libc::kill(p.0.id() as i32, libc::SIGTERM) };
    let until = Instant::now() + Duration::from_secs(5);
    let mut status = None;
    while status.is_none() && Instant::now() < until {
        status = p.0.try_wait().unwrap();
        std::thread::sleep(Duration::from_millis(20));
    }
    if status.is_none() {
        // Hung: killed, so its log can be read and the test fails on `clean_exit`.
        let _ = p.0.kill();
        let _ = p.0.wait();
    }
    let mut log = String::new();
    p.0.stderr.take().unwrap().read_to_string(&mut log).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    (alive, status.is_some_and(|s| s.success()), log)
}

#[test]
fn missing_models_are_logged_and_retried_not_a_crash() {
    let (alive, clean_exit, log) = run_briefly(
        "nomodels",
        "models_dir = \"@DIR@/none\"\nonnxruntime = \"@DIR@/none/libonnxruntime.so\"\n",
        2,
    );
    assert!(alive, "still running: {log}");
    assert!(clean_exit, "a clean stop on SIGTERM: {log}");
    assert!(
        log.contains("cannot load the hand models") && log.contains("60-gesture.sh"),
        "{log}"
    );
}

#[test]
fn a_missing_camera_is_retried_with_backoff_not_a_crash() {
    let config = "source = \"97\"\n[camera]\nretry_initial_s = 0.2\nretry_max_s = 0.4\n";
    let (alive, clean_exit, log) = run_briefly("nocam", config, 3);
    assert!(alive, "still running: {log}");
    assert!(clean_exit, "a clean stop on SIGTERM: {log}");
    let retries = log.matches("camera not available; retrying").count();
    assert!(
        retries >= 3,
        "retried with backoff ({retries} times): {log}"
    );
}
