//! MediaPipe's palm detector, decoded: SSD anchors, box and keypoint
//! regression, score threshold, weighted non-maximum suppression, and the
//! palm → hand crop rule. The numbers are those of MediaPipe's
//! `palm_detection_cpu.pbtxt` / `hand_landmark_cpu.pbtxt` for the *_full models.

use crate::crop::RotatedRect;

/// The detector's square input, pixels.
pub const INPUT_SIZE: usize = 192;
/// 24·24·2 + 12·12·6 anchors.
pub const NUM_ANCHORS: usize = 2016;
/// Per anchor: box (x, y, w, h) and 7 keypoints (x, y).
pub const NUM_COORDS: usize = 18;
const NUM_KEYPOINTS: usize = 7;
/// Keypoint 0 is the wrist, 2 the middle finger's knuckle.
const WRIST: usize = 0;
const MIDDLE_KNUCKLE: usize = 2;

/// One anchor centre in the input square, [0, 1]. The model uses fixed
/// anchor sizes (1 × 1), so only the centre matters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    pub x: f32,
    pub y: f32,
}

/// The SSD anchors of MediaPipe's options (4 layers, strides 8, 16, 16, 16,
/// aspect ratio 1 plus the interpolated one): layers that share a stride
/// share a feature map, two anchors per layer and cell.
pub fn anchors() -> Vec<Anchor> {
    const STRIDES: [usize; 4] = [8, 16, 16, 16];
    let mut out = Vec::with_capacity(NUM_ANCHORS);
    let mut layer = 0;
    while layer < STRIDES.len() {
        let stride = STRIDES[layer];
        let same = STRIDES[layer..]
            .iter()
            .take_while(|&&s| s == stride)
            .count();
        let per_cell = 2 * same;
        let side = INPUT_SIZE.div_ceil(stride);
        for y in 0..side {
            for x in 0..side {
                let a = Anchor {
                    x: (x as f32 + 0.5) / side as f32,
                    y: (y as f32 + 0.5) / side as f32,
                };
                out.extend(std::iter::repeat_n(a, per_cell));
            }
        }
        layer += same;
    }
    out
}

/// A palm in the detector's input square, coordinates in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Palm {
    pub score: f32,
    pub cx: f32,
    pub cy: f32,
    pub w: f32,
    pub h: f32,
    pub keypoints: [[f32; 2]; NUM_KEYPOINTS],
}

impl Palm {
    fn iou(&self, o: &Palm) -> f32 {
        let ix = (self.cx + self.w / 2.0).min(o.cx + o.w / 2.0)
            - (self.cx - self.w / 2.0).max(o.cx - o.w / 2.0);
        let iy = (self.cy + self.h / 2.0).min(o.cy + o.h / 2.0)
            - (self.cy - self.h / 2.0).max(o.cy - o.h / 2.0);
        if ix <= 0.0 || iy <= 0.0 {
            return 0.0;
        }
        let inter = ix * iy;
        inter / (self.w * self.h + o.w * o.h - inter)
    }

    /// The crop the landmark model wants, in the pixels of the image the
    /// detector's input square was cut from (`letterbox`): rotated so the
    /// wrist → middle-knuckle line points up, shifted half a box towards
    /// the fingers, the long side scaled by 2.6.
    pub fn hand_crop(&self, letterbox: &RotatedRect) -> RotatedRect {
        let to_px = |x: f32, y: f32| letterbox.to_image(x as f64, y as f64);
        let (wx, wy) = to_px(self.keypoints[WRIST][0], self.keypoints[WRIST][1]);
        let (mx, my) = to_px(
            self.keypoints[MIDDLE_KNUCKLE][0],
            self.keypoints[MIDDLE_KNUCKLE][1],
        );
        let angle =
            hint_intent::frames::wrap_pi(std::f64::consts::FRAC_PI_2 - (-(my - wy)).atan2(mx - wx));
        let (cx, cy) = to_px(self.cx, self.cy);
        let w = self.w as f64 * letterbox.size;
        let h = self.h as f64 * letterbox.size;
        let centre = RotatedRect {
            cx,
            cy,
            size: 1.0,
            angle,
        };
        // Half a box height "up" in the rotated frame.
        let (sx, sy) = centre.rotate(0.0, -0.5 * h);
        RotatedRect {
            cx: cx + sx,
            cy: cy + sy,
            size: w.max(h) * 2.6,
            angle,
        }
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x.clamp(-100.0, 100.0)).exp())
}

/// Palms scoring at least `min_score`, from the raw outputs (`regressors`
/// [2016 × 18], `scores` [2016]). Wrong-sized outputs give no palm.
pub fn decode(regressors: &[f32], scores: &[f32], anchors: &[Anchor], min_score: f32) -> Vec<Palm> {
    if regressors.len() != anchors.len() * NUM_COORDS || scores.len() != anchors.len() {
        return Vec::new();
    }
    let scale = INPUT_SIZE as f32;
    let mut out = Vec::new();
    for (i, a) in anchors.iter().enumerate() {
        let score = sigmoid(scores[i]);
        if score < min_score || !score.is_finite() {
            continue;
        }
        let r = &regressors[i * NUM_COORDS..(i + 1) * NUM_COORDS];
        let mut keypoints = [[0.0; 2]; NUM_KEYPOINTS];
        for (k, kp) in keypoints.iter_mut().enumerate() {
            *kp = [r[4 + 2 * k] / scale + a.x, r[5 + 2 * k] / scale + a.y];
        }
        let palm = Palm {
            score,
            cx: r[0] / scale + a.x,
            cy: r[1] / scale + a.y,
            w: r[2] / scale,
            h: r[3] / scale,
            keypoints,
        };
        if palm.w > 0.0 && palm.h > 0.0 && r.iter().all(|v| v.is_finite()) {
            out.push(palm);
        }
    }
    out
}

