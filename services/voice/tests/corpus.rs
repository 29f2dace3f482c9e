//! The real decoders on the evaluation half of the voice corpus
//! (tools/voice/corpus.sh makes it at test time: flite and espeak-ng voices
//! no tuning looked at, noise, people's phrasings, near-misses and recorded
//! speech). The bounds are the README's figures, a little lower. And one
//! behaviour on recordings of a real person (the dev half's).

use crate::support;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use support::*;

/// The evaluation half, made once per target dir.
fn eval_corpus() -> PathBuf {
    made_by("corpus.sh", &["--half", "eval"], "voice-corpus-eval")
}

#[derive(Debug, serde::Deserialize)]
struct Score {
    clips: usize,
    rows: std::collections::BTreeMap<String, (usize, usize)>,
    rejected: (usize, usize),
    stops_as_directions: usize,
    false_stops: usize,
}

impl Score {
    fn share(&self, row: &str) -> f64 {
        let (ok, n) = self.rows[row];
        ok as f64 / n as f64
    }
    fn rejected_share(&self) -> f64 {
        self.rejected.0 as f64 / self.rejected.1 as f64
    }
}

/// The decoder on the evaluation half as a microphone hears it: each
/// condition's clips in one continuous stream of its noise (`--stream`).
fn score(config: &str) -> Score {
    let out = Command::new(voice_bin())
        .arg("--config")
        .arg(repo_root().join(config))
        .arg("--corpus")
        .arg(eval_corpus())
        .args(["--half", "eval", "--stream"])
        .stderr(Stdio::inherit())
        .output()
        .expect("hint-voice --corpus");
    assert!(out.status.success(), "hint-voice --corpus failed");
    let s: Score = serde_json::from_slice(&out.stdout).unwrap();
    eprintln!("{config}: {s:?}");
    s
}

/// An English decoder's eval-half figures against its bounds.
#[allow(dead_code)] // used by the English engines' tests (features)
struct Bounds {
    stop: f64,
    directions: f64,
    rejected: f64,
    false_stops: usize,
}

#[allow(dead_code)]
fn english_holds(config: &str, b: Bounds) {
    let s = score(config);
    assert!(s.clips > 300, "{s:?}");
    // The safety word: no stop is heard as a direction; most stops stop
    // (the target, every one, is not met yet: services/voice/README.md).
    assert_eq!(s.stops_as_directions, 0, "{s:?}");
    assert!(s.share("stop") >= b.stop, "{s:?}");
    assert!(s.share("direction") >= b.directions, "{s:?}");
    assert!(s.rejected_share() >= b.rejected, "{s:?}");
    assert!(s.false_stops <= b.false_stops, "{s:?}");
}

#[cfg(feature = "pocketsphinx")]
#[test]
fn pocketsphinx_english_on_the_evaluation_half() {
    english_holds(
        "deploy/lab/voice-pocketsphinx-en.toml",
        Bounds {
            stop: STOP_PS,
            directions: DIRECTIONS_PS,
            rejected: REJECTED_PS,
            false_stops: FALSE_STOPS_PS,
        },
    );
}

#[cfg(all(feature = "moonshine", feature = "pocketsphinx"))]
#[test]
fn moonshine_beside_pocketsphinx_english_on_the_evaluation_half() {
    english_holds(
        "deploy/lab/voice-moonshine-en.toml",
        Bounds {
            stop: STOP_MS,
            directions: DIRECTIONS_MS,
            rejected: REJECTED_MS,
            false_stops: FALSE_STOPS_MS,
        },
    );
}

#[cfg(feature = "vosk")]
#[test]
fn vosk_korean_on_the_evaluation_half() {
    let s = score("deploy/lab/voice-vosk-ko.toml");
    assert!(s.clips > 50, "{s:?}");
    assert_eq!(s.stops_as_directions, 0, "{s:?}");
    assert!(s.share("stop") >= STOP_KO, "{s:?}");
    assert!(s.share("direction") >= DIRECTIONS_KO, "{s:?}");
    assert!(s.rejected_share() >= REJECTED_KO, "{s:?}");
    assert!(s.false_stops <= FALSE_STOPS_KO, "{s:?}");
}

/// Real people from the PyPI pocketsphinx source's test data: its 16 kHz
/// raw recordings as WAV files in `dir`, unpacked from the archive where
/// tools/voice/fetch.sh keeps it (the script prints its cache).
#[allow(dead_code)]
fn pocketsphinx_recordings(dir: &std::path::Path, names: &[&str]) -> Vec<PathBuf> {
    let fetch = Command::new("bash")
        .arg(repo_root().join("tools/voice/fetch.sh"))
        .output()
        .expect("running tools/voice/fetch.sh");
    assert!(fetch.status.success(), "tools/voice/fetch.sh failed");
    let cache = String::from_utf8(fetch.stdout).unwrap();
    let sdist = PathBuf::from(cache.trim()).join("wheels/pocketsphinx-5.1.1.tar.gz");
    let members: Vec<String> = names
        .iter()
        .map(|n| format!("pocketsphinx-5.1.1/test/data/{n}.raw"))
        .collect();
    let run = |cmd: &mut Command| assert!(cmd.status().unwrap().success(), "{cmd:?}");
    run(Command::new("tar")
        .arg("xzf")
        .arg(&sdist)
        .arg("-C")
        .arg(dir)
        .args(&members));
    members
        .iter()
        .zip(names)
        .map(|(m, n)| {
            let wav = dir.join(format!("{n}.wav"));
            run(Command::new("sox")
                .args([
                    "-t", "raw", "-r", "16000", "-e", "signed", "-b", "16", "-c", "1",
                ])
                .arg(dir.join(m))
                .arg(&wav));
            wav
        })
        .collect()
}

