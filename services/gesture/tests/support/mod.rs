//! What the gesture tests share: the photos of ../shared/fixtures/images,
//! the detector with the models of tools/setup.d/60-gesture.sh, directions
//! as angles, and the changes a real camera makes to a frame (turned,
//! scaled, darker or brighter, mirrored, noisy, two people in one frame).
#![allow(dead_code)] // each test file uses its own share of these

use hint_gesture::calibration::Calibration;
use hint_gesture::classify::{ClassifierConfig, Gesture};
use hint_gesture::hands::{DetectorConfig, HandDetector};
use hint_gesture::hold::HoldConfig;
use hint_gesture::net::Backend;
use hint_gesture::sight::{self, Sight};
use opencv::core::{self, Mat, Point2f, Scalar, Size, Vector, BORDER_CONSTANT, CV_32FC3};
use opencv::imgcodecs;
use opencv::imgproc;
use opencv::prelude::*;
use std::path::PathBuf;

/// A fixture photo as a BGR image (the repository's ../shared beside it).
pub fn fixture(name: &str) -> Mat {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/fixtures/images")
        .join(name);
    let m = imgcodecs::imread(&path, imgcodecs::IMREAD_COLOR).unwrap();
    assert!(!m.empty(), "{} is missing", path.display());
    m
}

pub fn detector() -> HandDetector {
    HandDetector::open(Backend::Ort, None, None, 1, DetectorConfig::default())
        .expect("the models and ONNX Runtime (run tools/setup.d/60-gesture.sh)")
}

pub fn look(d: &mut HandDetector, img: &Mat) -> Sight {
    sight::look(
        d,
        img,
        &ClassifierConfig::default(),
        &Calibration::default(),
        HoldConfig::default().spread_deg,
    )
    .unwrap()
}

/// Image direction as an angle, degrees counter-clockwise from the image's right (y up).
pub fn angle_deg(d: [f64; 2]) -> f64 {
    (-d[1]).atan2(d[0]).to_degrees()
}

/// The smaller angle between two directions, degrees in [0, 180].
pub fn angle_between(a: f64, b: f64) -> f64 {
    ((a - b + 540.0).rem_euclid(360.0) - 180.0).abs()
}

/// The open hand's direction (degrees, as `angle_deg`), or why there is none.
pub fn open_hand(d: &mut HandDetector, img: &Mat) -> Result<f64, String> {
    let s = look(d, img);
    if s.hands.is_empty() {
        return Err("no hand found".into());
    }
    if s.gesture != Some(Gesture::OpenHand) {
        return Err(format!(
            "{} hand(s), not an open hand: {:?}",
            s.hands.len(),
            s.hands[0].classified
        ));
    }
    Ok(angle_deg(
        s.image_direction.expect("a gesture has a direction"),
    ))
}

pub fn open_hand_direction(d: &mut HandDetector, img: &Mat, what: &str) -> f64 {
    open_hand(d, img).unwrap_or_else(|e| panic!("{what}: {e}"))
}

/// The mean colour of the photo's outermost pixels: what a wider view of
/// the same scene would most likely show beyond its edges.
pub fn background(img: &Mat) -> Scalar {
    let (w, h) = (img.cols(), img.rows());
    let mut sum = [0.0f64; 3];
    let mut n = 0.0;
    for (x, y) in (0..w)
        .flat_map(|x| [(x, 0), (x, h - 1)])
        .chain((0..h).flat_map(|y| [(0, y), (w - 1, y)]))
    {
        let p = img.at_2d::<core::Vec3b>(y, x).unwrap();
        for c in 0..3 {
            sum[c] += p[c] as f64;
        }
        n += 1.0;
    }
    Scalar::new(sum[0] / n, sum[1] / n, sum[2] / n, 0.0)
}

