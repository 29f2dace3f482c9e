//! Frames per second of the whole hand pipeline (palm detection, crop,
//! landmarks, classifier) per backend, on the real photo handSrc.jpg at
//! 640×480 with one inference thread.
//!
//!     cargo bench -p hint-gesture --bench fps                   # ort
//!     cargo bench -p hint-gesture --features dnn --bench fps    # ort and opencv-dnn
//!
//! Fails if the ort backend cannot keep up with a 15 fps camera.

use hint_gesture::calibration::Calibration;
use hint_gesture::classify::ClassifierConfig;
use hint_gesture::hands::{DetectorConfig, HandDetector};
use hint_gesture::net::Backend;
use hint_gesture::sight;
use opencv::imgcodecs;
use std::time::Instant;

const CAMERA_FPS: f64 = 15.0;

fn main() -> anyhow::Result<()> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/fixtures/images/handSrc.jpg"
    );
    let frame = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
    let frames: usize = std::env::var("GESTURE_BENCH_FRAMES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let mut backends = vec![Backend::Ort];
    if cfg!(feature = "dnn") {
        backends.push(Backend::OpencvDnn);
    }
    let mut ort_fps = 0.0;
    for backend in backends {
        let t0 = Instant::now();
        let mut d = HandDetector::open(backend, None, None, 1, DetectorConfig::default())?;
        let load_ms = t0.elapsed().as_secs_f64() * 1e3;
        let (cls, cal) = (ClassifierConfig::default(), Calibration::default());
        for _ in 0..10 {
            sight::look(&mut d, &frame, &cls, &cal)?;
        }
        let mut per_frame = Vec::with_capacity(frames);
        let t0 = Instant::now();
        for _ in 0..frames {
            let t = Instant::now();
            let s = sight::look(&mut d, &frame, &cls, &cal)?;
            assert_eq!(s.hands.len(), 1);
            per_frame.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let fps = frames as f64 / t0.elapsed().as_secs_f64();
        per_frame.sort_by(f64::total_cmp);
        let p = |q: f64| per_frame[((per_frame.len() - 1) as f64 * q) as usize];
        println!(
            "{:<11} {fps:6.1} fps  per frame: median {:.1} ms, p95 {:.1} ms, max {:.1} ms  (load {load_ms:.0} ms, {frames} frames)",
            backend.name(), p(0.5), p(0.95), p(1.0)
        );
        if backend == Backend::Ort {
            ort_fps = fps;
        }
    }
    anyhow::ensure!(
        ort_fps >= CAMERA_FPS,
        "ort: {ort_fps:.1} fps cannot keep up with a {CAMERA_FPS} fps camera"
    );
    Ok(())
}
