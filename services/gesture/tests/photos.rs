//! The hand pipeline on real photos (OpenCV's documentation images in
//! ../shared/fixtures/images, see SOURCE.md), with the models that
//! tools/setup.d/60-gesture.sh produced.

use crate::support;

use support::{angle_between, angle_deg, detector, fixture, look, open_hand_direction};

use hint_gesture::sight::Sight;

/// The direction a person reads off each photo, degrees (0 = the image's
/// right, counter-clockwise positive). Read by eye: the fingertip-to-knuckle
/// line of each extended finger, averaged over the four fingers.
/// handSrc: index about +11°, middle 0°, ring −1°, little finger −18°.
/// handDst: the fingers fan downwards, index about −11°, middle −20°,
/// ring −20°, little finger −26°.
const LABELLED: [(&str, f64); 2] = [("handSrc.jpg", -3.0), ("handDst.jpg", -19.0)];

/// How far the open hand's direction (wrist and knuckles → fingertips) may
/// be from a person's reading of the photo.
const LABEL_TOLERANCE_DEG: f64 = 10.0;

/// Knuckle → tip of each finger (index, middle, ring, little), degrees as `angle_deg`.
fn finger_angles(s: &Sight) -> Vec<f64> {
    let lm = &s.hands[0].hand.landmarks;
    [5, 9, 13, 17]
        .iter()
        .map(|&k| angle_deg([lm[k + 3][0] - lm[k][0], lm[k + 3][1] - lm[k][1]]))
        .collect()
}

#[test]
fn the_open_hands_point_where_a_person_reads_them_to() {
    let mut d = detector();
    for (name, label) in LABELLED {
        let img = fixture(name);
        let a = open_hand_direction(&mut d, &img, name);
        let fingers = finger_angles(&look(&mut d, &img));
        eprintln!("{name}: open hand at {a:.1}°, labelled {label}°, fingers at {fingers:.1?}");
        assert!(
            angle_between(a, label) <= LABEL_TOLERANCE_DEG,
            "{name}: {a:.1}° vs the labelled {label}°"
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
