//! `--detect`: images looked at offline, one JSON line per image (hands,
//! landmarks, classification, directions, time taken), no bus; annotated
//! copies with `--debug-dir`.

use crate::config::GestureConfig;
use crate::debug;
use crate::service::{open_detector, Eyes};
use anyhow::Result;
use opencv::prelude::MatTraitConst;
use std::path::PathBuf;
use std::time::Instant;

pub fn detect(cfg: &GestureConfig, images: &[PathBuf]) -> Result<()> {
    let mut detector = open_detector(cfg)?;
    for path in images {
        let image = opencv::imgcodecs::imread(path, opencv::imgcodecs::IMREAD_COLOR)?;
        if image.empty() {
            println!(
                "{}",
                serde_json::json!({"file": path, "error": "not an image"})
            );
            continue;
        }
        let t0 = Instant::now();
        let seen = detector.look(&image, cfg)?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut line = serde_json::to_value(&seen)?;
        line["file"] = serde_json::json!(path);
        line["ms"] = serde_json::json!(ms);
        println!("{line}");
        if let Some(dir) = &cfg.debug.dir {
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            debug::write_seen(&dir.join(format!("{name}.debug.jpg")), &image, &seen);
        }
    }
    Ok(())
}