/// A real person's "go forward ten meters" is straight (the carrier phrase
/// leads; where and how far are not a hint's), and the same person's "go
/// somewhere and do something" and numbers are no command.
#[cfg(all(feature = "moonshine", feature = "pocketsphinx"))]
#[test]
fn a_real_persons_sentence_that_leads_with_a_command_is_that_command() {
    let dir = std::env::temp_dir().join(format!("hint-voice-real-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wavs = pocketsphinx_recordings(&dir, &["goforward", "something", "numbers"]);
    let files: Vec<&std::path::Path> = wavs.iter().map(PathBuf::as_path).collect();
    let config = repo_root().join("deploy/lab/voice-moonshine-en.toml");
    let (ok, lines) = decode_lines(&config, &files);
    std::fs::remove_dir_all(&dir).ok();
    assert!(ok);
    let commands: std::collections::BTreeMap<&str, Vec<Option<String>>> =
        ["goforward", "something", "numbers"]
            .iter()
            .zip(&wavs)
            .map(|(name, wav)| {
                let said = for_file(&lines, wav)
                    .iter()
                    .map(|v| v["command"].as_str().map(str::to_string))
                    .collect();
                (*name, said)
            })
            .collect();
    assert_eq!(
        commands["goforward"],
        [Some("straight".to_string())],
        "{commands:?}"
    );
    for f in ["something", "numbers"] {
        assert!(commands[f].iter().all(Option::is_none), "{commands:?}");
    }
}

/// `sox FROM [ARGS before TO] TO [EFFECTS]`, which must succeed.
#[allow(dead_code)]
fn sox(from: &std::path::Path, format: &[&str], to: &std::path::Path, effects: &[&str]) {
    let status = Command::new("sox")
        .arg(from)
        .args(format)
        .arg(to)
        .args(effects)
        .status()
        .expect("running sox");
    assert!(
        status.success(),
        "sox {from:?} {format:?} {to:?} {effects:?}"
    );
}

/// `hint-voice --config CONFIG --decode FILES`: whether it succeeded, and
/// its JSON lines.
#[allow(dead_code)]
fn decode_lines(
    config: &std::path::Path,
    files: &[&std::path::Path],
) -> (bool, Vec<serde_json::Value>) {
    let out = Command::new(voice_bin())
        .arg("--config")
        .arg(config)
        .arg("--decode")
        .args(files)
        .stderr(Stdio::inherit())
        .output()
        .expect("hint-voice --decode");
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (out.status.success(), lines)
}

/// The lines of `decode_lines` about one file.
#[allow(dead_code)]
fn for_file<'a>(
    lines: &'a [serde_json::Value],
    file: &std::path::Path,
) -> Vec<&'a serde_json::Value> {
    lines
        .iter()
        .filter(|v| v["file"].as_str() == file.to_str())
        .collect()
}

