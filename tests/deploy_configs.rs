//! The deployment files are what they claim: supervisord reads both configs
//! with every service restarting and logging on its own, the systemd units
//! pass `systemd-analyze verify`, and deploy/iceoryx2.toml is one iceoryx2
//! accepts.

use hint_bus::{Bus, BusConfig, Domain};
use hint_system_tests::repo_root;
use std::path::Path;
use std::process::Command;

/// Parses a supervisord config the way supervisord does and prints, per
/// program: name, autorestart, stdout log file, environment.
const READ_CONFIG: &str = r#"
import sys
from supervisor.options import ServerOptions
o = ServerOptions()
o.realize(["-c", sys.argv[1]])
for g in o.process_group_configs:
    for p in g.process_configs:
        env = ",".join(sorted(f"{k}={v}" for k, v in (p.environment or {}).items()))
        print(p.name, p.autorestart, p.stdout_logfile, env, sep="\t")
"#;

fn supervisord_programs(conf: &str, run_dir: &Path) -> Vec<Vec<String>> {
    let out = Command::new(hint_system_tests::python::python())
        .args(["-c", READ_CONFIG])
        .arg(repo_root().join(conf))
        .env("HINT_RUN_DIR", run_dir)
        .env("HINT_DOMAIN", "cfgcheck")
        .env("HINT_BIN_DIR", "/opt/hint/bin")
        .env("HINT_TARGETS", "window")
        .env("HINT_SEED", "0")
        .env("HINT_PARTICIPANT_AUTOSTART", "true")
        .output()
        .expect("the venv's python3 with supervisor (tools/setup.sh installs it)");
    assert!(
        out.status.success(),
        "supervisord refuses {conf}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut rows: Vec<Vec<String>> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| l.split('\t').map(str::to_string).collect())
        .collect();
    rows.sort();
    rows
}

fn check_services(conf: &str, expected: &[&str], run_once: &[&str]) {
    let run_dir = std::env::temp_dir().join(format!("hint-cfgcheck-{}", std::process::id()));
    std::fs::create_dir_all(run_dir.join("log")).unwrap();
    let rows = supervisord_programs(conf, &run_dir);
    let _ = std::fs::remove_dir_all(&run_dir);
    let names: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    let mut want = expected.to_vec();
    want.sort();
    assert_eq!(names, want, "{conf}: programs");
    for r in &rows {
        let (name, autorestart, log, env) = (&r[0], &r[1], &r[2], &r[3]);
        if run_once.contains(&name.as_str()) {
            assert_eq!(autorestart, "False", "{conf}: {name} runs once");
        } else {
            // supervisord's RestartUnconditionally, printed as a class.
            assert!(
                autorestart.contains("RestartUnconditionally"),
                "{conf}: {name}: {autorestart}"
            );
        }
        assert_eq!(
            Path::new(log),
            run_dir.join("log").join(format!("{name}.log")),
            "{conf}: {name} logs to its own file in the run directory"
        );
        assert!(
            env.contains("HINT_DOMAIN=cfgcheck"),
            "{conf}: {name}: {env}"
        );
        assert!(
            env.contains("HINT_ICEORYX2_CONFIG="),
            "{conf}: {name}: {env}"
        );
    }
}

#[test]
fn the_sim_lab_config_runs_every_service_restarting_with_its_own_log() {
    check_services(
        "deploy/supervisord/sim-lab.conf",
        &["sim", "filter", "attention", "push", "radio", "participant"],
        &["participant"],
    );
}

#[test]
fn the_three_blimp_sim_config_runs_a_filter_push_and_radio_per_blimp() {
    let mut services = vec!["sim", "attention", "participant"];
    for b in ["one", "two", "three"] {
        services.extend(
            ["filter", "push", "radio"]
                .iter()
                .map(|s| &*Box::leak(format!("{s}-{b}").into_boxed_str())),
        );
    }
    check_services(
        "deploy/supervisord/sim-multi.conf",
        &services,
        &["participant"],
    );
    let conf =
        std::fs::read_to_string(repo_root().join("deploy/supervisord/sim-multi.conf")).unwrap();
    for b in ["one", "two", "three"] {
        assert!(
            conf.contains(&format!("--blimp {b} ")),
            "{b} has its own services"
        );
        assert!(
            conf.contains(&format!("hint-filter-{b}.ckpt")),
            "{b} has its own checkpoint"
        );
        assert!(
            conf.contains(&format!("hint-radio-{b}.estop")),
            "{b}'s radio has its own e-stop latch"
        );
    }
}

#[test]
fn the_real_lab_config_runs_every_service_restarting_with_its_own_log() {
    check_services(
        "deploy/supervisord/real-lab.conf",
        &[
            "mocap",
            "filter",
            "attention",
            "push",
            "radio",
            "voice",
            "gesture",
        ],
        &[],
    );
}

#[test]
fn the_systemd_units_pass_systemd_analyze_verify() {
    // Not a skip: a machine without it cannot say the units are right
    // (tools/setup.sh installs Debian's `systemd` package, which has it).
    let version = Command::new("systemd-analyze").arg("--version").output();
    assert!(
        version.as_ref().is_ok_and(|o| o.status.success()),
        "systemd-analyze is needed to check deploy/systemd (Debian: apt-get install systemd): {version:?}"
    );
    // verify wants the executables to exist: stub the ones of /opt/hint/bin.
    let dir = std::env::temp_dir().join(format!("hint-units-{}", std::process::id()));
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let mut units = Vec::new();
    for entry in std::fs::read_dir(repo_root().join("deploy/systemd")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.ends_with(".service") || name.ends_with(".target")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        if name.ends_with(".service") {
            assert!(
                text.contains("\nRestart=always\n"),
                "{name}: Restart=always"
            );
            assert!(text.contains("\nRemoveIPC=no\n"), "{name}: RemoveIPC=no");
            for word in text.split_whitespace() {
                if let Some(exe) = word.strip_prefix("ExecStart=/opt/hint/bin/") {
                    let stub = bin.join(exe);
                    std::fs::write(&stub, "#!/bin/sh\n").unwrap();
                    use std::os::unix::fs::PermissionsExt;
                    std::fs::set_permissions(&stub, std::fs::Permissions::from_mode(0o755))
                        .unwrap();
                }
            }
        }
        let unit = dir.join(&name);
        let bin_dir = format!("{}/", bin.display());
        std::fs::write(&unit, text.replace("/opt/hint/bin/", &bin_dir)).unwrap();
        units.push(unit);
    }
    assert!(
        units.len() >= 6,
        "expected the lab's units, found {units:?}"
    );
    let out = Command::new("systemd-analyze")
        .arg("verify")
        .args(&units)
        .output()
        .unwrap();
    let complaints =
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success() && complaints.trim().is_empty(),
        "{complaints}"
    );
}

#[test]
fn iceoryx2_accepts_the_deploy_config_and_a_node_leaves_nothing_behind() {
    let domain = Domain::new(&format!("cfg-iox-{}", std::process::id())).unwrap();
    {
        let mut config = BusConfig::with_fixed_domain("cfg-check", &domain);
        config.iceoryx2_config = Some(repo_root().join("deploy/iceoryx2.toml"));
        let bus = Bus::open(&config).expect("iceoryx2 reads deploy/iceoryx2.toml");
        let publisher = bus.publisher(&hint_msgs::topics::SETPOINT).unwrap();
        publisher
            .publish(hint_msgs::Setpoint::stop(hint_msgs::SetpointMode::Watchdog))
            .unwrap();
    }
    let left = Bus::sweep(&domain).unwrap();
    assert!(left.is_empty(), "{left:?}");
}
