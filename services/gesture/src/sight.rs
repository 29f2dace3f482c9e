//! One frame's worth of seeing: the hands, how each is classified, and the
//! directing gesture in image and world: a hand that directs wins over
//! one that does not; hands that direct different ways cancel out.

use crate::calibration::Calibration;
use crate::classify::{self, Classified, ClassifierConfig, Gesture};
use crate::hands::{Hand, HandDetector};
use opencv::core::Mat;
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct SeenHand {
    #[serde(flatten)]
    pub hand: Hand,
    #[serde(flatten)]
    pub classified: Classified,
}

#[derive(Debug, Clone, Serialize)]
pub struct Sight {
    pub hands: Vec<SeenHand>,
    pub gesture: Option<Gesture>,
    /// Image axes (x right, y down), unit.
    pub image_direction: Option<[f64; 2]>,
    /// World frame after the calibration, unit.
    pub world_direction: Option<[f64; 2]>,
    pub confidence: f32,
    /// Image directions of directing hands that disagree (then there is no
    /// gesture); empty when they agree or only one hand directs.
    pub disagreeing: Vec<[f64; 2]>,
}

impl Sight {
    pub fn directing(&self) -> Option<(Gesture, [f64; 2])> {
        Some((self.gesture?, self.world_direction?))
    }

    /// `disagreeing` as image angles (degrees counter-clockwise from the image's right).
    pub fn disagreeing_deg(&self) -> Vec<f64> {
        self.disagreeing
            .iter()
            .map(|d| (-d[1]).atan2(d[0]).to_degrees())
            .collect()
    }

    pub fn caption(&self) -> String {
        match (self.gesture, self.image_direction) {
            (Some(g), Some(d)) => format!(
                "{} {:.0} deg (image, ccw from right)",
                g.name(),
                (-d[1]).atan2(d[0]).to_degrees()
            ),
            _ if !self.disagreeing.is_empty() => format!(
                "{} hands point different ways ({}): no hint",
                self.disagreeing.len(),
                self.disagreeing_deg()
                    .iter()
                    .map(|a| format!("{a:.0} deg"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            _ => format!("{} hand(s), no directing gesture", self.hands.len()),
        }
    }
}

/// The hands of one frame, classified, and who directs: a directing hand
/// wins over any that direct nowhere; directing hands more than
/// `agree_within_deg` apart (the hold's spread) cancel out, so two people
/// pointing different ways steer nothing. Agreeing hands: the best palm's.
pub fn resolve(hands: Vec<SeenHand>, calibration: &Calibration, agree_within_deg: f64) -> Sight {
    let directing: Vec<&SeenHand> = hands
        .iter()
        .filter(|h| h.classified.gesture.is_some() && h.classified.direction.is_some())
        .collect();
    let dirs: Vec<[f64; 2]> = directing
        .iter()
        .filter_map(|h| h.classified.direction)
        .collect();
    let apart = |a: [f64; 2], b: [f64; 2]| {
        (a[0] * b[0] + a[1] * b[1])
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    };
    let disagree = dirs.iter().enumerate().any(|(i, a)| {
        dirs[i + 1..]
            .iter()
            .any(|b| apart(*a, *b) > agree_within_deg)
    });
    let first = directing.first().filter(|_| !disagree);
    let gesture = first.and_then(|h| h.classified.gesture);
    let image_direction = first.and_then(|h| h.classified.direction);
    Sight {
        gesture,
        image_direction,
        world_direction: image_direction.map(|d| calibration.image_to_world(d)),
        confidence: first.map_or(0.0, |h| h.hand.presence.clamp(0.0, 1.0)),
        disagreeing: if disagree { dirs } else { Vec::new() },
        hands,
    }
}

/// Finds, classifies and resolves the hands of `frame` (see `resolve`).
pub fn look(
    detector: &mut HandDetector,
    frame: &Mat,
    classifier: &ClassifierConfig,
    calibration: &Calibration,
    agree_within_deg: f64,
) -> anyhow::Result<Sight> {
    let hands: Vec<SeenHand> = detector
        .detect(frame)?
        .into_iter()
        .map(|hand| {
            let classified = classify::classify(&hand.landmarks, classifier);
            SeenHand { hand, classified }
        })
        .collect();
    Ok(resolve(hands, calibration, agree_within_deg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::{hand_with_bends, rotated};

    /// A hand found with these landmarks, classified by the default rules.
    fn seen(landmarks: classify::Landmarks) -> SeenHand {
        SeenHand {
            hand: Hand {
                palm_score: 0.9,
                presence: 0.95,
                handedness: 0.9,
                crop: [0.0, 0.0, 200.0, 0.0],
                landmarks,
            },
            classified: classify::classify(&landmarks, &ClassifierConfig::default()),
        }
    }

    /// An open hand whose fingers point `deg` clockwise of the image's top.
    fn open_hand(deg: f64) -> SeenHand {
        seen(rotated(&hand_with_bends([0.0; 4]), deg.to_radians()))
    }

    fn fist() -> SeenHand {
        seen(hand_with_bends([80.0; 4]))
    }

    const SPREAD: f64 = 15.0;

    #[test]
    fn a_directing_hand_wins_over_one_that_directs_nowhere() {
        let cal = Calibration::default();
        let s = resolve(vec![fist(), open_hand(90.0)], &cal, SPREAD);
        assert_eq!(s.gesture, Some(Gesture::OpenHand));
        let d = s.image_direction.unwrap();
        assert!((d[0] - 1.0).abs() < 1e-6, "to the image's right: {d:?}");
        assert!(s.disagreeing.is_empty());
        assert_eq!(s.hands.len(), 2);
    }

    #[test]
    fn two_hands_pointing_the_same_way_direct_together() {
        let cal = Calibration::default();
        let s = resolve(vec![open_hand(90.0), open_hand(100.0)], &cal, SPREAD);
        assert_eq!(s.gesture, Some(Gesture::OpenHand));
        assert!(s.disagreeing.is_empty());
        let a = s.image_direction.unwrap();
        assert!((a[0] - 1.0).abs() < 1e-6, "the best palm's: {a:?}");
    }

    #[test]
    fn two_hands_pointing_different_ways_direct_nowhere() {
        let cal = Calibration::default();
        // 20° apart: more than the hold's spread.
        let s = resolve(vec![open_hand(90.0), open_hand(110.0)], &cal, SPREAD);
        assert_eq!(s.gesture, None);
        assert_eq!(s.directing(), None);
        assert_eq!(s.disagreeing.len(), 2);
        let deg = s.disagreeing_deg();
        assert!(deg[0].abs() < 0.5 && (deg[1] + 20.0).abs() < 0.5, "{deg:?}");
        assert!(s.caption().contains("different ways"), "{}", s.caption());
        // A fist beside them changes nothing.
        let s = resolve(vec![fist(), open_hand(0.0), open_hand(180.0)], &cal, SPREAD);
        assert_eq!((s.gesture, s.disagreeing.len()), (None, 2));
    }
}
