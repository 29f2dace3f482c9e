//! Which directing gesture 21 hand landmarks make, and where it points in
//! the image. MediaPipe's layout: 0 wrist; thumb 1–4; index 5–8 (knuckle,
//! middle joints, tip); middle 9–12; ring 13–16; little 17–20.

use serde::{Deserialize, Serialize};

/// x, y in frame pixels (y down), z the model's relative depth in the same scale.
pub type Landmarks = [[f64; 3]; 21];

pub const WRIST: usize = 0;
/// First landmark (the knuckle) of index, middle, ring and little finger.
pub const FINGERS: [usize; 4] = [5, 9, 13, 17];
pub const INDEX_KNUCKLE: usize = 5;
pub const INDEX_TIP: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gesture {
    /// Index extended, the others curled: knuckle (5) → tip (8).
    IndexPointing,
    /// All four fingers extended: wrist and knuckles → fingertips.
    OpenHand,
}

impl Gesture {
    pub fn name(self) -> &'static str {
        match self {
            Self::IndexPointing => "index-pointing",
            Self::OpenHand => "open-hand",
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ClassifierConfig {
    pub index_pointing: bool,
    pub open_hand: bool,
    /// A finger is extended when its joints bend less than this in total
    /// (degrees; knuckle, middle and end joint).
    pub extended_max_bend_deg: f64,
    /// A finger is curled when they bend more than this; between the two it
    /// is neither (a relaxed or half-closed hand directs nowhere).
    pub curled_min_bend_deg: f64,
    /// The pointing vector seen in the image must be at least this fraction
    /// of the palm's length (wrist → middle knuckle), else the hand points
    /// at or away from the camera and its image direction means little.
    pub min_length_palms: f64,
}

impl Default for ClassifierConfig {
    fn default() -> Self {
        Self {
            index_pointing: true,
            open_hand: true,
            extended_max_bend_deg: 60.0,
            curled_min_bend_deg: 120.0,
            min_length_palms: 0.5,
        }
    }
}

impl ClassifierConfig {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        let (e, c) = (self.extended_max_bend_deg, self.curled_min_bend_deg);
        hint_runtime::check_ranges(&[
            (
                "classifier.extended_max_bend_deg",
                e,
                (0.0..=270.0).contains(&e),
                "in [0, 270] degrees",
            ),
            (
                "classifier.curled_min_bend_deg",
                c,
                c >= e && c <= 270.0,
                "in [extended_max_bend_deg, 270] degrees",
            ),
            (
                "classifier.min_length_palms",
                self.min_length_palms,
                self.min_length_palms >= 0.0,
                "≥ 0",
            ),
        ])
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FingerState {
    Extended,
    Curled,
    Between,
}

/// What the classifier saw: each finger's bend and state, and the gesture
/// with its direction in the image (x right, y down; unit) if one is made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classified {
    pub bend_deg: [f64; 4],
    pub fingers: [FingerState; 4],
    pub gesture: Option<Gesture>,
    pub direction: Option<[f64; 2]>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn angle(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let n = norm(a) * norm(b);
    if n == 0.0 {
        return 0.0;
    }
    (d / n).clamp(-1.0, 1.0).acos()
}

/// Total bend of the finger starting at knuckle `k`: the angles between its
/// successive bones, the first one measured from the wrist → knuckle line.
fn bend(lm: &Landmarks, k: usize) -> f64 {
    let pts = [lm[WRIST], lm[k], lm[k + 1], lm[k + 2], lm[k + 3]];
    (0..3)
        .map(|i| angle(sub(pts[i + 1], pts[i]), sub(pts[i + 2], pts[i + 1])))
        .sum::<f64>()
        .to_degrees()
}

fn mean2(lm: &Landmarks, idx: &[usize]) -> [f64; 2] {
    let n = idx.len() as f64;
    let s = idx
        .iter()
        .fold([0.0, 0.0], |s, &i| [s[0] + lm[i][0], s[1] + lm[i][1]]);
    [s[0] / n, s[1] / n]
}

pub fn classify(lm: &Landmarks, cfg: &ClassifierConfig) -> Classified {
    let mut bend_deg = [0.0; 4];
    let mut fingers = [FingerState::Between; 4];
    for (f, &k) in FINGERS.iter().enumerate() {
        bend_deg[f] = bend(lm, k);
        // A finger folded back over the palm can look straight; its tip is
        // then nearer the wrist than its middle joint.
        let reaches = norm(sub(lm[k + 3], lm[WRIST])) > norm(sub(lm[k + 1], lm[WRIST]));
        fingers[f] = if bend_deg[f] <= cfg.extended_max_bend_deg && reaches {
            FingerState::Extended
        } else if bend_deg[f] >= cfg.curled_min_bend_deg || !reaches {
            FingerState::Curled
        } else {
            FingerState::Between
        };
    }
    use FingerState::{Curled, Extended};
    let (gesture, from, to) = if cfg.open_hand && fingers.iter().all(|&f| f == Extended) {
        let base = mean2(lm, &[WRIST, 5, 9, 13, 17]);
        (Some(Gesture::OpenHand), base, mean2(lm, &[8, 12, 16, 20]))
    } else if cfg.index_pointing
        && fingers[0] == Extended
        && fingers[1..].iter().all(|&f| f == Curled)
    {
        (
            Some(Gesture::IndexPointing),
            mean2(lm, &[INDEX_KNUCKLE]),
            mean2(lm, &[INDEX_TIP]),
        )
    } else {
        (None, [0.0; 2], [0.0; 2])
    };
    let palm = norm(sub(lm[9], lm[WRIST]));
    let d = [to[0] - from[0], to[1] - from[1]];
    let len = d[0].hypot(d[1]);
    let direction = (gesture.is_some() && len > 0.0 && len >= cfg.min_length_palms * palm)
        .then(|| [d[0] / len, d[1] / len]);
    Classified {
        bend_deg,
        fingers,
        gesture: gesture.filter(|_| direction.is_some()),
        direction,
    }
}

/// Hand-made landmark sets for tests: a right hand seen palm-on, fingers
/// up the image (−y), each finger bent by the given angle at each of its
/// three joints (0 = straight).
#[cfg(test)]
pub fn hand_with_bends(bends_deg: [f64; 4]) -> Landmarks {
    let mut lm = [[0.0; 3]; 21];
    lm[WRIST] = [0.0, 0.0, 0.0];
    // Thumb out to the side.
    for (i, p) in [
        [-30.0, -20.0],
        [-50.0, -35.0],
        [-65.0, -50.0],
        [-75.0, -65.0],
    ]
    .iter()
    .enumerate()
    {
        lm[1 + i] = [p[0], p[1], 0.0];
    }
    let knuckle_x = [-22.0, -7.0, 8.0, 22.0];
    let bone = [30.0, 20.0, 15.0];
    for f in 0..4 {
        let k = FINGERS[f];
        lm[k] = [knuckle_x[f], -90.0, 0.0];
        // Bend towards the palm (+z, away from the camera... here towards it,
        // the sign does not matter for the angles).
        let mut dir = std::f64::consts::FRAC_PI_2; // pointing up: (0, −1) in y, 0 in z
        let mut p = lm[k];
        for (j, len) in bone.iter().enumerate() {
            dir -= bends_deg[f].to_radians();
            let step = [0.0, -len * dir.sin(), -len * dir.cos()];
            p = [p[0] + step[0], p[1] + step[1], p[2] + step[2]];
            lm[k + 1 + j] = p;
        }
    }
    lm
}

/// A 2D rotation of a landmark set about the wrist (image axes).
#[cfg(test)]
pub fn rotated(lm: &Landmarks, angle: f64) -> Landmarks {
    let (s, c) = angle.sin_cos();
    let mut out = *lm;
    for p in out.iter_mut() {
        let (x, y) = (p[0] - lm[0][0], p[1] - lm[0][1]);
        p[0] = lm[0][0] + c * x - s * y;
        p[1] = lm[0][1] + s * x + c * y;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> ClassifierConfig {
        ClassifierConfig::default()
    }

    fn angle_of(d: [f64; 2]) -> f64 {
        d[1].atan2(d[0]).to_degrees()
    }

    #[test]
    fn an_open_hand_directs_along_its_fingers() {
        let c = classify(&hand_with_bends([0.0, 0.0, 0.0, 0.0]), &cfg());
        assert_eq!(c.gesture, Some(Gesture::OpenHand));
        assert!(
            (angle_of(c.direction.unwrap()) + 90.0).abs() < 1.0,
            "{:?}",
            c.direction
        );
        // Turned so the fingers point to the image's right.
        let c = classify(
            &rotated(&hand_with_bends([0.0; 4]), std::f64::consts::FRAC_PI_2),
            &cfg(),
        );
        assert!(
            angle_of(c.direction.unwrap()).abs() < 1.0,
            "{:?}",
            c.direction
        );
    }

    #[test]
    fn an_index_pointing_hand_directs_along_the_index() {
        let lm = rotated(&hand_with_bends([5.0, 80.0, 80.0, 80.0]), 0.3);
        let c = classify(&lm, &cfg());
        assert_eq!(c.gesture, Some(Gesture::IndexPointing), "{c:?}");
        let expect = (lm[8][1] - lm[5][1])
            .atan2(lm[8][0] - lm[5][0])
            .to_degrees();
        assert!((angle_of(c.direction.unwrap()) - expect).abs() < 1e-9);
    }

    #[test]
    fn a_fist_directs_nowhere() {
        let c = classify(&hand_with_bends([80.0; 4]), &cfg());
        assert_eq!(c.fingers, [FingerState::Curled; 4]);
        assert_eq!(c.gesture, None);
        assert_eq!(c.direction, None);
    }

    #[test]
    fn a_half_closed_hand_directs_nowhere() {
        let c = classify(&hand_with_bends([30.0; 4]), &cfg());
        assert_eq!(c.fingers, [FingerState::Between; 4], "{c:?}");
        assert_eq!(c.gesture, None);
        // Index straight but the others only half closed: not pointing either.
        let c = classify(&hand_with_bends([0.0, 30.0, 30.0, 30.0]), &cfg());
        assert_eq!(c.gesture, None, "{c:?}");
    }

    #[test]
    fn a_gesture_turned_off_in_config_is_not_made() {
        let off = ClassifierConfig {
            open_hand: false,
            ..cfg()
        };
        assert_eq!(classify(&hand_with_bends([0.0; 4]), &off).gesture, None);
        let off = ClassifierConfig {
            index_pointing: false,
            ..cfg()
        };
        assert_eq!(
            classify(&hand_with_bends([5.0, 80.0, 80.0, 80.0]), &off).gesture,
            None
        );
    }

    #[test]
    fn a_hand_pointing_at_the_camera_gives_no_direction() {
        // An open hand tipped 80° about the image's x axis: its fingers come
        // out of the image, so their image direction is short and unreliable.
        let (s, c) = 80f64.to_radians().sin_cos();
        let mut lm = hand_with_bends([0.0; 4]);
        for p in lm.iter_mut() {
            *p = [p[0], c * p[1] - s * p[2], s * p[1] + c * p[2]];
        }
        let seen = classify(&lm, &cfg());
        assert_eq!(
            seen.fingers,
            [FingerState::Extended; 4],
            "the bends are what they were"
        );
        assert_eq!(seen.gesture, None, "{seen:?}");
    }
}
