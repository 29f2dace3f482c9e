//! Frames per second of the whole hand pipeline (palm detection, crop,
//! landmarks, classifier) per backend, on the real photo handSrc.jpg at
//! 640×480 with one inference thread.
//!
//!     cargo bench -p hint-gesture --bench fps                   # ort
//!     cargo bench -p hint-gesture --features dnn --bench fps    # ort and opencv-dnn
//!
//! Fails if the ort backend cannot keep up with a 15 fps camera on one
//! free core (CPU time per frame, so the figure holds on a busy machine).

use hint_gesture::calibration::Calibration;
use hint_gesture::classify::ClassifierConfig;
use hint_gesture::hands::{DetectorConfig, HandDetector};
use hint_gesture::hold::HoldConfig;
use hint_gesture::net::Backend;
use hint_gesture::sight;
use opencv::imgcodecs;
use std::time::Instant;

const CAMERA_FPS: f64 = 15.0;

/// CPU time this process has used (user + system), seconds: on a shared
/// machine the wall-clock rate depends on the other load, this does not.
fn cpu_s() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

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
        let spread = HoldConfig::default().spread_deg;
        for _ in 0..10 {
            sight::look(&mut d, &frame, &cls, &cal, spread)?;
        }
        let mut per_frame = Vec::with_capacity(frames);
        let cpu0 = cpu_s();
        let t0 = Instant::now();
        for _ in 0..frames {
            let t = Instant::now();
            let s = sight::look(&mut d, &frame, &cls, &cal, spread)?;
            assert_eq!(s.hands.len(), 1);
            per_frame.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let fps = frames as f64 / t0.elapsed().as_secs_f64();
        let cpu_ms = (cpu_s() - cpu0) / frames as f64 * 1e3;
        per_frame.sort_by(f64::total_cmp);
        let p = |q: f64| per_frame[((per_frame.len() - 1) as f64 * q) as usize];
        println!(
            "{:<11} {fps:6.1} fps wall, {:6.1} fps per free core ({cpu_ms:.1} ms CPU/frame)  wall per frame: median {:.1} ms, p95 {:.1} ms  (model load {load_ms:.0} ms, {frames} frames, load average {})",
            backend.name(), 1e3 / cpu_ms, p(0.5), p(0.95), load_average()
        );
        if backend == Backend::Ort {
            ort_fps = 1e3 / cpu_ms;
        }
    }
    anyhow::ensure!(
        ort_fps >= CAMERA_FPS,
        "ort: {ort_fps:.1} fps cannot keep up with a {CAMERA_FPS} fps camera"
    );
    Ok(())
}
