//! What a recording says about itself: software, scene, lab configs, clock.

use crate::clock::WallClock;
use crate::file::MetadataMap;
use std::collections::BTreeMap;
use std::path::Path;

/// The metadata written at the start of a recording. Files that cannot be
/// read are noted as such, not fatal: the recording matters more.
pub fn at_start(
    domain: &str,
    blimp: &str,
    clock: WallClock,
    scene: Option<&Path>,
    lab_config_dir: Option<&Path>,
) -> MetadataMap {
    let mut out = MetadataMap::new();
    let mut software = BTreeMap::new();
    software.insert("hint-record".into(), env!("CARGO_PKG_VERSION").into());
    if let Some(commit) = git_commit() {
        software.insert("git_commit".into(), commit);
    }
    out.insert("hint.software".into(), software);

    let mut recording = BTreeMap::new();
    recording.insert("domain".into(), domain.into());
    // Per-blimp topics (`hint/<blimp>/...`) are recorded for one blimp, under
    // their base names; this says whose they are.
    recording.insert("blimp".into(), blimp.into());
    recording.insert(
        "clock".into(),
        "log and publish times are wall-clock ns; header stamps are CLOCK_MONOTONIC ns; wall = monotonic + monotonic_to_wall_offset_ns".into(),
    );
    recording.insert(
        "monotonic_to_wall_offset_ns".into(),
        clock.offset_ns.to_string(),
    );
    out.insert("hint.recording".into(), recording);

    if let Some(scene) = scene {
        let mut entry = BTreeMap::new();
        entry.insert("path".into(), scene.display().to_string());
        entry.insert("toml".into(), read_or_note(scene));
        out.insert("hint.scene".into(), entry);
    }
    if let Some(dir) = lab_config_dir {
        let mut entry = BTreeMap::new();
        entry.insert("dir".into(), dir.display().to_string());
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        files.retain(|p| p.extension().is_some_and(|e| e == "toml"));
        files.sort();
        for f in files {
            let key = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            entry.insert(key, read_or_note(&f));
        }
        out.insert("hint.lab".into(), entry);
    }
    out
}

fn read_or_note(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| format!("<could not read: {e}>"))
}

/// The commit of the source tree the recorder runs from, if it is a git checkout.
fn git_commit() -> Option<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(dir)
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}
