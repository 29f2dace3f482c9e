//! The recorder's and the live server's cost on the simulated lab: CPU
//! (utime + stime from /proc) and bytes per second. A benchmark, not a test:
//! `cargo nextest run -p hint-record --run-ignored only --no-capture cost`
//! (BENCHMARKS.md has the figures). Figures of a failed run are no
//! figures: it fails when either tool or the client fails, or when a tool's
//! own drop counts (the recording's `hint.drops`, the live server's
//! `/foxglove/drops`) say it lost or refused a message.

use hint_record::file;
use hint_system_tests::lab::{Lab, LabOptions};
use hint_system_tests::{bin, repo_root};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|u| u.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // SAFETY: sysconf has no preconditions.
    ticks / unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64
}

#[test]
#[ignore = "a benchmark: run it by name"]
fn cost_of_recording_and_serving_live() {
    const SECONDS: u64 = 30;
    let lab = Lab::start(
        "reccost",
        LabOptions {
            targets: Some(vec!["window", "shelf", "door", "desk"]),
            seed: 1,
            ..Default::default()
        },
    );
    let d = lab.domain.name().to_string();
    let scene = repo_root().join("deploy/scenes/sim_lab.toml");
    let out = std::env::temp_dir().join(format!("hint-record-cost-{}.mcap", std::process::id()));
    let spawn = |name: &str, args: &[&str]| {
        Command::new(bin(name))
            .args(args)
            .env("HINT_DOMAIN", &d)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let mut rec = spawn(
        "hint-record",
        &[
            "record",
            "--out",
            out.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
        ],
    );
    let mut live = spawn(
        "hint-foxglove",
        &["--port", "0", "--scene", scene.to_str().unwrap()],
    );
    let mut line = String::new();
    BufReader::new(live.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line.trim().trim_start_matches("listening on ").to_string();
    let cache =
        PathBuf::from(std::env::var("HOME").unwrap_or("/root".into())).join(".cache/hint-record");
    let client = Command::new("node")
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/clients/ws_client.js"))
        .args([url.as_str(), &SECONDS.to_string()])
        .env("NODE_PATH", cache.join("npm/node_modules"))
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    let (rec0, live0, t0) = (
        cpu_seconds(rec.id()),
        cpu_seconds(live.id()),
        Instant::now(),
    );
    let size0 = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    let client_out = client.wait_with_output().unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let (rec1, live1) = (cpu_seconds(rec.id()), cpu_seconds(live.id()));
    // SAFETY: kill(2) on our own children.
    unsafe {
        libc::kill(rec.id() as i32, libc::SIGINT);
        libc::kill(live.id() as i32, libc::SIGINT);
    }
    let rec_status = rec.wait().unwrap();
    let live_status = live.wait().unwrap();
    let size1 = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    lab.finish();
    let summary: serde_json::Value =
        serde_json::from_slice(&client_out.stdout).unwrap_or_else(|e| {
            panic!(
                "the client printed no summary ({e}): {}",
                String::from_utf8_lossy(&client_out.stdout)
            )
        });
    assert!(
        client_out.status.success() && summary["why"] == "done",
        "the client failed ({}): {summary}",
        client_out.status
    );
    assert!(rec_status.success(), "hint-record exited with {rec_status}");
    assert!(
        live_status.success(),
        "hint-foxglove exited with {live_status}"
    );
    let client_bytes = summary["bytes"].as_f64().unwrap_or(0.0);
    assert!(
        size1 > size0 && client_bytes > 0.0,
        "nothing measured: file {size0} → {size1} bytes, {client_bytes} bytes to the client"
    );

    // The recorder's counts, as it closed the file: every topic "received N lost 0 invalid 0".
    let recording = file::read(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    assert!(recording.truncated.is_none(), "{:?}", recording.truncated);
    let recorded_drops = &recording.metadata["hint.drops"];
    let recorder_lost: Vec<_> = recorded_drops
        .iter()
        .filter(|(_, counts)| !counts.ends_with("lost 0 invalid 0"))
        .collect();
    // The live server's newest report to the client.
    let live_drops = &summary["decoded"]["/foxglove/drops"];
    let (live_lost, live_invalid) = (live_drops["lost"].as_u64(), live_drops["invalid"].as_u64());

    println!("| tool | CPU (% of one core) | bytes/s |");
    println!("|---|---|---|");
    println!(
        "| hint-record | {:.1} % | {:.0} (file) |",
        100.0 * (rec1 - rec0) / wall,
        (size1 - size0) as f64 / wall
    );
    println!(
        "| hint-foxglove, one client on every channel | {:.1} % | {:.0} (payload to the client) |",
        100.0 * (live1 - live0) / wall,
        client_bytes / wall
    );
    println!(
        "messages to the client per channel over {wall:.0} s: {}",
        summary["got"]
    );
    println!("hint-record's drops: {recorded_drops:?}");
    println!("hint-foxglove's drops (/foxglove/drops): {live_drops}");
    assert!(
        recorder_lost.is_empty(),
        "hint-record lost messages: {recorder_lost:?}"
    );
    assert_eq!(
        (live_lost, live_invalid),
        (Some(0), Some(0)),
        "hint-foxglove lost messages (or sent no drop report): {live_drops}"
    );
}
