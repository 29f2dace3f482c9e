//! deploy/lab/real/*.toml (read by real-lab.conf and the systemd units) are
//! what the services accept: each parses with the service's own config type
//! and passes its checks.

use std::path::PathBuf;

fn real(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../deploy/lab/real")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_real_lab_mocap_config_is_one_hint_mocap_accepts() {
    let cfg: hint_mocap::config::MocapConfig =
        hint_runtime::parse_toml(&real("mocap.toml")).unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.rigid_body.as_deref(), Some("SBlimp"));
    assert_eq!(cfg.mode, hint_mocap::config::StreamMode::Multicast);
}

#[test]
fn the_real_lab_scene_is_one_the_filter_accepts() {
    let file: hint_intent::scene::SceneFile =
        hint_runtime::parse_toml(&real("scene.toml")).unwrap();
    assert_eq!(file.to_scene().unwrap().len(), 4);
}