/// The photo turned `deg` counter-clockwise (as seen) about its centre, on
/// a frame just large enough to hold all of it, the corners filled with
/// its background colour.
pub fn turned(img: &Mat, deg: f64) -> Mat {
    let (w, h) = (img.cols() as f64, img.rows() as f64);
    let (s, c) = deg.to_radians().sin_cos();
    // (Less a hair, so a quarter turn of 640×480 is 480×640, not 481×640.)
    let (bw, bh) = (
        (w * c.abs() + h * s.abs() - 1e-6).ceil(),
        (w * s.abs() + h * c.abs() - 1e-6).ceil(),
    );
    let mut m =
        imgproc::get_rotation_matrix_2d(Point2f::new(w as f32 / 2.0, h as f32 / 2.0), deg, 1.0)
            .unwrap();
    // Move the turned photo's centre to the new frame's centre.
    *m.at_2d_mut::<f64>(0, 2).unwrap() += (bw - w) / 2.0;
    *m.at_2d_mut::<f64>(1, 2).unwrap() += (bh - h) / 2.0;
    let mut out = Mat::default();
    imgproc::warp_affine(
        img,
        &mut out,
        &m,
        Size::new(bw as i32, bh as i32),
        imgproc::INTER_LINEAR,
        BORDER_CONSTANT,
        background(img),
    )
    .unwrap();
    out
}

pub fn scaled(img: &Mat, f: f64) -> Mat {
    let mut out = Mat::default();
    let interp = if f < 1.0 {
        imgproc::INTER_AREA
    } else {
        imgproc::INTER_LINEAR
    };
    imgproc::resize(img, &mut out, Size::default(), f, f, interp).unwrap();
    out
}

/// Every pixel times `gain` (saturating): less or more light, or exposure.
pub fn lit(img: &Mat, gain: f64) -> Mat {
    let mut out = Mat::default();
    img.convert_to(&mut out, -1, gain, 0.0).unwrap();
    out
}

pub fn mirrored(img: &Mat) -> Mat {
    let mut out = Mat::default();
    core::flip(img, &mut out, 1).unwrap();
    out
}

/// The photo with independent Gaussian noise of `sigma` (8-bit levels) on
/// every pixel and channel, as a dim sensor at high gain gives; seeded.
pub fn noisy(img: &Mat, sigma: f64, seed: u64) -> Mat {
    core::set_rng_seed(seed as i32).unwrap();
    let mut f = Mat::default();
    img.convert_to(&mut f, CV_32FC3, 1.0, 0.0).unwrap();
    let mut noise =
        Mat::new_rows_cols_with_default(img.rows(), img.cols(), CV_32FC3, Scalar::all(0.0))
            .unwrap();
    core::randn(&mut noise, &Scalar::all(0.0), &Scalar::all(sigma)).unwrap();
    let mut sum = Mat::default();
    core::add(&f, &noise, &mut sum, &core::no_array(), -1).unwrap();
    let mut out = Mat::default();
    sum.convert_to(&mut out, core::CV_8UC3, 1.0, 0.0).unwrap();
    out
}

/// The photo on a `w`×`h` frame (w, h at least its own), extended right
/// and down with its background.
pub fn padded_to(m: &Mat, w: i32, h: i32) -> Mat {
    let mut out = Mat::default();
    core::copy_make_border(
        m,
        &mut out,
        0,
        h - m.rows(),
        0,
        w - m.cols(),
        BORDER_CONSTANT,
        background(m),
    )
    .unwrap();
    out
}

/// Two photos side by side in one frame (the shorter padded at the
/// bottom with its background), as two people before one camera.
pub fn side_by_side(left: &Mat, right: &Mat) -> Mat {
    let h = left.rows().max(right.rows());
    let mut both = Vector::<Mat>::new();
    both.push(padded_to(left, left.cols(), h));
    both.push(padded_to(right, right.cols(), h));
    let mut out = Mat::default();
    core::hconcat(&both, &mut out).unwrap();
    out
}
