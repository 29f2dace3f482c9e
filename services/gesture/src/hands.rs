//! The hand pipeline on one frame: palm detection on the letterboxed frame →
//! the rotated crop of each palm → 21 landmarks and hand presence, in the
//! frame's pixels.

use crate::classify::Landmarks;
use crate::crop::{self, RotatedRect};
use crate::models::{self, LANDMARK_MODEL, PALM_MODEL};
use crate::net::{self, Backend, Net, OrtRuntime};
use crate::palm::{self, Anchor};
use opencv::core::Mat;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The landmark model's square input, pixels.
pub const LANDMARK_INPUT: usize = 224;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectorConfig {
    /// Palms scoring below this are not considered (MediaPipe: 0.5).
    pub min_palm_score: f32,
    /// Palms overlapping more than this (IoU) are one palm.
    pub nms_iou: f32,
    /// Crops whose hand-presence score is below this hold no hand.
    pub min_presence: f32,
    /// At most this many hands per frame, best palm first.
    pub max_hands: usize,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            min_palm_score: 0.5,
            nms_iou: 0.3,
            min_presence: 0.5,
            max_hands: 2,
        }
    }
}

impl DetectorConfig {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        let unit = |v: f32| (0.0..=1.0).contains(&v);
        hint_runtime::check_ranges(&[
            (
                "detector.min_palm_score",
                self.min_palm_score as f64,
                unit(self.min_palm_score),
                "in [0, 1]",
            ),
            (
                "detector.nms_iou",
                self.nms_iou as f64,
                unit(self.nms_iou),
                "in [0, 1]",
            ),
            (
                "detector.min_presence",
                self.min_presence as f64,
                unit(self.min_presence),
                "in [0, 1]",
            ),
            (
                "detector.max_hands",
                self.max_hands as f64,
                (1..=4).contains(&self.max_hands),
                "in [1, 4]",
            ),
        ])
    }
}

/// One hand found in a frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hand {
    pub palm_score: f32,
    pub presence: f32,
    /// The model's handedness score (MediaPipe: > 0.5 is a right hand, as
    /// seen in an unmirrored image).
    pub handedness: f32,
    /// The landmark model's crop: centre, side and turn (radians) in the frame.
    pub crop: [f64; 4],
    pub landmarks: Landmarks,
}

pub struct HandDetector {
    palm_net: Box<dyn Net>,
    landmark_net: Box<dyn Net>,
    anchors: Vec<Anchor>,
    cfg: DetectorConfig,
    input: Vec<f32>,
}

/// The model's hand presence and handedness are probabilities already; a
/// graph that gives logits instead is mapped through a sigmoid.
fn probability(v: f32) -> f32 {
    if (0.0..=1.0).contains(&v) {
        v
    } else {
        1.0 / (1.0 + (-v).exp())
    }
}

impl HandDetector {
    /// Loads both models (and, for `ort`, the runtime).
    pub fn open(
        backend: Backend,
        models_dir: Option<&Path>,
        onnxruntime: Option<&Path>,
        threads: usize,
        cfg: DetectorConfig,
    ) -> anyhow::Result<Self> {
        // OpenCV's own pool for the warps: the crops are small, and its
        // workers would only compete with inference for the two cores.
        opencv::core::set_num_threads(threads.max(1) as i32)?;
        let runtime = match backend {
            Backend::Ort => Some(OrtRuntime::load(&models::onnxruntime(onnxruntime)?)?),
            Backend::OpencvDnn => None,
        };
        let palm_path = models::model(models_dir, PALM_MODEL, backend)?;
        let landmark_path = models::model(models_dir, LANDMARK_MODEL, backend)?;
        let palm_net = net::open(backend, runtime.as_ref(), &palm_path, threads)?;
        let landmark_net = net::open(backend, runtime.as_ref(), &landmark_path, threads)?;
        tracing::info!(backend = backend.name(), palm = %palm_path.display(), landmarks = %landmark_path.display(), "hand models loaded");
        Ok(Self {
            palm_net,
            landmark_net,
            anchors: palm::anchors(),
            cfg,
            input: Vec::new(),
        })
    }

    pub fn config(&self) -> DetectorConfig {
        self.cfg
    }

    /// New thresholds for the frames to come (the models stay loaded: ONNX
    /// Runtime allows one environment per process).
    pub fn set_config(&mut self, cfg: DetectorConfig) {
        self.cfg = cfg;
    }

    /// The palms in the letterboxed frame, best first; `smoothed`: the
    /// frame low-passed before it is shrunk into the detector's square.
    fn palms(
        &mut self,
        frame: &Mat,
        letterbox: &RotatedRect,
        smoothed: bool,
    ) -> anyhow::Result<Vec<palm::Palm>> {
        let square = if smoothed {
            crop::crop(frame, letterbox, palm::INPUT_SIZE)?
        } else {
            crop::crop_sharp(frame, letterbox, palm::INPUT_SIZE)?
        };
        crop::to_nchw_rgb(&square, &mut self.input)?;
        let out = self
            .palm_net
            .run(&self.input, palm::INPUT_SIZE, &["regressors", "scores"])?;
        let palms = palm::decode(&out[0], &out[1], &self.anchors, self.cfg.min_palm_score);
        Ok(palm::weighted_nms(palms, self.cfg.nms_iou))
    }

    /// The hands in a BGR frame, best palm first. The palm detector looks
    /// at the frame as it is (a small, far hand keeps its detail); if it
    /// finds no palm there it looks again at the frame low-passed, as a dim
    /// camera's sensor noise, sampled straight into 192×192, hides every
    /// palm from it (a frame without a hand costs a second palm pass).
    pub fn detect(&mut self, frame: &Mat) -> anyhow::Result<Vec<Hand>> {
        let letterbox = RotatedRect::letterbox(frame.cols(), frame.rows());
        let mut palms = self.palms(frame, &letterbox, false)?;
        if palms.is_empty() {
            palms = self.palms(frame, &letterbox, true)?;
        }
        let mut hands = Vec::new();
        for p in palms.iter().take(self.cfg.max_hands) {
            let rect = p.hand_crop(&letterbox);
            if !(rect.size.is_finite() && rect.size > 1.0) {
                continue;
            }
            let hand_img = crop::crop(frame, &rect, LANDMARK_INPUT)?;
            crop::to_nchw_rgb(&hand_img, &mut self.input)?;
            let out = self.landmark_net.run(
                &self.input,
                LANDMARK_INPUT,
                &["landmarks", "presence", "handedness"],
            )?;
            let (raw, presence, handedness) =
                (&out[0], out[1].first().copied(), out[2].first().copied());
            let (Some(presence), Some(handedness)) = (presence, handedness) else {
                continue;
            };
            let presence = probability(presence);
            if raw.len() != 63 || presence < self.cfg.min_presence {
                continue;
            }
            let n = LANDMARK_INPUT as f64;
            let mut landmarks = [[0.0; 3]; 21];
            for (i, l) in landmarks.iter_mut().enumerate() {
                let (x, y) = rect.to_image(raw[3 * i] as f64 / n, raw[3 * i + 1] as f64 / n);
                *l = [x, y, raw[3 * i + 2] as f64 / n * rect.size];
            }
            hands.push(Hand {
                palm_score: p.score,
                presence,
                handedness: probability(handedness),
                crop: [rect.cx, rect.cy, rect.size, rect.angle],
                landmarks,
            });
        }
        Ok(hands)
    }
}
