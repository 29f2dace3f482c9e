//! One frame's worth of seeing: the hands, how each is classified, and the
//! directing gesture (the first hand that makes one) in image and world.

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
}

impl Sight {
    pub fn directing(&self) -> Option<(Gesture, [f64; 2])> {
        Some((self.gesture?, self.world_direction?))
    }

    pub fn caption(&self) -> String {
        match (self.gesture, self.image_direction) {
            (Some(g), Some(d)) => format!(
                "{} {:.0} deg (image, ccw from right)",
                g.name(),
                (-d[1]).atan2(d[0]).to_degrees()
            ),
            _ => format!("{} hand(s), no directing gesture", self.hands.len()),
        }
    }
}

pub fn look(
    detector: &mut HandDetector,
    frame: &Mat,
    classifier: &ClassifierConfig,
    calibration: &Calibration,
) -> anyhow::Result<Sight> {
    let hands: Vec<SeenHand> = detector
        .detect(frame)?
        .into_iter()
        .map(|hand| {
            let classified = classify::classify(&hand.landmarks, classifier);
            SeenHand { hand, classified }
        })
        .collect();
    let first = hands.iter().find(|h| h.classified.gesture.is_some());
    let gesture = first.and_then(|h| h.classified.gesture);
    let image_direction = first.and_then(|h| h.classified.direction);
    Ok(Sight {
        gesture,
        image_direction,
        world_direction: image_direction.map(|d| calibration.image_to_world(d)),
        confidence: first.map_or(0.0, |h| h.hand.presence.clamp(0.0, 1.0)),
        hands,
    })
}
