//! The hand pipeline on real photos (OpenCV's documentation images in
//! ../shared/fixtures/images, see SOURCE.md), with the models that
//! tools/setup.d/60-gesture.sh produced.

mod support;

use support::fixture;

use hint_gesture::calibration::Calibration;
use hint_gesture::classify::{ClassifierConfig, Gesture};
use hint_gesture::hands::{DetectorConfig, HandDetector};
use hint_gesture::net::Backend;
use hint_gesture::sight::{self, Sight};
use opencv::core::{self, Mat};

fn detector() -> HandDetector {
    HandDetector::open(Backend::Ort, None, None, 1, DetectorConfig::default())
        .expect("the models and ONNX Runtime (run tools/setup.d/60-gesture.sh)")
}

fn look(d: &mut HandDetector, img: &Mat) -> Sight {
    sight::look(
        d,
        img,
        &ClassifierConfig::default(),
        &Calibration::default(),
    )
    .unwrap()
}

/// Image direction as an angle, degrees counter-clockwise from the image's right (y up).
fn angle_deg(d: [f64; 2]) -> f64 {
    (-d[1]).atan2(d[0]).to_degrees()
}

fn angle_between(a: f64, b: f64) -> f64 {
    ((a - b + 540.0).rem_euclid(360.0) - 180.0).abs()
}

fn rotate(img: &Mat, code: i32) -> Mat {
    let mut out = Mat::default();
    core::rotate(img, &mut out, code).unwrap();
    out
}

fn mirror(img: &Mat) -> Mat {
    let mut out = Mat::default();
    core::flip(img, &mut out, 1).unwrap();
    out
}

fn open_hand_direction(d: &mut HandDetector, img: &Mat, what: &str) -> f64 {
    let s = look(d, img);
    assert!(!s.hands.is_empty(), "{what}: no hand found");
    assert_eq!(
        s.gesture,
        Some(Gesture::OpenHand),
        "{what}: {:?}",
        s.hands[0].classified
    );
    angle_deg(s.image_direction.unwrap())
}

/// Knuckle → tip of each finger (index, middle, ring, little), degrees as `angle_deg`.
fn finger_angles(s: &Sight) -> Vec<f64> {
    let lm = &s.hands[0].hand.landmarks;
    [5, 9, 13, 17]
        .iter()
        .map(|&k| angle_deg([lm[k + 3][0] - lm[k][0], lm[k + 3][1] - lm[k][1]]))
        .collect()
}

#[test]
fn the_open_hands_are_found_and_point_to_the_images_right() {
    let mut d = detector();
    // handSrc: within the 15° (measured −2.6°). handDst's fingers
    // fan out downwards, from −8° (index) to −30° (little finger), so the
    // open hand's direction (wrist and knuckles → fingertips) is −21°
    // there: right, but not within 15°; it is held to 25°.
    for (name, tolerance) in [("handSrc.jpg", 15.0), ("handDst.jpg", 25.0)] {
        let img = fixture(name);
        let a = open_hand_direction(&mut d, &img, name);
        let fingers = finger_angles(&look(&mut d, &img));
        eprintln!("{name}: open hand at {a:.1}° (0 = image right), fingers at {fingers:.1?}");
        assert!(angle_between(a, 0.0) <= tolerance, "{name}: {a:.1}°");
        assert!(
            fingers.iter().all(|f| angle_between(*f, 0.0) <= 35.0),
            "{name}: every finger points right: {fingers:.1?}"
        );
    }
}

#[test]
fn the_one_small_hand_in_the_football_scene_is_found() {
    let mut d = detector();
    let img = fixture("messi5.jpg");
    let s = look(&mut d, &img);
    assert_eq!(
        s.hands.len(),
        1,
        "{:?}",
        s.hands.iter().map(|h| h.hand.crop).collect::<Vec<_>>()
    );
    // His left hand, stretched out to the image's right at about (360, 160).
    let [cx, cy, size, _] = s.hands[0].hand.crop;
    assert!(
        (cx - 360.0).abs() < 40.0 && (cy - 160.0).abs() < 40.0 && size < 120.0,
        "crop {cx:.0}, {cy:.0}, {size:.0}"
    );
}

#[test]
fn rotated_and_mirrored_photos_give_the_rotated_and_mirrored_direction() {
    let mut d = detector();
    for name in ["handSrc.jpg", "handDst.jpg"] {
        let img = fixture(name);
        let base = open_hand_direction(&mut d, &img, name);
        let cases = [
            (
                "rotated 90° clockwise",
                rotate(&img, core::ROTATE_90_CLOCKWISE),
                base - 90.0,
            ),
            ("rotated 180°", rotate(&img, core::ROTATE_180), base + 180.0),
            (
                "rotated 90° counter-clockwise",
                rotate(&img, core::ROTATE_90_COUNTERCLOCKWISE),
                base + 90.0,
            ),
            ("mirrored", mirror(&img), 180.0 - base),
        ];
        for (what, im, expect) in cases {
            let a = open_hand_direction(&mut d, &im, &format!("{name} {what}"));
            eprintln!("{name} {what}: {a:.1}°, expected {expect:.1}°");
            assert!(
                angle_between(a, expect) <= 5.0,
                "{name} {what}: {a:.1}° vs {expect:.1}°"
            );
        }
    }
}

#[test]
fn there_is_no_hand_in_the_fruit_bowl() {
    let mut d = detector();
    let s = look(&mut d, &fixture("fruits.jpg"));
    assert!(
        s.hands.is_empty(),
        "{:?}",
        s.hands
            .iter()
            .map(|h| (h.hand.palm_score, h.hand.presence))
            .collect::<Vec<_>>()
    );
    assert_eq!(s.gesture, None);
}
