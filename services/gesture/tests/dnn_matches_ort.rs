//! OpenCV's dnn backend (feature `dnn`) gives what ONNX Runtime gives: both
//! models run through both backends on the same inputs, cut from the real
//! photos of ../shared/fixtures/images as the pipeline cuts them (the
//! letterboxed frame for the palm detector; each palm's rotated hand crop
//! for the landmark model), and every output value agrees within
//! `TOLERANCE`. The `.dnn.onnx` graphs are the `.onnx` ones with the fixes
//! OpenCV 4.6's importer needs (models/dnn_fixes.py); this is what says
//! those fixes change nothing.
//!
//!     cargo nextest run -p hint-gesture --features dnn -E 'binary(dnn_matches_ort)'
#![cfg(feature = "dnn")]

use hint_gesture::crop::{self, RotatedRect};
use hint_gesture::hands::{DetectorConfig, LANDMARK_INPUT};
use hint_gesture::models::{self, LANDMARK_MODEL, PALM_MODEL};
use hint_gesture::net::{self, Backend, Net, OrtRuntime};
use hint_gesture::palm;
use opencv::core::Mat;
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::PathBuf;

/// Largest difference allowed between the backends, per output value,
/// absolute. The outputs are probabilities, logits and pixel coordinates of
/// a 192- or 224-pixel square (up to ≈ 140); two f32 implementations of the
/// same convolutions sum in different orders. Measured on these photos
/// (2026-12-19, OpenCV 4.6, ONNX Runtime 1.20.1, two runs; the figures move
/// a little from run to run): at most 1.24e-4 (a palm box regressor,
/// pixels), landmarks 3.1e-5 px, scores 2.3e-5, presence and handedness
/// 1.4e-7.
const TOLERANCE: f32 = 2e-4;

/// The photos with hands (one each; handSrc is the bench's) and two without.
const PHOTOS: [&str; 4] = ["handSrc.jpg", "handDst.jpg", "messi5.jpg", "fruits.jpg"];

fn photo(name: &str) -> Mat {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/fixtures/images")
        .join(name);
    let m = imgcodecs::imread(path.to_str().unwrap(), imgcodecs::IMREAD_COLOR).unwrap();
    assert!(!m.empty(), "{} is missing", path.display());
    m
}

/// One model through both backends.
struct Pair {
    ort: Box<dyn Net>,
    dnn: Box<dyn Net>,
}

fn pair(runtime: &OrtRuntime, name: &str) -> Pair {
    let open = |backend| {
        let path = models::model(None, name, backend)
            .expect("the models (run tools/setup.d/60-gesture.sh)");
        net::open(backend, Some(runtime), &path, 1).unwrap()
    };
    Pair {
        ort: open(Backend::Ort),
        dnn: open(Backend::OpencvDnn),
    }
}

/// How far apart two runs of one output are.
#[derive(Debug, Default, Clone, Copy)]
struct Gap {
    values: usize,
    max_abs: f32,
    /// max |dnn − ort| / max(1, |ort|)
    max_scaled: f32,
    /// The largest |ort| of the output, for scale.
    max_value: f32,
}

fn gap(ort: &[f32], dnn: &[f32]) -> Gap {
    assert_eq!(ort.len(), dnn.len(), "outputs of different sizes");
    let mut g = Gap {
        values: ort.len(),
        ..Gap::default()
    };
    for (&a, &b) in ort.iter().zip(dnn) {
        assert!(a.is_finite() && b.is_finite(), "ort {a}, dnn {b}");
        let d = (a - b).abs();
        g.max_abs = g.max_abs.max(d);
        g.max_scaled = g.max_scaled.max(d / a.abs().max(1.0));
        g.max_value = g.max_value.max(a.abs());
    }
    g
}

/// Runs `input` through both and records each output's gap as `what`.
fn compare(
    p: &mut Pair,
    input: &[f32],
    n: usize,
    outputs: &[&str],
    what: &str,
    gaps: &mut Vec<(String, Gap)>,
) -> Vec<Vec<f32>> {
    let a = p.ort.run(input, n, outputs).unwrap();
    let b = p.dnn.run(input, n, outputs).unwrap();
    for (name, (x, y)) in outputs.iter().zip(a.iter().zip(&b)) {
        gaps.push((format!("{what} {name}"), gap(x, y)));
    }
    a
}

#[test]
fn opencv_dnn_outputs_match_onnx_runtime_on_the_real_photos() {
    opencv::core::set_num_threads(1).unwrap();
    let runtime = OrtRuntime::load(&models::onnxruntime(None).expect("ONNX Runtime")).unwrap();
    let mut palm_nets = pair(&runtime, PALM_MODEL);
    let mut landmark_nets = pair(&runtime, LANDMARK_MODEL);
    let anchors = palm::anchors();
    let mut input = Vec::new();
    let mut gaps = Vec::new();
    let mut crops = 0;
    for name in PHOTOS {
        let frame = photo(name);
        let letterbox = RotatedRect::letterbox(frame.cols(), frame.rows());
        let square = crop::crop(&frame, &letterbox, palm::INPUT_SIZE).unwrap();
        crop::to_nchw_rgb(&square, &mut input).unwrap();
        let out = compare(
            &mut palm_nets,
            &input,
            palm::INPUT_SIZE,
            &["regressors", "scores"],
            &format!("{name} palm"),
            &mut gaps,
        );
        // The crops the pipeline would cut, by the detector's defaults.
        let cfg = DetectorConfig::default();
        let found = palm::decode(&out[0], &out[1], &anchors, cfg.min_palm_score);
        let palms = palm::weighted_nms(found, cfg.nms_iou);
        for (i, p) in palms.iter().take(cfg.max_hands).enumerate() {
            let rect = p.hand_crop(&letterbox);
            let hand = crop::crop(&frame, &rect, LANDMARK_INPUT).unwrap();
            crop::to_nchw_rgb(&hand, &mut input).unwrap();
            compare(
                &mut landmark_nets,
                &input,
                LANDMARK_INPUT,
                &["landmarks", "presence", "handedness"],
                &format!("{name} hand {i}"),
                &mut gaps,
            );
            crops += 1;
        }
    }
    println!("| input and output | values | max abs diff | max diff / max(1, |ort|) | max |ort| |");
    println!("|---|---:|---:|---:|---:|");
    for (what, g) in &gaps {
        println!(
            "| {what} | {} | {:.2e} | {:.2e} | {:.1} |",
            g.values, g.max_abs, g.max_scaled, g.max_value
        );
    }
    assert!(
        crops >= 2,
        "the hand photos gave {crops} hand crops: the landmark model was not compared"
    );
    let worst = gaps
        .iter()
        .max_by(|a, b| a.1.max_abs.total_cmp(&b.1.max_abs))
        .unwrap();
    assert!(
        worst.1.max_abs <= TOLERANCE,
        "{}: dnn and ort differ by {:.2e}, more than {TOLERANCE:e}",
        worst.0,
        worst.1.max_abs
    );
}
