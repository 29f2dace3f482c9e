//! The live lab with a pointing participant (deploy/supervisord/sim-gesture.conf):
//! hint-participant streams camera frames of the real hand photos, turned
//! towards the target, into the FIFO the real hint-gesture reads; the hints
//! it publishes steer the blimp. A push sends the blimp to one goal, then
//! pointing alone sends it on to another, with hint-gesture killed -9 as
//! that trial begins.

use hint_msgs::{DirectionalHint, EvidenceKind, HintSource};
use hint_system_tests::lab::{wait_until, Lab, LabOptions, GESTURE_SERVICES};
use std::process::Command;
use std::time::Duration;

const TRIAL_TIMEOUT: Duration = Duration::from_secs(240);

#[test]
fn a_push_then_pointing_sends_the_blimp_on_through_hint_gesture_and_survives_its_kill() {
    let lab = Lab::start_with_env(
        "gesture",
        LabOptions {
            targets: Some(vec!["door", "window"]),
            seed: 1,
            conf: "deploy/supervisord/sim-gesture.conf",
            services: &GESTURE_SERVICES,
        },
        // Trial 1: a push (and pointing if the push lands elsewhere);
        // trial 2: pointing alone.
        &[("HINT_STRATEGY", "push+point,point")],
    );

    // Trial 2 has begun: kill hint-gesture before the hand comes up.
    assert!(
        wait_until(TRIAL_TIMEOUT, || lab
            .log("participant")
            .contains("trial started trial=2")),
        "the second trial never began; participant log:\n{}",
        lab.log("participant")
    );
    let old = lab.kill9("gesture");
    let others: Vec<_> = ["sim", "filter", "attention", "push", "radio"]
        .iter()
        .map(|s| (*s, lab.pid(s)))
        .collect();
    let new = lab.wait_restarted("gesture", old, Duration::from_secs(20));
    assert_ne!(new, old);

    let trials = lab.wait_trials(TRIAL_TIMEOUT);
    for (i, target) in ["door", "window"].iter().enumerate() {
        let t = &trials[i];
        assert_eq!(t["target"], *target, "{trials}");
        assert_eq!(t["committed"], *target, "{trials}");
        assert_eq!(t["reached"], true, "{trials}");
    }
    // The pointing came through the real service, after its restart.
    let hints: Vec<DirectionalHint> = lab
        .probe()
        .with(|r| r.hints.iter().map(|h| h.msg).collect());
    let gestures: Vec<&DirectionalHint> = hints
        .iter()
        .filter(|h| h.source() == Ok(HintSource::Gesture))
        .collect();
    assert!(
        !gestures.is_empty(),
        "no hint from hint-gesture: {} hints in all",
        hints.len()
    );
    for h in &gestures {
        assert_eq!(h.decoder.as_str(), Ok("mediapipe-hands"));
    }
    let log = lab.log("gesture");
    let restarted = log.rsplit("hint-gesture starting").next().unwrap_or("");
    assert!(
        log.matches("hint-gesture starting").count() >= 2 && restarted.contains("hint published"),
        "the restarted hint-gesture published no hint:\n{log}"
    );
    // The filter took push evidence first, then the pointed hints.
    let kinds: Vec<EvidenceKind> = lab.probe().with(|r| {
        r.estimates
            .iter()
            .filter_map(|e| e.msg.evidence_kind().ok())
            .filter(|k| *k != EvidenceKind::None)
            .collect()
    });
    let first_push = kinds.iter().position(|k| *k == EvidenceKind::Push);
    let last_hint = kinds.iter().rposition(|k| *k == EvidenceKind::Hint);
    assert!(
        matches!((first_push, last_hint), (Some(p), Some(h)) if p < h),
        "a push, then hints: {kinds:?}"
    );
    // Only hint-gesture was restarted.
    for (s, pid) in others {
        assert_eq!(lab.pid(s), pid, "{s} was restarted");
    }
    lab.finish();
}

/// sim-gesture.conf as supervisord reads it: sim-lab.conf's programs, the
/// gesture service on the run folder's FIFO, the participant pointing into it.
#[test]
fn the_gesture_lab_config_is_the_sim_lab_plus_gesture_and_a_pointing_participant() {
    const READ: &str = r#"
import sys
from supervisor.options import ServerOptions
o = ServerOptions()
o.realize(["-c", sys.argv[1]])
for g in o.process_group_configs:
    for p in g.process_configs:
        print(p.name, p.command, sep="\t")
"#;
    let run_dir = std::env::temp_dir().join(format!("hint-gesture-cfg-{}", std::process::id()));
    std::fs::create_dir_all(run_dir.join("log")).unwrap();
    let out = Command::new(hint_system_tests::python::python())
        .args(["-c", READ])
        .arg(hint_system_tests::repo_root().join("deploy/supervisord/sim-gesture.conf"))
        .env("HINT_RUN_DIR", &run_dir)
        .env("HINT_DOMAIN", "cfgcheck")
        .env("HINT_BIN_DIR", "/opt/hint/bin")
        .env("HINT_TARGETS", "window")
        .env("HINT_SEED", "0")
        .env("HINT_PARTICIPANT_AUTOSTART", "true")
        .env("HINT_STRATEGY", "push+point")
        .output()
        .expect("the venv's python3 with supervisor");
    let _ = std::fs::remove_dir_all(&run_dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let command = |name: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{name}\t")))
            .unwrap_or_else(|| panic!("no program {name}:\n{text}"))
            .to_string()
    };
    for s in GESTURE_SERVICES {
        command(s);
    }
    let fifo = run_dir.join("camera.mjpeg").display().to_string();
    assert!(command("gesture").contains(&format!("--source fifo:{fifo}")));
    let participant = command("participant");
    for flag in [
        "--strategy push+point",
        &format!("--camera {fifo}"),
        "--gesture-config",
    ] {
        assert!(participant.contains(flag), "{participant}");
    }
}