/// A recorder's 24-bit WAV decodes as its 16-bit twin, and a file that
/// cannot be read is a line of its own: the run goes on and exits with an
/// error at the end.
#[cfg(feature = "pocketsphinx")]
#[test]
fn offline_decoding_reads_24_bits_and_goes_past_an_unreadable_file() {
    let dir = std::env::temp_dir().join(format!("hint-voice-bits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wav = pocketsphinx_recordings(&dir, &["goforward"]).remove(0);
    let deep = dir.join("goforward-24.wav");
    sox(&wav, &["-b", "24"], &deep, &[]);
    let missing = dir.join("missing.wav");
    let config = repo_root().join("deploy/lab/voice-pocketsphinx-en.toml");
    let (ok, lines) = decode_lines(&config, &[&wav, &missing, &deep]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(!ok, "an unreadable file is an error");
    let (sixteen, twenty_four) = (for_file(&lines, &wav), for_file(&lines, &deep));
    assert!(!sixteen.is_empty(), "{lines:?}");
    let texts =
        |ls: &[&serde_json::Value]| ls.iter().map(|v| v["text"].clone()).collect::<Vec<_>>();
    assert_eq!(texts(&sixteen), texts(&twenty_four), "{lines:?}");
    let gone = for_file(&lines, &missing);
    assert_eq!(gone.len(), 1, "{lines:?}");
    assert!(
        gone[0]["why"].as_str().unwrap().contains("missing.wav"),
        "{lines:?}"
    );
}

/// With the minimum floor (`[endpoint] floor = "minimum"`, the shipped
/// configs'), a real person
/// 20 dB quieter (farther from the microphone, a lower gain) is heard as at
/// full level: one utterance, the same command words. (The running floor's
/// -40 dBFS splits this recording 10 dB down and hears nothing 20 dB down.)
#[cfg(feature = "pocketsphinx")]
#[test]
fn with_the_minimum_floor_a_person_20_db_quieter_is_heard_the_same() {
    let dir = std::env::temp_dir().join(format!("hint-voice-level-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let wav = pocketsphinx_recordings(&dir, &["goforward"]).remove(0);
    let quiet = dir.join("goforward-20db.wav");
    sox(&wav, &[], &quiet, &["vol", "-20dB"]);
    let config = repo_root().join("deploy/lab/voice-pocketsphinx-en.toml");
    let (ok, lines) = decode_lines(&config, &[&wav, &quiet]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(ok);
    let texts = |f: &std::path::Path| -> Vec<serde_json::Value> {
        for_file(&lines, f)
            .iter()
            .map(|v| v["text"].clone())
            .collect()
    };
    let (loud, soft) = (texts(&wav), texts(&quiet));
    // One utterance each, both heard as going forward (the search may pick
    // "forward" or "forwards", both phrases, on a few dB of difference).
    assert_eq!(loud.len(), 1, "{lines:?}");
    assert_eq!(soft.len(), 1, "{lines:?}");
    for t in loud.iter().chain(&soft) {
        assert!(
            t.as_str().is_some_and(|t| t.starts_with("go forward")),
            "{lines:?}"
        );
    }
}

/// With the minimum floor, a fan runs all through the input (the corpus's
/// hum, `tools/voice/bed.sh`) and the lab's 20 clips are
/// said 4 s apart: each is an utterance of its own, every stop is heard, and no stop is heard
/// where none was said. (A floor that follows only the frames that are not
/// speech never learns a noise that is there from the start: the input
/// became one 5 s cut after another.)
#[cfg(feature = "pocketsphinx")]
#[test]
fn with_the_minimum_floor_in_a_fans_hum_each_command_is_an_utterance_and_every_stop_is_heard() {
    let dir = std::env::temp_dir().join(format!("hint-voice-fan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let clips = wavs(&clips().join("en"));
    assert_eq!(clips.len(), 20, "{clips:?}");
    let secs = 4 * clips.len() + 2;
    let hum = dir.join("hum.wav");
    let n = secs.to_string();
    let bed = Command::new("bash")
        .arg(repo_root().join("tools/voice/bed.sh"))
        .args(["hum", &n])
        .arg(&hum)
        .status()
        .unwrap();
    assert!(bed.success());
    let stream = dir.join("stream.wav");
    let mut mix = Command::new("sox");
    mix.args(["-m", "-v", "1"]).arg(&hum);
    for (i, c) in clips.iter().enumerate() {
        mix.args(["-v", "1"]).arg(format!(
            "|sox {} -r 16000 -p norm -3 pad {}",
            c.display(),
            2 + 4 * i
        ));
    }
    assert!(mix
        .arg(&stream)
        .args(["trim", "0", &n])
        .status()
        .unwrap()
        .success());
    let config = repo_root().join("deploy/lab/voice-pocketsphinx-en.toml");
    let (ok, lines) = decode_lines(&config, &[&stream]);
    std::fs::remove_dir_all(&dir).ok();
    assert!(ok);
    assert_eq!(lines.len(), clips.len(), "{lines:?}");
    for (line, clip) in lines.iter().zip(&clips) {
        let said_stop = clip
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .starts_with("stop");
        let heard_stop = line["command"].as_str() == Some("stop");
        assert_eq!(said_stop, heard_stop, "{clip:?}: {line}");
        assert!(line["speech_ms"].as_u64().unwrap() < 2000, "{line}");
    }
}

// The bounds: the measured figures of services/voice/README.md (evaluation
// half, as streams), a little lower. They are below the targets
// (directions 95 %, stops 100 %, out of grammar 90 %): they hold what the
// decoders do now, so a regression fails.
const STOP_PS: f64 = 0.55; // measured 37/63 (58.7 %)
const DIRECTIONS_PS: f64 = 0.48; // 149/294 (50.7 %): its shorter table refuses the requests
const REJECTED_PS: f64 = 0.81; // 137/160 (85.6 %)
const FALSE_STOPS_PS: usize = 17; // 15
const STOP_MS: f64 = 0.92; // measured 60/63 (95.2 %)
const DIRECTIONS_MS: f64 = 0.77; // 237/294 (80.6 %)
const REJECTED_MS: f64 = 0.80; // 133/160 (83.1 %)
const FALSE_STOPS_MS: usize = 18; // 15
const STOP_KO: f64 = 0.90; // 12/12
const DIRECTIONS_KO: f64 = 0.36; // 15/36 (41.7 %)
const REJECTED_KO: f64 = 0.38; // 8/18 (44.4 %)
const FALSE_STOPS_KO: usize = 16; // 14
