//! hint-gesture: a camera (or a video) → MediaPipe hand landmarks → a held
//! pointing gesture → a directional hint on the bus.
//!
//! config → models → open topics → loop: each frame through the hand
//! pipeline and the classifier, the hold rule, the hint with the pose at
//! that frame's time. `--detect` runs images offline and prints JSON lines.

use anyhow::{Context, Result};
use clap::Parser;
use hint_bus::{Bus, BusConfig};
use hint_gesture::capture::{FrameSource, Next, OpencvSource, SourceSpec};
use hint_gesture::config::GestureConfig;
use hint_gesture::hands::HandDetector;
use hint_gesture::hold::HoldTracker;
use hint_gesture::net::Backend;
use hint_gesture::service::GesturePublisher;
use hint_gesture::{debug, sight};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tracing::{debug as trace_debug, error, info, warn};

#[derive(Debug, Parser)]
#[command(about = "Pointing gestures (camera, video or images) to directional hints")]
struct Args {
    /// The gesture config (deploy/lab/gesture*.toml); without it, the defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The bus domain (HINT_DOMAIN wins).
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
    /// Overrides the config's source: a camera index, a video file or an
    /// image-sequence pattern (`frames/%03d.jpg`).
    #[arg(long)]
    source: Option<String>,
    /// Overrides the config's inference backend.
    #[arg(long, value_enum)]
    backend: Option<Backend>,
    /// Write annotated frames here (each hint's frame; with --detect, every image).
    #[arg(long)]
    debug_dir: Option<PathBuf>,
    /// Pace a video file at its own frame rate, as a camera would deliver it.
    #[arg(long)]
    realtime: bool,
    /// After a video ends, stay this long so subscribers take the last hint.
    #[arg(long, default_value_t = 500)]
    linger_ms: u64,
    /// Offline: find hands in these images, print one JSON line per image, no bus.
    #[arg(long, num_args = 1..)]
    detect: Vec<PathBuf>,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let mut cfg: GestureConfig = hint_runtime::load_toml_or_default(args.config.as_deref())?;
    if let Some(s) = &args.source {
        cfg.source = s.clone();
    }
    if let Some(b) = args.backend {
        cfg.backend = b;
    }
    if let Some(d) = &args.debug_dir {
        cfg.debug.dir = Some(d.clone());
        cfg.debug.on_hint = true;
    }
    cfg.check().context("the gesture config")?;
    if !args.detect.is_empty() {
        return detect_offline(&cfg, &args.detect);
    }
    info!(config = %serde_json::to_string(&cfg)?, "hint-gesture starting");
    let bus = Bus::open(
        &BusConfig::new(
            "hint-gesture",
            args.domain.as_deref().or(cfg.domain.as_deref()),
        )
        .for_blimp(args.blimp.as_deref()),
    )?;
    let mut publisher = GesturePublisher::open(&bus, &cfg.decoder_id)?;
    let Some(mut detector) = open_detector_until_stopped(&bus, &cfg)? else {
        return Ok(());
    };
    let spec = SourceSpec::parse(&cfg.source);
    let is_file = matches!(spec, SourceSpec::Path(_));
    let mut source = OpencvSource::new(spec, cfg.camera);
    let mut hold = HoldTracker::new(cfg.hold);
    let mut counts = FrameCounts::default();
    let mut disagreement = Disagreement::default();
    let started = Instant::now();
    let mut last_report = Instant::now();
    while !bus.stop_requested() {
        publisher.poll()?;
        bus.maintain();
        let frame = match source.next() {
            Next::Frame(f) => f,
            Next::Corrupt(why) => {
                counts.corrupt += 1;
                warn!(why, "corrupt frame dropped");
                continue;
            }
            Next::Wait => {
                bus.node().wait(Duration::from_millis(50)).ok();
                continue;
            }
            Next::End => break,
        };
        counts.frames += 1;
        if args.realtime && is_file {
            let due = Duration::from_secs_f64(frame.t_s);
            if let Some(ahead) = due.checked_sub(started.elapsed()) {
                std::thread::sleep(ahead);
            }
        }
        let seen = match sight::look(
            &mut detector,
            &frame.image,
            &cfg.classifier,
            &cfg.calibration,
            cfg.hold.spread_deg,
        ) {
            Ok(s) => s,
            Err(e) => {
                warn!(error = %e, "frame dropped: the hand pipeline failed on it");
                continue;
            }
        };
        counts.with_hand += u64::from(!seen.hands.is_empty());
        disagreement.observe(&seen);
        trace_debug!(t_s = frame.t_s, hands = seen.hands.len(), caption = %seen.caption(), "frame");
        let held = hold.observe(frame.t_s, seen.directing());
        let every = cfg.debug.every_n_frames as u64;
        if let Some(dir) = &cfg.debug.dir {
            if every > 0 && counts.frames % every == 0 {
                write_debug(&dir.join("latest.jpg"), &frame.image, &seen);
            }
        }
        if let Some(held) = held {
            if let Some(hint) = publisher.publish(&held, frame.read_ns, seen.confidence)? {
                if let (Some(dir), true) = (&cfg.debug.dir, cfg.debug.on_hint) {
                    write_debug(
                        &dir.join(format!("hint-{:04}.jpg", hint.hint_id)),
                        &frame.image,
                        &seen,
                    );
                }
            }
        }
        if last_report.elapsed() > Duration::from_secs(10) {
            counts.log(started, publisher.published, "running");
            last_report = Instant::now();
        }
    }
    counts.log(started, publisher.published, "hint-gesture stopping");
    if is_file && !bus.stop_requested() {
        bus.node().wait(Duration::from_millis(args.linger_ms)).ok();
    }
    Ok(())
}

