//! Two hosts linked only by two `hint-bridge`s over Zenoh (mutual TLS,
//! access control from deploy/bridge/zenoh.json5), each with its own
//! iceoryx2 domain, each under its own supervisord
//! (deploy/bridge/supervisord/sim-host-{a,b}.conf):
//!
//! - host A: hint-attention (the cue router), hint-filter, hint-push,
//!   hint-radio, hint-bridge;
//! - host B: hint-sim (the blimp and its mocap), hint-participant, hint-bridge;
//! - host C: two intruding bridges, one without a certificate and one with a
//!   lab-CA certificate the access control does not list.
//!
//! Topics are per blimp (blimp "one", the default): B's cues cross
//! lab-wide (`hint/lab/cue/direction`), A's hint-attention gives each to
//! `hint/one/cue/routed`, which A's filter reads; the blimp's streams cross
//! under keys with its id (`hint/lab/one/filter/estimate`).
//!
//! Network namespaces with veth pairs when possible, else loopback; the
//! test prints which. One test, so the lab is started once.

use crate::support;

use hint_bus::{Bus, BusConfig};
use hint_msgs::{topics, EStop, EvidenceKind, SetpointMode};
use std::time::Duration;
use support::*;

const A_PROGRAMS: [&str; 5] = ["attention", "filter", "push", "radio", "bridge"];
const B_PROGRAMS: [&str; 2] = ["sim", "bridge"];

