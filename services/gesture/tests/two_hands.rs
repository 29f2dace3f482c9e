//! Two hands in one frame (two photos side by side, as two people before
//! one camera): hands that point the same way direct together, hands that
//! point different ways (further apart than the hold's spread) direct
//! nowhere, and a hand that directs wins over one that does not.

use crate::support;

use hint_gesture::classify::Gesture;
use hint_gesture::hold::HoldConfig;
use support::{angle_between, angle_deg, detector, fixture, look, open_hand, side_by_side, turned};

#[test]
fn two_hands_pointing_the_same_way_direct_that_way() {
    let mut d = detector();
    let img = fixture("handSrc.jpg");
    let alone = open_hand(&mut d, &img).unwrap();
    let s = look(&mut d, &side_by_side(&img, &img));
    assert_eq!(s.hands.len(), 2, "both hands found: {:?}", s.caption());
    assert_eq!(s.gesture, Some(Gesture::OpenHand), "{}", s.caption());
    let a = angle_deg(s.image_direction.unwrap());
    eprintln!("two hands side by side: {a:.1}° (each alone {alone:.1}°)");
    assert!(angle_between(a, alone) <= 5.0, "{a:.1}° vs {alone:.1}°");
}

#[test]
fn two_hands_pointing_different_ways_direct_nowhere() {
    let mut d = detector();
    let img = fixture("handSrc.jpg");
    let alone = open_hand(&mut d, &img).unwrap();
    let spread = HoldConfig::default().spread_deg;
    // One hand as it is, the other turned a quarter turn up.
    for turn in [90.0, -90.0] {
        let s = look(&mut d, &side_by_side(&img, &turned(&img, turn)));
        eprintln!("a hand and one turned {turn}°: {}", s.caption());
        assert_eq!(s.hands.len(), 2, "both hands found: {}", s.caption());
        assert_eq!(s.gesture, None, "{}", s.caption());
        assert_eq!(s.directing(), None);
        let mut seen = s.disagreeing_deg();
        seen.sort_by(|a, b| angle_between(*a, alone).total_cmp(&angle_between(*b, alone)));
        assert_eq!(seen.len(), 2, "{seen:?}");
        assert!(angle_between(seen[0], alone) <= 5.0, "{seen:?}");
        assert!(angle_between(seen[1], alone + turn) <= 5.0, "{seen:?}");
        assert!(angle_between(seen[0], seen[1]) > spread);
    }
}
