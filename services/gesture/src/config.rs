//! The gesture config (`deploy/lab/gesture*.toml`): every knob with its
//! default; unknown keys and out-of-range values are refused naming the field.

use crate::calibration::Calibration;
use crate::capture::CameraConfig;
use crate::classify::ClassifierConfig;
use crate::hands::DetectorConfig;
use crate::hold::HoldConfig;
use crate::net::Backend;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GestureConfig {
    /// A camera index ("0") or a path OpenCV opens (video file, `frames/%03d.jpg`).
    pub source: String,
    pub backend: Backend,
    /// Folder with the converted models; default: the per-machine cache.
    pub models_dir: Option<PathBuf>,
    /// libonnxruntime.so; default: the per-machine cache.
    pub onnxruntime: Option<PathBuf>,
    /// Inference threads per model.
    pub threads: usize,
    /// The label on every hint.
    pub decoder_id: String,
    /// The bus domain when neither HINT_DOMAIN nor --domain gives one
    /// (`--domain` wins over this; HINT_DOMAIN over both).
    pub domain: Option<String>,
    pub camera: CameraConfig,
    pub detector: DetectorConfig,
    pub classifier: ClassifierConfig,
    pub calibration: Calibration,
    pub hold: HoldConfig,
    pub debug: DebugConfig,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct DebugConfig {
    /// Where annotated frames are written (JPEG); none: no images.
    pub dir: Option<PathBuf>,
    /// Write the frame that completed each hint.
    pub on_hint: bool,
    /// Also every n-th frame (0: never), overwriting `latest.jpg`.
    pub every_n_frames: u32,
}

impl Default for GestureConfig {
    fn default() -> Self {
        Self {
            source: "0".into(),
            backend: Backend::Ort,
            models_dir: None,
            onnxruntime: None,
            threads: 1,
            decoder_id: "mediapipe-hands".into(),
            domain: None,
            camera: CameraConfig::default(),
            detector: DetectorConfig::default(),
            classifier: ClassifierConfig::default(),
            calibration: Calibration::default(),
            hold: HoldConfig::default(),
            debug: DebugConfig::default(),
        }
    }
}

impl GestureConfig {
    pub fn check(&self) -> Result<(), hint_runtime::OutOfRange> {
        hint_runtime::check_ranges(&[(
            "threads",
            self.threads as f64,
            (1..=16).contains(&self.threads),
            "in [1, 16]",
        )])?;
        self.camera.check()?;
        self.detector.check()?;
        self.classifier.check()?;
        self.calibration.check()?;
        self.hold.check()
    }
}

impl hint_service::ServiceConfig for GestureConfig {
    fn validate(&self) -> anyhow::Result<()> {
        Ok(self.check()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_config_is_the_default_and_valid() {
        let c: GestureConfig = hint_runtime::parse_toml("").unwrap();
        assert_eq!(c, GestureConfig::default());
        c.check().unwrap();
        assert_eq!(c.hold.hold_s, 0.5);
    }

    #[test]
    fn the_deploy_configs_load_and_pass_their_checks() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/lab");
        for name in ["real/gesture.toml", "gesture-video.toml", "gesture.toml"] {
            let c: GestureConfig = hint_runtime::load_toml(&root.join(name)).unwrap();
            c.check().unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        let real: GestureConfig = hint_runtime::load_toml(&root.join("real/gesture.toml")).unwrap();
        assert_eq!(real.source, "0", "the lab's webcam");
        assert_eq!(
            real.hold,
            HoldConfig::default(),
            "the file says the defaults"
        );
        assert_eq!(real.classifier, ClassifierConfig::default());
    }

    #[test]
    fn an_unknown_key_is_refused_by_name() {
        let e = hint_runtime::parse_toml::<GestureConfig>("[hold]\nhold_ms = 3\n").unwrap_err();
        assert!(e.contains("hold_ms"), "{e}");
    }

    #[test]
    fn an_out_of_range_value_is_refused_by_name() {
        let c: GestureConfig = hint_runtime::parse_toml("[hold]\nspread_deg = 120\n").unwrap();
        assert_eq!(c.check().unwrap_err().field, "hold.spread_deg");
        let c: GestureConfig =
            hint_runtime::parse_toml("[calibration]\ncamera_yaw_deg = nan\n").unwrap();
        assert_eq!(c.check().unwrap_err().field, "calibration.camera_yaw_deg");
    }
}