/// MediaPipe's weighted NMS: the best palm absorbs every palm overlapping
/// it by more than `iou` (its box and keypoints become their
/// score-weighted mean; it keeps its own score).
pub fn weighted_nms(mut palms: Vec<Palm>, iou: f32) -> Vec<Palm> {
    palms.sort_by(|a, b| b.score.total_cmp(&a.score));
    let mut out = Vec::new();
    while let Some(best) = palms.first().copied() {
        let (group, rest): (Vec<Palm>, Vec<Palm>) = palms
            .into_iter()
            .partition(|p| best.iou(p) > iou || *p == best);
        palms = rest;
        let total: f32 = group.iter().map(|p| p.score).sum();
        let mut merged = Palm {
            score: best.score,
            cx: 0.0,
            cy: 0.0,
            w: 0.0,
            h: 0.0,
            keypoints: [[0.0; 2]; NUM_KEYPOINTS],
        };
        for p in &group {
            let k = p.score / total;
            merged.cx += k * p.cx;
            merged.cy += k * p.cy;
            merged.w += k * p.w;
            merged.h += k * p.h;
            for (m, q) in merged.keypoints.iter_mut().zip(&p.keypoints) {
                m[0] += k * q[0];
                m[1] += k * q[1];
            }
        }
        out.push(merged);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_2016_anchors_centred_in_their_cells() {
        let a = anchors();
        assert_eq!(a.len(), NUM_ANCHORS);
        assert_eq!(
            a[0],
            Anchor {
                x: 0.5 / 24.0,
                y: 0.5 / 24.0
            }
        );
        assert_eq!(a[1], a[0]);
        assert_eq!(a[2].x, 1.5 / 24.0);
        assert_eq!(
            a[24 * 24 * 2],
            Anchor {
                x: 0.5 / 12.0,
                y: 0.5 / 12.0
            }
        );
        assert_eq!(a[24 * 24 * 2 + 6].x, 1.5 / 12.0);
    }

    fn raw_palm(anchor: usize, dx: f32, score: f32) -> (Vec<f32>, Vec<f32>) {
        let mut reg = vec![0.0; NUM_ANCHORS * NUM_COORDS];
        let mut sc = vec![-50.0; NUM_ANCHORS];
        let r = &mut reg[anchor * NUM_COORDS..];
        r[0] = dx;
        r[2] = 38.4; // 0.2 of the input
        r[3] = 38.4;
        sc[anchor] = score;
        (reg, sc)
    }

    #[test]
    fn a_confident_anchor_decodes_to_its_box_and_the_rest_are_dropped() {
        let a = anchors();
        let (reg, sc) = raw_palm(100, 19.2, 3.0);
        let palms = decode(&reg, &sc, &a, 0.5);
        assert_eq!(palms.len(), 1);
        let p = palms[0];
        assert!((p.cx - (a[100].x + 0.1)).abs() < 1e-6);
        assert!((p.w - 0.2).abs() < 1e-6);
        assert!((p.score - sigmoid(3.0)).abs() < 1e-6);
        assert!(
            decode(&reg[1..], &sc, &a, 0.5).is_empty(),
            "wrong-sized outputs"
        );
    }

    #[test]
    fn overlapping_palms_merge_and_distant_ones_stay() {
        let base = Palm {
            score: 0.9,
            cx: 0.5,
            cy: 0.5,
            w: 0.2,
            h: 0.2,
            keypoints: [[0.5, 0.5]; 7],
        };
        let near = Palm {
            score: 0.6,
            cx: 0.52,
            ..base
        };
        let far = Palm {
            score: 0.7,
            cx: 0.1,
            ..base
        };
        let out = weighted_nms(vec![near, far, base], 0.3);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].score, 0.9);
        assert!(out[0].cx > 0.5 && out[0].cx < 0.52, "{}", out[0].cx);
        assert_eq!(out[1].cx, 0.1);
    }

    #[test]
    fn an_upright_palm_gives_an_unrotated_crop_above_its_centre() {
        let letterbox = RotatedRect {
            cx: 100.0,
            cy: 100.0,
            size: 200.0,
            angle: 0.0,
        };
        let mut kp = [[0.5, 0.5]; 7];
        kp[WRIST] = [0.5, 0.6];
        kp[MIDDLE_KNUCKLE] = [0.5, 0.4];
        let p = Palm {
            score: 0.9,
            cx: 0.5,
            cy: 0.5,
            w: 0.2,
            h: 0.2,
            keypoints: kp,
        };
        let c = p.hand_crop(&letterbox);
        assert!(c.angle.abs() < 1e-4);
        assert!((c.cy - 80.0).abs() < 1e-4 && (c.cx - 100.0).abs() < 1e-4);
        assert!((c.size - 104.0).abs() < 1e-4);
        // Fingers towards the image's right: the crop turns by 90°, its
        // "up" is the image's +x.
        kp[WRIST] = [0.4, 0.5];
        kp[MIDDLE_KNUCKLE] = [0.6, 0.5];
        let c = Palm { keypoints: kp, ..p }.hand_crop(&letterbox);
        assert!(
            (c.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-4,
            "{}",
            c.angle
        );
        assert!((c.cx - 120.0).abs() < 1e-4, "{}", c.cx);
    }
}
