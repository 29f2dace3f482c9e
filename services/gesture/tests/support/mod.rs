//! What the gesture tests share: the photos of ../shared/fixtures/images.

use opencv::core::Mat;
use opencv::imgcodecs;
use opencv::prelude::*;
use std::path::PathBuf;

/// A fixture photo as a BGR image (the repository's ../shared beside it).
pub fn fixture(name: &str) -> Mat {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/fixtures/images")
        .join(name);
    let m = imgcodecs::imread(&path, imgcodecs::IMREAD_COLOR).unwrap();
    assert!(!m.empty(), "{} is missing", path.display());
    m
}