/// Hands that point different ways give no hint: logged once when they
/// start to disagree (with their directions), not on every frame.
#[derive(Debug, Default)]
struct Disagreement {
    now: bool,
}

impl Disagreement {
    fn observe(&mut self, seen: &sight::Sight) {
        let now = !seen.disagreeing.is_empty();
        if now && !self.now {
            let image_deg: Vec<String> = seen
                .disagreeing_deg()
                .iter()
                .map(|a| format!("{a:.0}"))
                .collect();
            info!(
                image_deg = image_deg.join(", "),
                "hands point different ways: no hint while they disagree"
            );
        }
        self.now = now;
    }
}

/// What the 10-second and the final log line report.
#[derive(Debug, Default)]
struct FrameCounts {
    frames: u64,
    with_hand: u64,
    corrupt: u64,
}

impl FrameCounts {
    fn log(&self, started: Instant, hints: u64, what: &str) {
        let fps = self.frames as f64 / started.elapsed().as_secs_f64();
        info!(
            frames = self.frames,
            with_hand = self.with_hand,
            corrupt = self.corrupt,
            fps = format!("{fps:.1}"),
            hints,
            "{what}"
        );
    }
}

/// Models missing (or the runtime) is no crash: log what to do, retry every
/// 10 s until they appear or the service is stopped.
fn open_detector_until_stopped(bus: &Bus, cfg: &GestureConfig) -> Result<Option<HandDetector>> {
    loop {
        match HandDetector::open(
            cfg.backend,
            cfg.models_dir.as_deref(),
            cfg.onnxruntime.as_deref(),
            cfg.threads,
            cfg.detector,
        ) {
            Ok(d) => return Ok(Some(d)),
            Err(e) => error!(error = %e, "cannot load the hand models; retrying in 10 s"),
        }
        let until = Instant::now() + Duration::from_secs(10);
        while Instant::now() < until {
            if bus.stop_requested() {
                return Ok(None);
            }
            bus.maintain();
            bus.node().wait(Duration::from_millis(200)).ok();
        }
    }
}

fn write_debug(path: &Path, image: &opencv::core::Mat, seen: &sight::Sight) {
    let hands: Vec<_> = seen
        .hands
        .iter()
        .map(|h| (h.hand.clone(), h.classified.clone()))
        .collect();
    let result = debug::annotate(image, &hands, &seen.caption())
        .map_err(anyhow::Error::from)
        .and_then(|img| debug::write(path, &img));
    match result {
        Ok(()) => trace_debug!(path = %path.display(), "debug image written"),
        Err(e) => warn!(path = %path.display(), error = %e, "debug image not written"),
    }
}

/// `--detect`: one JSON line per image (hands, landmarks, classification,
/// directions, time taken); annotated copies with --debug-dir.
fn detect_offline(cfg: &GestureConfig, images: &[PathBuf]) -> Result<()> {
    let mut detector = HandDetector::open(
        cfg.backend,
        cfg.models_dir.as_deref(),
        cfg.onnxruntime.as_deref(),
        cfg.threads,
        cfg.detector,
    )?;
    for path in images {
        let image = opencv::imgcodecs::imread(path, opencv::imgcodecs::IMREAD_COLOR)?;
        use opencv::prelude::MatTraitConst;
        if image.empty() {
            println!(
                "{}",
                serde_json::json!({"file": path, "error": "not an image"})
            );
            continue;
        }
        let t0 = Instant::now();
        let seen = sight::look(
            &mut detector,
            &image,
            &cfg.classifier,
            &cfg.calibration,
            cfg.hold.spread_deg,
        )?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut line = serde_json::to_value(&seen)?;
        line["file"] = serde_json::json!(path);
        line["ms"] = serde_json::json!(ms);
        println!("{line}");
        if let Some(dir) = &cfg.debug.dir {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            write_debug(&dir.join(format!("{name}.debug.jpg")), &image, &seen);
        }
    }
    Ok(())
}
