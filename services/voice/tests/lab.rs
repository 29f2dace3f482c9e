//! hint-voice in the running simulated lab (hint-sim, hint-filter,
//! hint-radio on a private domain): a spoken "go right" moves the committed
//! goal to the one on the robot's right; the hot swap of one voice process
//! for another (PocketSphinx for Moonshine beside PocketSphinx, when built
//! with `moonshine`) loses and duplicates no hint and restarts nothing; and the
//! latency from the end of speech to the hint on the topic, per decoder.
//!
//! The voice processes hear "the microphone" as raw audio on stdin: one
//! feeder thread writes the same 20 ms chunks, in real time, to every
//! voice process listening, as a shared microphone would.

#![cfg(feature = "pocketsphinx")]

use crate::support;

use hint_bus::{Bus, BusConfig};
use hint_msgs::{monotonic_ns, topics, DirectionalHint, EvidenceKind, Transcript};
use std::collections::VecDeque;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{ChildStdin, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use support::*;

const RATE: u32 = 22_050; // espeak-ng's

fn read_clip(path: &Path) -> Vec<i16> {
    let mut r = hound::WavReader::open(path).unwrap();
    assert_eq!(r.spec().sample_rate, RATE);
    r.samples::<i16>().map(|s| s.unwrap()).collect()
}

/// The shared microphone: silence, and clips when told.
struct Mic {
    listeners: Arc<Mutex<Vec<(u32, ChildStdin)>>>,
    queue: Arc<Mutex<VecDeque<i16>>>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Mic {
    fn start() -> Self {
        let listeners: Arc<Mutex<Vec<(u32, ChildStdin)>>> = Arc::default();
        let queue: Arc<Mutex<VecDeque<i16>>> = Arc::default();
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (listeners, queue, stop) = (listeners.clone(), queue.clone(), stop.clone());
            std::thread::spawn(move || {
                let chunk = (RATE / 50) as usize;
                let t0 = Instant::now();
                let mut n: u64 = 0;
                while !stop.load(Ordering::Relaxed) {
                    let mut bytes = Vec::with_capacity(chunk * 2);
                    {
                        let mut q = queue.lock().unwrap();
                        for _ in 0..chunk {
                            // A little noise, as a real room has.
                            let s = q
                                .pop_front()
                                .unwrap_or(((n as i64 * 7919) % 21 - 10) as i16);
                            bytes.extend_from_slice(&s.to_le_bytes());
                            n += 1;
                        }
                    }
                    listeners.lock().unwrap().retain_mut(|(_, stdin)| {
                        stdin.write_all(&bytes).and_then(|_| stdin.flush()).is_ok()
                    });
                    let due = t0 + Duration::from_secs_f64(n as f64 / RATE as f64);
                    if let Some(w) = due.checked_duration_since(Instant::now()) {
                        std::thread::sleep(w);
                    }
                }
            })
        };
        Self {
            listeners,
            queue,
            stop,
            thread: Some(thread),
        }
    }

    fn listen(&self, p: &mut Proc) {
        let stdin = p.0.stdin.take().unwrap();
        self.listeners.lock().unwrap().push((p.0.id(), stdin));
    }

    fn unplug(&self, p: &Proc) {
        self.listeners
            .lock()
            .unwrap()
            .retain(|(id, _)| *id != p.0.id());
    }

    /// Say a clip and wait until it has been played and the pause after it.
    fn say(&self, clip: &Path) {
        let samples = read_clip(clip);
        let secs = samples.len() as f64 / RATE as f64;
        self.queue.lock().unwrap().extend(samples);
        std::thread::sleep(Duration::from_secs_f64(secs + 1.5));
    }
}

impl Drop for Mic {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct SimLab {
    domain: ScratchDomain,
    dir: PathBuf,
    procs: Vec<(String, Proc)>,
}

impl SimLab {
    fn start(tag: &str) -> Self {
        let domain = ScratchDomain::new(&format!("v{tag}"));
        let dir = std::env::temp_dir().join(format!("hint-voice-lab-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let root = repo_root();
        let scene = root.join("deploy/scenes/sim_lab.toml");
        let mut lab = Self {
            domain,
            dir,
            procs: Vec::new(),
        };
        let ckpt = lab.dir.join("filter.ckpt");
        lab.spawn(
            "sim",
            &workspace_bin("hint-sim"),
            &["--scene".as_ref(), scene.as_os_str()],
            false,
        );
        lab.spawn(
            "filter",
            &workspace_bin("hint-filter"),
            &[
                "run".as_ref(),
                "--scene".as_ref(),
                scene.as_os_str(),
                "--checkpoint".as_ref(),
                ckpt.as_os_str(),
                "--fresh".as_ref(),
            ],
            false,
        );
        lab.spawn(
            "radio",
            &workspace_bin("hint-radio"),
            &["run".as_ref()],
            false,
        );
        // Cues reach the filter through the router.
        lab.spawn("attention", &workspace_bin("hint-attention"), &[], false);
        lab
    }

    fn spawn(&mut self, name: &str, bin: &Path, args: &[&std::ffi::OsStr], stdin: bool) -> usize {
        let log = std::fs::File::create(self.dir.join(format!("{name}.log"))).unwrap();
        let p = Proc::spawn(
            Command::new(bin)
                .args(args)
                .current_dir(repo_root())
                .env("HINT_DOMAIN", self.domain.name())
                .env(
                    "HINT_ICEORYX2_CONFIG",
                    repo_root().join("deploy/iceoryx2.toml"),
                )
                .env("RUST_LOG", "info")
                .stdin(if stdin { Stdio::piped() } else { Stdio::null() })
                .stdout(Stdio::null())
                .stderr(log),
        );
        self.procs.push((name.to_string(), p));
        self.procs.len() - 1
    }

    fn voice(&mut self, name: &str, config: &str, extra: &[&str]) -> usize {
        let mut args: Vec<std::ffi::OsString> = vec![
            "--config".into(),
            repo_root().join(config).into(),
            "--decoder-id".into(),
            name.into(),
        ];
        args.extend(["--raw-rate".into(), RATE.to_string().into()]);
        args.extend(extra.iter().map(|a| std::ffi::OsString::from(*a)));
        let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        self.spawn(name, &voice_bin(), &refs, true)
    }

    fn log(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.join(format!("{name}.log"))).unwrap_or_default()
    }

    fn wait_log(&self, name: &str, what: &str, secs: u64) {
        let until = Instant::now() + Duration::from_secs(secs);
        while Instant::now() < until {
            if self.log(name).contains(what) {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("{name} never logged {what:?}:\n{}", self.log(name));
    }

    fn still_running(&mut self, name: &str) -> bool {
        let p = &mut self.procs.iter_mut().find(|(n, _)| n == name).unwrap().1;
        matches!(p.0.try_wait(), Ok(None))
    }
}

impl Drop for SimLab {
    fn drop(&mut self) {
        while let Some((_, p)) = self.procs.pop() {
            drop(p);
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Every hint and transcript of the domain, with its receive time.
fn probe(
    domain: &ScratchDomain,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<(Vec<(u64, DirectionalHint)>, Vec<Transcript>)> {
    let d = domain.domain().clone();
    let (tx, rx) = std::sync::mpsc::channel();
    let h = std::thread::spawn(move || {
        let bus = Bus::open(&BusConfig::with_fixed_domain("voice-probe", &d)).unwrap();
        let hints = bus.subscriber(&topics::DIRECTIONAL_HINT).unwrap();
        let transcripts = bus.subscriber(&topics::TRANSCRIPT).unwrap();
        tx.send(()).unwrap();
        let (mut hs, mut ts) = (Vec::new(), Vec::new());
        while !stop.load(Ordering::Relaxed) {
            let _ = hints.wait(Duration::from_millis(2));
            while let Some(h) = hints.receive().unwrap() {
                hs.push((monotonic_ns(), h));
            }
            while let Some(t) = transcripts.receive().unwrap() {
                ts.push(t);
            }
        }
        (hs, ts)
    });
    rx.recv().unwrap();
    h
}

fn clip(name: &str) -> PathBuf {
    clips().join("en").join(name)
}

#[test]
fn a_spoken_go_right_commits_the_goal_on_the_robots_right() {
    let mut lab = SimLab::start("right");
    let bus = Bus::open(&BusConfig::with_fixed_domain("test", lab.domain.domain())).unwrap();
    let estimates = bus.subscriber(&topics::ESTIMATE).unwrap();
    lab.wait_log("filter", "waiting for evidence", 20);
    let wav = clip("right__en-us_150.wav");
    lab.spawn(
        "voice",
        &voice_bin(),
        &[
            "--config".as_ref(),
            repo_root()
                .join("deploy/lab/voice-pocketsphinx-en.toml")
                .as_os_str(),
            "--wav".as_ref(),
            wav.as_os_str(),
            "--realtime".as_ref(),
            "--linger-ms".as_ref(),
            "1000".as_ref(),
        ],
        false,
    );
    let until = Instant::now() + Duration::from_secs(30);
    let mut committed = None;
    while Instant::now() < until && committed.is_none() {
        let _ = estimates.wait(Duration::from_millis(50));
        while let Some(e) = estimates.receive().unwrap() {
            if e.evidence_kind() == Ok(EvidenceKind::Hint) {
                committed = Some(e.committed.goal_position);
            }
        }
    }
    let goal =
        committed.unwrap_or_else(|| panic!("no hint reached the filter:\n{}", lab.log("voice")));
    // The blimp starts at the origin facing +x: its right is the shelf at (0, -2.5).
    assert!(
        (goal[0] - 0.0).abs() < 1e-6 && (goal[1] + 2.5).abs() < 1e-6,
        "committed {goal:?}"
    );
}

#[test]
fn a_hot_swap_loses_and_duplicates_no_hint_and_restarts_nothing() {
    let mut lab = SimLab::start("swap");
    lab.wait_log("filter", "waiting for evidence", 20);
    let stop = Arc::new(AtomicBool::new(false));
    let seen = probe(&lab.domain, stop.clone());
    let mic = Mic::start();
    let service_pids: Vec<u32> = lab.procs.iter().map(|(_, p)| p.0.id()).collect();

    let old = lab.voice("ps-old", "deploy/lab/voice-pocketsphinx-en.toml", &[]);
    lab.wait_log("ps-old", "hint-voice: listening", 20);
    mic.listen(&mut lab.procs[old].1);
    std::thread::sleep(Duration::from_millis(500));
    mic.say(&clip("right__en-us_150.wav")); // before the swap: the old one alone

    // 1. Start the new decoder as the standby; 2. check it in its log.
    let (new_id, new_config) = swap_target();
    let new = lab.voice(new_id, new_config, &["--standby"]);
    lab.wait_log(new_id, "hint-voice: listening", 30);
    mic.listen(&mut lab.procs[new].1);
    std::thread::sleep(Duration::from_millis(500));
    mic.say(&clip("left__en-us_150.wav")); // during: both hear it
    lab.wait_log(new_id, "standby: hint held", 10);

    // 3. Stop the old one (supervisorctl stop sends SIGTERM).
    lab.procs[old].1.terminate();
    let status = lab.procs[old]
        .1
        .wait_exit(10)
        .expect("the old decoder stops");
    assert!(status.success(), "{}", lab.log("ps-old"));
    mic.unplug(&lab.procs[old].1);
    lab.wait_log(new_id, "active (took over)", 5);
    mic.say(&clip("back__en-us_150.wav")); // after: the new one alone
    std::thread::sleep(Duration::from_secs(2));

    stop.store(true, Ordering::Relaxed);
    let (hints, transcripts) = seen.join().unwrap();
    let got: Vec<(String, [f64; 2])> = hints
        .iter()
        .map(|(_, h)| (h.decoder.as_str().unwrap().to_string(), h.direction))
        .collect();
    assert_eq!(
        got,
        vec![
            ("ps-old".to_string(), [0.0, 1.0]),
            ("ps-old".to_string(), [0.0, -1.0]),
            (new_id.to_string(), [-1.0, 0.0]),
        ],
        "hints on the topic\nold:\n{}\nnew:\n{}",
        lab.log("ps-old"),
        lab.log(new_id)
    );
    // The filter applied each exactly once.
    let filter_log = lab.log("filter");
    assert_eq!(
        filter_log.matches("hint committed").count(),
        3,
        "{filter_log}"
    );
    assert!(!filter_log.contains("hint already applied"));
    // The standby heard "go left" too, and held it.
    assert!(transcripts.iter().any(|t| t.decoder.as_str() == Ok(new_id)
        && t.text.as_str().is_ok_and(|x| words(x) == "go left")));
    // Nothing else restarted: the same processes, all still up.
    for name in ["sim", "filter", "radio", "attention"] {
        assert!(
            lab.still_running(name),
            "{name} stopped:\n{}",
            lab.log(name)
        );
    }
    assert_eq!(
        service_pids,
        lab.procs
            .iter()
            .take(service_pids.len())
            .map(|(_, p)| p.0.id())
            .collect::<Vec<_>>()
    );

    // End of speech → hint on the topic, from each hint's transcript.
    for (at, h) in &hints {
        let t = transcripts
            .iter()
            .find(|t| t.decoder == h.decoder && t.utterance_id == h.hint_id)
            .expect("each hint has its transcript");
        eprintln!(
            "latency {}: {:.0} ms from the end of speech to the hint on the topic",
            h.decoder.as_str().unwrap(),
            (at - t.header.source_stamp_ns) as f64 / 1e6
        );
    }
}

/// The hot swap's new decoder: Moonshine beside PocketSphinx when this build
/// has it, else a second PocketSphinx.
fn swap_target() -> (&'static str, &'static str) {
    if cfg!(feature = "moonshine") {
        ("ms-new", "deploy/lab/voice-moonshine-en.toml")
    } else {
        ("ps-new", "deploy/lab/voice-pocketsphinx-en.toml")
    }
}

/// A transcript's words: lower case, no punctuation ("Go left." is "go left").
fn words(text: &str) -> String {
    text.split(|c: char| !c.is_alphanumeric() && c != '\'')
        .filter(|w| !w.is_empty())
        .map(str::to_lowercase)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Latency per decoder: each clip spoken in real time to one voice process;
/// end of speech (the transcript's stamp) → hint received (probe). Printed
/// for BENCHMARKS.md, and bounded a little above the 400 ms target
/// (measured 311 ms for PocketSphinx, 309 ms for Vosk: services/voice/README.md).
#[test]
fn latency_from_the_end_of_speech_to_the_hint_per_decoder() {
    let english: Vec<PathBuf> = [
        "right__en-us_150.wav",
        "left__en-gb_175.wav",
        "straight__en-us_150.wav",
        "back__en-us_150.wav",
        "right__en-gb_175.wav",
    ]
    .iter()
    .map(|c| clip(c))
    .collect();
    let mut runs: Vec<(&str, &str, Vec<PathBuf>, f64)> = vec![(
        "pocketsphinx-en",
        "deploy/lab/voice-pocketsphinx-en.toml",
        english.clone(),
        MEDIAN_LATENCY_MS,
    )];
    if cfg!(feature = "moonshine") {
        runs.push((
            "moonshine-en",
            "deploy/lab/voice-moonshine-en.toml",
            english,
            MEDIAN_LATENCY_MOONSHINE_MS,
        ));
    }
    if cfg!(feature = "vosk") {
        let ko = clips().join("ko");
        runs.push((
            "vosk-ko",
            "deploy/lab/voice-vosk-ko.toml",
            [
                "right__140_50.wav",
                "left__140_50.wav",
                "back__140_50.wav",
                "right__170_35.wav",
                "left__170_35.wav",
            ]
            .iter()
            .map(|c| ko.join(c))
            .collect(),
            MEDIAN_LATENCY_MS,
        ));
    }
    for (name, config, clips, bound) in runs {
        let mut lab = SimLab::start(&format!("lat{}", &name[..4]));
        let stop = Arc::new(AtomicBool::new(false));
        let seen = probe(&lab.domain, stop.clone());
        let mic = Mic::start();
        let v = lab.voice(name, config, &[]);
        lab.wait_log(name, "hint-voice: listening", 60);
        mic.listen(&mut lab.procs[v].1);
        std::thread::sleep(Duration::from_millis(500));
        for c in &clips {
            mic.say(c);
        }
        std::thread::sleep(Duration::from_secs(2));
        stop.store(true, Ordering::Relaxed);
        let (hints, transcripts) = seen.join().unwrap();
        let mut ms: Vec<f64> = hints
            .iter()
            .filter_map(|(at, h)| {
                let t = transcripts.iter().find(|t| t.utterance_id == h.hint_id)?;
                Some((at - t.header.source_stamp_ns) as f64 / 1e6)
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        eprintln!(
            "latency {name}: {} hints of {} clips, ms from end of speech to hint: {ms:.0?}",
            ms.len(),
            clips.len()
        );
        assert!(ms.len() >= clips.len() - 1, "{}", lab.log(name));
        assert!(ms[ms.len() / 2] <= bound, "{name}: median {ms:?}");
    }
}

/// End of speech → hint, the median's bound: 300 ms of end-pointer
/// hangover, with the decode inside it (it starts 150 ms into the quiet),
/// then the bus; the room above is for a slower CI machine (the test runs
/// alone: .config/nextest.toml). The target is 400 ms.
const MEDIAN_LATENCY_MS: f64 = 450.0;
/// Moonshine beside PocketSphinx: with the dequantized model
/// (tools/voice/dequantize.sh) its decode also fits inside the hangover
/// (median 319 ms, as PocketSphinx's: services/voice/README.md); the room
/// above is for a slower CI machine, a little more for its second decoder.
const MEDIAN_LATENCY_MOONSHINE_MS: f64 = 500.0;
