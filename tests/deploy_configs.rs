//! The deployment files are what they claim: supervisord reads both configs
//! with every service restarting and logging on its own, the systemd units
//! pass `systemd-analyze verify`, deploy/iceoryx2.toml is one iceoryx2
//! accepts, and every launch and lab config agrees with `hint_msgs::graph`
//! (known services, their needed flags, every service a lab's kind needs).

use hint_bus::{Bus, BusConfig, Domain};
use hint_system_tests::{output_ok, repo_root};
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
    let mut command = Command::new(hint_system_tests::python::python());
    command
        .args(["-c", READ_CONFIG])
        .arg(repo_root().join(conf))
        .env("HINT_RUN_DIR", run_dir)
        .env("HINT_DOMAIN", "cfgcheck")
        .env("HINT_BIN_DIR", "/opt/hint/bin")
        .env("HINT_TARGETS", "window")
        .env("HINT_SEED", "0")
        .env("HINT_PARTICIPANT_AUTOSTART", "true");
    let out = output_ok(
        &mut command,
        &format!("supervisord's config check of {conf} (the venv's python3 with supervisor)"),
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

/// sim-lab.conf's programs.
const SIM_LAB_PROGRAMS: [&str; 7] = [
    "sim",
    "filter",
    "attention",
    "push",
    "radio",
    "speak",
    "participant",
];

#[test]
fn the_sim_lab_config_runs_every_service_restarting_with_its_own_log() {
    check_services(
        "deploy/supervisord/sim-lab.conf",
        &SIM_LAB_PROGRAMS,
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
            "speak",
        ],
        &[],
    );
}

#[test]
fn the_voice_swap_config_has_each_decoder_and_its_standby() {
    // voice.conf is an include (no [supervisord] of its own): read as the
    // lab reads it, beside sim-lab.conf.
    let dir = std::env::temp_dir().join(format!("hint-voiceconf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let conf = dir.join("lab-with-voice.conf");
    let deploy = repo_root().join("deploy/supervisord");
    std::fs::write(
        &conf,
        format!(
            "[include]\nfiles = {} {}\n",
            deploy.join("sim-lab.conf").display(),
            deploy.join("voice.conf").display()
        ),
    )
    .unwrap();
    let mut expected = SIM_LAB_PROGRAMS.to_vec();
    for d in [
        "voice-moonshine-en",
        "voice-pocketsphinx-en",
        "voice-vosk-ko",
    ] {
        expected.push(d);
        expected.push(Box::leak(format!("{d}-standby").into_boxed_str()));
    }
    check_services(conf.to_str().unwrap(), &expected, &["participant"]);
    let _ = std::fs::remove_dir_all(&dir);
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

// ---------------------------------------------------------------------------
// Every deploy file against hint_msgs::graph: each launch is of a service the
// table knows, with the flags it says that service needs, and each lab config
// runs every service its kind of lab needs. Plain text, no supervisord: the
// configs are parsed here, so the checker can be run on a broken copy too.

use hint_msgs::graph::{self, LabKind, Process, Role};

/// One program a deploy file launches: where, and its command line.
#[derive(Debug, Clone)]
struct Launch {
    /// `sim-lab.conf [program:radio]`, `hint-radio.service`.
    origin: String,
    command: String,
}

/// Every `[program:*]`'s `command=` (continuation lines, indented, joined).
fn supervisord_launches(file: &str, text: &str) -> Vec<Launch> {
    let mut launches = Vec::new();
    let mut program: Option<String> = None;
    let mut command: Option<String> = None;
    let mut finish = |program: &Option<String>, command: &mut Option<String>| {
        if let (Some(p), Some(c)) = (program, command.take()) {
            launches.push(Launch {
                origin: format!("{file} [program:{p}]"),
                command: c,
            });
        }
    };
    for line in text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with(';') || trimmed.starts_with('#') {
            continue;
        }
        if line.starts_with([' ', '\t']) && !trimmed.is_empty() {
            if let Some(c) = command.as_mut() {
                c.push(' ');
                c.push_str(trimmed);
            }
            continue;
        }
        if trimmed.starts_with('[') {
            finish(&program, &mut command);
            program = trimmed
                .strip_prefix("[program:")
                .and_then(|s| s.strip_suffix(']'))
                .map(str::to_string);
        } else if let Some(c) = trimmed.strip_prefix("command=") {
            if program.is_some() {
                command = Some(c.trim().to_string());
            }
        } else {
            finish(&program, &mut command);
        }
    }
    finish(&program, &mut command);
    launches
}

/// A unit's `ExecStart=` lines (systemd's `-@+!:` prefixes dropped).
fn systemd_launches(file: &str, text: &str) -> Vec<Launch> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("ExecStart="))
        .map(|c| Launch {
            origin: file.to_string(),
            command: c
                .trim_start_matches(['-', '@', '+', '!', ':'])
                .trim()
                .to_string(),
        })
        .collect()
}