#[test]
fn two_hosts_fly_a_trial_over_the_bridge_and_refuse_strangers() {
    let _lab_lock = lab_slot();
    let net = Net::setup("hb");
    let dir = run_dir("two-hosts");
    let pki = dir.join("pki");
    let with_lo = |mut v: Vec<String>| {
        v.push("127.0.0.1".into());
        v
    };
    make_pki(
        &pki,
        &[
            ("lab-a", with_lo(net.addrs(Host::A))),
            ("lab-b", with_lo(net.addrs(Host::B))),
            ("guest", with_lo(net.addrs(Host::C))),
        ],
    );
    let (da, db) = (domain("a"), domain("b"));
    let any = if net.is_namespaces() {
        "0.0.0.0"
    } else {
        "127.0.0.1"
    };
    let port_a = net.port(Host::A, 0);
    let port_b = net.port(Host::B, 0);
    let quiet = if net.is_namespaces() {
        ""
    } else {
        " --no-multicast-scouting"
    };
    let env = |config: &str, args: String| {
        vec![
            (
                "HINT_BRIDGE_CONFIG",
                deploy_bridge_config(config, &dir).display().to_string(),
            ),
            ("HINT_PKI_DIR", pki.display().to_string()),
            ("HINT_BRIDGE_ARGS", args),
            ("HINT_TARGETS", "window".to_string()),
            // Seed 11: the calibrated person's first (coarse) push goes 7°
            // off the window, so the trial commits on that push, whatever
            // the bridge restarts do to its glide. Seed 1's went 67° off,
            // at the door: the trial then hung on whether the first
            // correction came before the blimp settled at the door (a new
            // task there), a race that CPU load decided.
            ("HINT_SEED", "11".to_string()),
            ("HINT_PARTICIPANT_AUTOSTART", "false".to_string()),
        ]
    };
    let env_a = env(
        "sim-host-a.toml",
        format!("--listen tls/{any}:{port_a}{quiet}"),
    );
    let connect_a = format!("tls/{}:{port_a}", net.addr_of_a_for(Host::B));
    let env_b = env(
        "sim-host-b.toml",
        format!("--listen tls/{any}:{port_b} --connect {connect_a}{quiet}"),
    );
    let host_a = Supervised::start(
        &net,
        Host::A,
        "sim-host-a.conf",
        dir.join("a"),
        &da,
        &env_a,
        &A_PROGRAMS,
    );
    let host_b = Supervised::start(
        &net,
        Host::B,
        "sim-host-b.conf",
        dir.join("b"),
        &db,
        &env_b,
        &B_PROGRAMS,
    );
    let dump = || {
        host_a.dump_logs(&["bridge", "attention", "radio", "filter", "supervisord"]);
        host_b.dump_logs(&["bridge", "sim", "participant", "supervisord"]);
    };
    let rec_a = Recorder::start(&da);
    let rec_b = Recorder::start(&db);

    // The bridged loop: B's world reaches A's radio, A's setpoints reach B.
    let linked = wait_until(Duration::from_secs(40), || {
        rec_a.with(|s| s.poses > 60) && rec_b.with(|s| s.setpoint_modes.len() > 10)
    });
    if !linked {
        dump();
    }
    assert!(
        linked,
        "no poses A-ward or setpoints B-ward across the bridge"
    );

    // Host C: a bridge without a certificate and one the ACL does not list,
    // each publishing hints on its own domain.
    let connect_from_c = format!("tls/{}:{port_a}", net.addr_of_a_for(Host::C));
    let deploy_zenoh = hint_system_tests::repo_root().join("deploy/bridge/zenoh.json5");
    // A stranger runs a Zenoh of its own: without a certificate it offers
    // none (our config would not even try without one).
    let stranger_zenoh = dir.join("stranger.json5");
    let stranger_text = std::fs::read_to_string(&deploy_zenoh)
        .unwrap()
        .replace("enable_mtls: true", "enable_mtls: false");
    std::fs::write(&stranger_zenoh, stranger_text).unwrap();
    let intruder = |name: &str, host_line: &str| {
        let zenoh_file = if host_line.is_empty() {
            &stranger_zenoh
        } else {
            &deploy_zenoh
        };
        let text = std::fs::read_to_string(deploy_bridge_config("sim-host-b.toml", &dir))
            .unwrap()
            .replace(
                &format!("{:?}", deploy_zenoh.display().to_string()),
                &format!("{:?}", zenoh_file.display().to_string()),
            )
            .replace("host = \"lab-b\"", host_line)
            // Only connecting: a TLS listener needs a certificate of its own.
            .replace("listen = [\"tls/0.0.0.0:7447\"]", "listen = []");
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let d = domain(name);
        let mut args = vec!["--connect".to_string(), connect_from_c.clone()];
        if !net.is_namespaces() {
            args.push("--no-multicast-scouting".into());
        }
        let log = dir.join(format!("{name}.log"));
        let bridge = BridgeProcess::spawn(&net, Host::C, &d, &path, &args, log, &pki);
        (d, bridge)
    };
    let (d_nocert, mut nocert) = intruder("nocert", "");
    let (d_guest, mut guest) = intruder("guest", "host = \"guest\"");
    let rec_nocert = Recorder::start(&d_nocert);
    let rec_guest = Recorder::start(&d_guest);
    let spam_nocert = HintSender::start(&d_nocert, "intruder-nocert");
    let spam_guest = HintSender::start(&d_guest, "intruder-guest");

    // A trial, with both bridges killed -9 along the way.
    host_b.ctl(&["start", "participant"]);
    let evidence_back_at_b = |kind: EvidenceKind| {
        move |s: &Seen| s.estimates.iter().any(|e| e.evidence_kind() == Ok(kind))
    };
    let pushed = wait_until(Duration::from_secs(60), || {
        rec_b.with(evidence_back_at_b(EvidenceKind::Push))
    });
    if !pushed {
        dump();
    }
    assert!(pushed, "no push evidence came back to B from A's filter");
    let (old_a, new_a) = host_a.kill9_and_wait_restart("bridge");
    eprintln!("killed A's bridge (pid {old_a}); supervisord restarted it as {new_a}");
    let seen_b = rec_b.with(|s| s.estimates.len());
    assert!(
        wait_until(Duration::from_secs(30), || rec_b
            .with(|s| s.estimates.len() > seen_b + 5)),
        "estimates did not resume at B after A's bridge restarted"
    );
    let (old_b, new_b) = host_b.kill9_and_wait_restart("bridge");
    eprintln!("killed B's bridge (pid {old_b}); supervisord restarted it as {new_b}");
    let trials = host_b.wait_trials(Duration::from_secs(150));
    let t = &trials[0];
    if t["reached"] != true {
        dump();
    }
    assert_eq!(t["target"], "window", "{trials}");
    assert_eq!(t["reached"], true, "{trials}");
    assert_eq!(t["committed"], "window", "{trials}");

    // A hint typed on B reaches A once, hint-attention gives it to the blimp
    // once (what the filter reads), and its estimate comes back to B.
    let hints_before = rec_b.with(|s| s.estimates.len());
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-typed", &db)).unwrap();
        let hints = bus.publisher(&topics::DIRECTIONAL_HINT).unwrap();
        // An id of its own: the filter applies each hint id once.
        hints.publish(hint("typed-on-b", 777_001)).unwrap();
        assert!(
            wait_until(Duration::from_secs(10), || rec_b
                .with(|s| s.estimates[hints_before..]
                    .iter()
                    .any(|e| e.evidence_kind() == Ok(EvidenceKind::Hint)))),
            "the typed hint's estimate did not come back to B"
        );
    }
    let typed_at_a = rec_a.with(|s| s.hints.iter().filter(|(d, _)| d == "typed-on-b").count());
    assert_eq!(typed_at_a, 1, "the typed hint reached A {typed_at_a} times");
    let routed_at_a: Vec<String> = rec_a.with(|s| {
        s.routed
            .iter()
            .filter(|(d, id, _)| d == "typed-on-b" && *id == 777_001)
            .map(|(_, _, to)| to.clone())
            .collect()
    });
    assert_eq!(
        routed_at_a,
        ["one"],
        "hint-attention on A did not give the typed hint to blimp one exactly once"
    );

    // The strangers got nothing in and nothing out, and A logged both refusals.
    drop((spam_nocert, spam_guest));
    let leaked = rec_a.with(|s| {
        let lab_wide = s.hints.iter().filter(|(d, _)| d.starts_with("intruder"));
        let routed = s
            .routed
            .iter()
            .filter(|(d, _, _)| d.starts_with("intruder"));
        lab_wide.count() + routed.count()
    });
    assert_eq!(leaked, 0, "hints of a stranger reached A's domain");
    for (name, rec) in [("nocert", &rec_nocert), ("guest", &rec_guest)] {
        rec.with(|s| {
            assert_eq!(s.poses, 0, "{name} received poses");
            assert!(s.estimates.is_empty(), "{name} received estimates");
            assert!(s.setpoint_modes.is_empty(), "{name} received setpoints");
        });
    }
    let log_a = host_a.log("bridge");
    for stream in [
        "stream=hint/one/filter/estimate key=hint/lab/one/filter/estimate",
        "stream=hint/cue/direction key=hint/lab/cue/direction",
    ] {
        assert!(
            log_a.contains(stream),
            "A's bridge does not forward {stream}"
        );
    }
    assert!(
        log_a.contains("peer sent no certificates"),
        "A's bridge did not log the TLS refusal of the peer without a certificate"
    );
    assert!(
        log_a.contains("did not match any configured ACL subject"),
        "A's bridge did not log the access-control refusal of the guest certificate"
    );
    nocert.stop();
    guest.stop();
    drop((rec_nocert, rec_guest));
    for d in [&d_nocert, &d_guest] {
        assert!(sweep(d).is_empty(), "{d} left shared memory");
    }

    // Cutting the link: A's radio falls back to its watchdog, and recovers.
    let cut = |down: bool| {
        if net.is_namespaces() {
            net.set_link_ab(!down);
        } else {
            host_b.ctl(&[if down { "stop" } else { "start" }, "bridge"]);
        }
    };
    eprintln!(
        "cutting the link ({})",
        if net.is_namespaces() {
            "veth down"
        } else {
            "loopback: B's bridge stopped"
        }
    );
    cut(true);
    let watchdog = wait_until(Duration::from_secs(10), || {
        rec_a.last_mode() == Some(SetpointMode::Watchdog)
    });
    // Longer than Zenoh's 3 s lease: the link is declared dead, and the
    // bridges must reconnect by themselves.
    std::thread::sleep(Duration::from_secs(4));
    let before_up = rec_a.with(|s| s.setpoint_modes.len());
    cut(false);
    assert!(
        watchdog,
        "A's radio did not fall back to its watchdog with the link down"
    );
    let recovered = wait_until(Duration::from_secs(40), || {
        rec_a.with(|s| {
            s.setpoint_modes.len() > before_up + 20
                && s.setpoint_modes[s.setpoint_modes.len() - 10..]
                    .iter()
                    .all(|m| *m != SetpointMode::Watchdog)
        })
    });
    if !recovered {
        dump();
    }
    assert!(
        recovered,
        "A's radio stayed in its watchdog after the link came back"
    );

    // An e-stop (forwarded both ways by both bridges) reaches A once and
    // does not echo back to B.
    {
        let bus = Bus::open(&BusConfig::with_fixed_domain("test-estop", &db)).unwrap();
        let estops = bus.publisher(&topics::ESTOP).unwrap();
        estops
            .publish(EStop::engage("test-on-b", "echo check").unwrap())
            .unwrap();
        assert!(
            wait_until(Duration::from_secs(10), || rec_a.last_mode()
                == Some(SetpointMode::EStop)),
            "the e-stop from B did not stop A's radio"
        );
        std::thread::sleep(Duration::from_secs(1));
        let count =
            |r: &Recorder| r.with(|s| s.estops.iter().filter(|x| *x == "test-on-b").count());
        assert_eq!(count(&rec_a), 1, "A saw the e-stop more than once");
        assert_eq!(count(&rec_b), 1, "the e-stop echoed back to B");
    }

    drop((rec_a, rec_b));
    let (mut host_a, mut host_b) = (host_a, host_b);
    let left_b = host_b.shutdown();
    let left_a = host_a.shutdown();
    assert!(
        left_a.is_empty() && left_b.is_empty(),
        "stale shared memory: {left_a:?} {left_b:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
