//! Where the converted models and ONNX Runtime are: the config's folder if
//! it names one, else the per-machine cache that models/fetch.sh fills.

use crate::net::Backend;
use std::path::{Path, PathBuf};
use thiserror::Error;

pub const PALM_MODEL: &str = "palm_detection_full";
pub const LANDMARK_MODEL: &str = "hand_landmark_full";

#[derive(Debug, Error)]
#[error("{what} not found (looked in: {looked}); run `bash tools/setup.d/60-gesture.sh` (or services/gesture/models/fetch.sh), or set `models_dir` in the config")]
pub struct NotFound {
    pub what: String,
    pub looked: String,
}

/// The cache folders looked in, in order: $HINT_GESTURE_CACHE (as
/// fetch.sh), ${XDG_CACHE_HOME:-$HOME/.cache}/hint/gesture, then
/// /var/cache/hint/gesture (for a service user without a home).
pub fn cache_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("HINT_GESTURE_CACHE").filter(|d| !d.is_empty()) {
        dirs.push(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()) {
        dirs.push(PathBuf::from(d).join("hint/gesture"));
    }
    if let Some(h) = std::env::var_os("HOME").filter(|d| !d.is_empty()) {
        dirs.push(PathBuf::from(h).join(".cache/hint/gesture"));
    }
    dirs.push(PathBuf::from("/var/cache/hint/gesture"));
    dirs
}

fn first_existing(candidates: Vec<PathBuf>, what: &str) -> Result<PathBuf, NotFound> {
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| NotFound {
            what: what.to_string(),
            looked: candidates
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

fn roots(configured: Option<&Path>) -> Vec<PathBuf> {
    match configured {
        Some(d) => vec![d.to_path_buf()],
        None => cache_dirs(),
    }
}

/// A model's file for a backend (`<name>.onnx`, or `<name>.dnn.onnx` for OpenCV's dnn).
pub fn model(configured: Option<&Path>, name: &str, backend: Backend) -> Result<PathBuf, NotFound> {
    let file = match backend {
        Backend::Ort => format!("{name}.onnx"),
        Backend::OpencvDnn => format!("{name}.dnn.onnx"),
    };
    let c = roots(configured)
        .into_iter()
        .flat_map(|r| [r.join("models").join(&file), r.join(&file)])
        .collect();
    first_existing(c, &file)
}

/// libonnxruntime.so: the config's path, or `onnxruntime/libonnxruntime.so` in a cache folder.
pub fn onnxruntime(configured: Option<&Path>) -> Result<PathBuf, NotFound> {
    let c = match configured {
        Some(p) => vec![p.to_path_buf()],
        None => cache_dirs()
            .into_iter()
            .map(|r| r.join("onnxruntime/libonnxruntime.so"))
            .collect(),
    };
    first_existing(c, "libonnxruntime.so")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_model_names_where_it_looked_and_what_to_run() {
        let dir = std::env::temp_dir().join(format!("hint-gesture-nomodel-{}", std::process::id()));
        let e = model(Some(&dir), PALM_MODEL, Backend::Ort).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("palm_detection_full.onnx") && msg.contains(&dir.display().to_string()),
            "{msg}"
        );
        assert!(msg.contains("60-gesture.sh"), "{msg}");
    }

    #[test]
    fn a_configured_folder_is_used_with_or_without_models_inside() {
        let dir = std::env::temp_dir().join(format!("hint-gesture-models-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("models")).unwrap();
        std::fs::write(dir.join("models/hand_landmark_full.dnn.onnx"), b"x").unwrap();
        std::fs::write(dir.join("palm_detection_full.onnx"), b"x").unwrap();
        assert_eq!(
            model(Some(&dir), LANDMARK_MODEL, Backend::OpencvDnn).unwrap(),
            dir.join("models/hand_landmark_full.dnn.onnx")
        );
        assert_eq!(
            model(Some(&dir), PALM_MODEL, Backend::Ort).unwrap(),
            dir.join("palm_detection_full.onnx")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