/// The hint-* binary a command line runs and the process of the table it
/// is (`hint-radio run` → that process), or why it is none.
fn launched_process(command: &str) -> Result<&'static Process, String> {
    let words: Vec<&str> = command.split_whitespace().collect();
    let Some(at) = words
        .iter()
        .position(|w| w.rsplit('/').next().is_some_and(|b| b.starts_with("hint-")))
    else {
        return Err(format!("launches no hint-* binary: {command}"));
    };
    let binary = words[at].rsplit('/').next().unwrap_or(words[at]);
    let with_subcommand = words
        .get(at + 1)
        .filter(|w| !w.starts_with('-'))
        .and_then(|sub| graph::process(&format!("{binary} {sub}")));
    with_subcommand
        .or_else(|| graph::process(binary))
        .ok_or_else(|| format!("launches {binary}, which hint_msgs::graph does not know"))
}

/// The `--flag` words of a command line (`--flag=value` → `--flag`).
fn flags(command: &str) -> Vec<&str> {
    command
        .split_whitespace()
        .filter(|w| w.starts_with("--"))
        .map(|w| w.split('=').next().unwrap_or(w))
        .collect()
}

/// What is wrong with one launch: an unknown binary, a tool a deploy file
/// should not launch, a flag the table says the service needs but missing.
fn launch_problems(launch: &Launch) -> Vec<String> {
    let process = match launched_process(&launch.command) {
        Ok(p) => p,
        Err(why) => return vec![format!("{}: {why}", launch.origin)],
    };
    let mut problems = Vec::new();
    if process.role != Role::Service {
        problems.push(format!(
            "{}: launches {}, a tool run by hand, not a service",
            launch.origin, process.name
        ));
    }
    let given = flags(&launch.command);
    for needed in process.launch_flags {
        if !given.contains(needed) {
            problems.push(format!(
                "{}: {} without {needed}",
                launch.origin, process.name
            ));
        }
    }
    problems
}

/// What a lab of `kind` made of these launches lacks: a service the table
/// says that kind needs, or, for a service run once per blimp and launched
/// more than once, a `--blimp` of its own for each.
fn lab_problems(lab: &str, kind: LabKind, launches: &[Launch]) -> Vec<String> {
    let mut problems: Vec<String> = launches.iter().flat_map(launch_problems).collect();
    let launched: Vec<(&Process, &Launch)> = launches
        .iter()
        .filter_map(|l| launched_process(&l.command).ok().map(|p| (p, l)))
        .collect();
    for needed in graph::needed_by(kind) {
        if !launched.iter().any(|(p, _)| p.name == needed.name) {
            problems.push(format!(
                "{lab}: a {kind:?} lab needs {}, which it never launches",
                needed.name
            ));
        }
    }
    for process in graph::PROCESSES.iter().filter(|p| p.per_blimp) {
        let blimps: Vec<Option<&str>> = launched
            .iter()
            .filter(|(p, _)| p.name == process.name)
            .map(|(_, l)| {
                let words: Vec<&str> = l.command.split_whitespace().collect();
                words
                    .iter()
                    .position(|w| *w == "--blimp")
                    .and_then(|i| words.get(i + 1).copied())
            })
            .collect();
        let mut distinct = blimps.clone();
        distinct.sort();
        distinct.dedup();
        if blimps.len() > 1 && (distinct.len() != blimps.len() || blimps.contains(&None)) {
            problems.push(format!(
                "{lab}: {} runs once per blimp but its {} launches share a blimp: {blimps:?}",
                process.name,
                blimps.len()
            ));
        }
    }
    problems
}

fn read_deploy(path: &str) -> String {
    std::fs::read_to_string(repo_root().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The files of a deploy folder whose name ends in `suffix`, as repo paths.
fn deploy_files(dir: &str, suffix: &str) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(repo_root().join(dir))
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(suffix))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    files.sort();
    files
}

fn conf_launches(path: &str) -> Vec<Launch> {
    supervisord_launches(path, &read_deploy(path))
}

/// The units hint-lab.target wants, and their launches.
fn systemd_lab_launches(target: &str) -> Vec<Launch> {
    let units: Vec<&str> = target
        .lines()
        .filter_map(|l| l.trim().strip_prefix("Wants="))
        .flat_map(str::split_whitespace)
        .collect();
    units
        .iter()
        .flat_map(|unit| {
            let path = format!("deploy/systemd/{unit}");
            systemd_launches(unit, &read_deploy(&path))
        })
        .collect()
}

/// The lab configs and their kind (the two sim hosts make one lab together).
fn lab_configs() -> Vec<(&'static str, LabKind, Vec<Launch>)> {
    let hosts: Vec<Launch> = [
        "deploy/bridge/supervisord/sim-host-a.conf",
        "deploy/bridge/supervisord/sim-host-b.conf",
    ]
    .iter()
    .flat_map(|f| conf_launches(f))
    .collect();
    vec![
        (
            "sim-lab.conf",
            LabKind::Sim,
            conf_launches("deploy/supervisord/sim-lab.conf"),
        ),
        (
            "sim-multi.conf",
            LabKind::Sim,
            conf_launches("deploy/supervisord/sim-multi.conf"),
        ),
        ("sim-host-a.conf + sim-host-b.conf", LabKind::Sim, hosts),
        (
            "real-lab.conf",
            LabKind::Real,
            conf_launches("deploy/supervisord/real-lab.conf"),
        ),
        (
            "hint-lab.target",
            LabKind::Real,
            systemd_lab_launches(&read_deploy("deploy/systemd/hint-lab.target")),
        ),
    ]
}

#[test]
fn every_deploy_file_launches_known_services_with_the_flags_they_need() {
    let mut launches = Vec::new();
    for dir in ["deploy/supervisord", "deploy/bridge/supervisord"] {
        for path in deploy_files(dir, ".conf") {
            launches.extend(conf_launches(&path));
        }
    }
    for path in deploy_files("deploy/systemd", ".service") {
        let found = systemd_launches(&path, &read_deploy(&path));
        assert_eq!(found.len(), 1, "{path}: one ExecStart=");
        launches.extend(found);
    }
    // Every config and unit has its launches found, not silently none.
    assert!(launches.len() >= 30, "{launches:#?}");
    let problems: Vec<String> = launches.iter().flat_map(launch_problems).collect();
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_lab_config_runs_every_service_its_kind_of_lab_needs() {
    for (lab, kind, launches) in lab_configs() {
        assert!(!launches.is_empty(), "{lab}: no launches found");
        let problems = lab_problems(lab, kind, &launches);
        assert!(problems.is_empty(), "{}", problems.join("\n"));
    }
}

#[test]
fn the_graph_check_rejects_an_unknown_binary_a_missing_service_and_a_missing_flag() {
    let sim_lab = read_deploy("deploy/supervisord/sim-lab.conf");
    let check = |text: &str| {
        lab_problems(
            "edited sim-lab.conf",
            LabKind::Sim,
            &supervisord_launches("edited sim-lab.conf", text),
        )
    };
    assert_eq!(
        check(&sim_lab),
        Vec::<String>::new(),
        "the unedited copy passes"
    );

    // (a) An unknown binary.
    let with_foo = format!(
        "{sim_lab}\n[program:foo]\ncommand=%(ENV_HINT_BIN_DIR)s/hint-foo --config x.toml\nautorestart=true\n"
    );
    let problems = check(&with_foo);
    assert!(
        problems.len() == 1
            && problems[0].contains("hint-foo, which hint_msgs::graph does not know"),
        "{problems:?}"
    );

    // (b) A lab without its radio (the program's command line gone).
    let radio = "%(ENV_HINT_BIN_DIR)s/hint-radio run";
    assert!(sim_lab.contains(radio));
    let without_radio = sim_lab.replace(radio, "/bin/true");
    let problems = check(&without_radio);
    assert!(
        problems
            .iter()
            .any(|p| p.contains("needs hint-radio run, which it never launches")),
        "{problems:?}"
    );

    // (c) The world launched without its scene.
    let sim_scene = "hint-sim --scene %(here)s/../scenes/sim_lab.toml";
    assert!(sim_lab.contains(sim_scene));
    let problems = check(&sim_lab.replace(sim_scene, "hint-sim"));
    assert_eq!(
        problems,
        ["edited sim-lab.conf [program:sim]: hint-sim without --scene"]
    );

    // A tool is no service, and a continuation line is part of the command.
    let problems = check(&sim_lab.replace(
        "[program:participant]",
        "[program:monitor]\ncommand=%(ENV_HINT_BIN_DIR)s/hint-monitor\n\n[program:participant]",
    ));
    assert!(
        problems.len() == 1 && problems[0].contains("hint-monitor, a tool run by hand"),
        "{problems:?}"
    );
    let split = sim_lab.replace("hint-sim --scene", "hint-sim\n    --scene");
    assert_eq!(check(&split), Vec::<String>::new());

    // Two radios for one blimp.
    let second_radio = format!(
        "{sim_lab}\n[program:radio-again]\ncommand=%(ENV_HINT_BIN_DIR)s/hint-radio run --estop-latch x\n"
    );
    let problems = check(&second_radio);
    assert!(
        problems.len() == 1 && problems[0].contains("hint-radio run runs once per blimp"),
        "{problems:?}"
    );

    // systemd: an unknown binary in a unit, and a real lab without mocap.
    let unit = read_deploy("deploy/systemd/hint-push.service")
        .replace("/opt/hint/bin/hint-push", "/opt/hint/bin/hint-foo");
    let problems: Vec<String> = systemd_launches("hint-foo.service", &unit)
        .iter()
        .flat_map(launch_problems)
        .collect();
    assert_eq!(
        problems,
        ["hint-foo.service: launches hint-foo, which hint_msgs::graph does not know"]
    );
    let real = systemd_lab_launches(&read_deploy("deploy/systemd/hint-lab.target"));
    let without_mocap: Vec<Launch> = real
        .into_iter()
        .filter(|l| !l.command.contains("hint-mocap"))
        .collect();
    let problems = lab_problems("edited hint-lab.target", LabKind::Real, &without_mocap);
    assert_eq!(
        problems,
        ["edited hint-lab.target: a Real lab needs hint-mocap, which it never launches"]
    );
}
