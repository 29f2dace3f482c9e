//! `hint-voice --config X --corpus DIR --half eval`: the decoder scored on
//! the corpus tools/voice/corpus.sh makes (its `manifest.tsv`), the clips
//! of the config's language in one half. A clip's answer is what the
//! service would do with it: a stop if any utterance in it is a stop,
//! else the first command, else nothing.

use crate::config::VoiceConfig;
use crate::decoder::Decoder;
use crate::offline::Decoded;
use crate::vocab::Command;
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

mod stream;

/// One line of the manifest.
struct Clip {
    file: String,
    voice: String,
    condition: String,
    kind: String,
    expect: Option<Command>,
    text: String,
}

fn read_manifest(dir: &Path, half: &str, language: &str) -> Result<Vec<Clip>> {
    let path = dir.join("manifest.tsv");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("reading {} (run tools/voice/corpus.sh)", path.display()))?;
    let mut clips = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split('\t').collect();
        if f.len() < 10 {
            bail!("{}:{}: {} fields, not 10", path.display(), i + 1, f.len());
        }
        if f[1] != half || f[2] != language {
            continue;
        }
        let expect = match f[6] {
            "none" => None,
            c => Some(
                Command::from_name(c)
                    .with_context(|| format!("{}:{}: no command {c:?}", path.display(), i + 1))?,
            ),
        };
        clips.push(Clip {
            file: f[0].into(),
            voice: f[3].into(),
            condition: f[4].into(),
            kind: f[5].into(),
            expect,
            text: f[9].into(),
        });
    }
    if clips.is_empty() {
        bail!(
            "{}: no clips of half {half:?} in language {language:?}",
            path.display()
        );
    }
    Ok(clips)
}

/// The row a clip counts in: directions and stops apart, then the kinds
/// that are no command.
fn row(c: &Clip) -> String {
    match (c.kind.as_str(), c.expect) {
        ("command", Some(Command::Stop)) => "stop".into(),
        ("command", _) => "direction".into(),
        (k, _) => k.into(),
    }
}

fn cpu_seconds() -> f64 {
    // SAFETY: getrusage writes the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 / 1e6;
    t(u.ru_utime) + t(u.ru_stime)
}

/// What a scoring run heard: each clip's utterances (the manifest's order),
/// and in a stream the utterances that lay in no clip.
struct Heard {
    per_clip: Vec<Vec<Decoded>>,
    between: Vec<Decoded>,
    /// A stream's right commands: the clip's last sample to its utterance
    /// closed and decoded (ms; 0 for one closed before it). The last sample
    /// is the 0.6 s corpus.sh pads after the speech and the synthesizer's
    /// own quiet, so this is no end of speech → hint (tests/lab.rs measures
    /// that): it shows a hint held back by an utterance that does not end.
    after_clip_ms: Vec<f64>,
}

impl Heard {
    fn new(clips: usize) -> Self {
        Self {
            per_clip: (0..clips).map(|_| Vec::new()).collect(),
            between: Vec::new(),
            after_clip_ms: Vec::new(),
        }
    }
}

/// Each clip on its own, through the end-pointer and the decoder.
fn hear_clips(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    dir: &Path,
    clips: &[Clip],
) -> Result<Heard> {
    let mut heard = Heard::new(clips.len());
    for (c, out) in clips.iter().zip(heard.per_clip.iter_mut()) {
        *out = crate::offline::decode_file(decoder, cfg, &dir.join(&c.file))?;
    }
    Ok(heard)
}

/// What the service does with a clip's utterances: a stop if any is one,
/// else the first command.
fn answer(decoded: &[Decoded]) -> Option<Command> {
    if decoded.iter().any(|d| d.command == Some(Command::Stop)) {
        Some(Command::Stop)
    } else {
        decoded.iter().find_map(|d| d.command)
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted
        .get(((sorted.len() as f64 - 1.0) * p) as usize)
        .copied()
        .unwrap_or(0.0)
}

/// Scores the decoder on one half: each clip alone, or (`stream`) the
/// clips laid into a continuous noise bed as a microphone hears them.
pub fn score(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    dir: &Path,
    half: &str,
    stream: bool,
) -> Result<()> {
    let clips = read_manifest(dir, half, &cfg.vocabulary.language)?;
    let (cpu0, wall0) = (cpu_seconds(), Instant::now());
    let mut heard = if stream {
        stream::hear(decoder, cfg, dir, half, &clips)?
    } else {
        hear_clips(decoder, cfg, dir, &clips)?
    };
    let mut rows: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let (mut stops_as_directions, mut false_stops) = (0usize, 0usize);
    let all = || heard.per_clip.iter().flatten().chain(&heard.between);
    let mut decode_ms: Vec<f64> = all().map(|d| d.decode_ms).collect();
    let speech_ms: u64 = all().map(|d| d.speech_ms).sum();
    let mut misses = Vec::new();
    for (c, decoded) in clips.iter().zip(&heard.per_clip) {
        let answer = answer(decoded);
        let r = rows.entry(row(c)).or_default();
        r.1 += 1;
        if answer == c.expect {
            r.0 += 1;
        } else {
            let heard: Vec<String> = decoded
                .iter()
                .map(|d| format!("{:?}", d.text.as_deref().unwrap_or("")))
                .collect();
            misses.push(format!(
                "  {:<10} {:<24} {:<7} {:<28} heard [{}] -> {}",
                row(c),
                c.voice,
                c.condition,
                format!("{:?}", c.text),
                heard.join(", "),
                answer.map_or("nothing", |a| a.name())
            ));
        }
        if c.expect == Some(Command::Stop) && answer.is_some_and(|a| a != Command::Stop) {
            stops_as_directions += 1;
        }
        if c.expect != Some(Command::Stop) && answer == Some(Command::Stop) {
            false_stops += 1;
        }
    }
    // A stream's utterances between clips: each command there is one no
    // clip asked for.
    let between_commands: Vec<&Decoded> = heard
        .between
        .iter()
        .filter(|d| d.command.is_some())
        .collect();
    false_stops += between_commands
        .iter()
        .filter(|d| d.command == Some(Command::Stop))
        .count();
    for d in &between_commands {
        misses.push(format!(
            "  {:<10} {:<24} {:<7} {:<28} heard [{:?}] -> {}",
            "between",
            "",
            "",
            "",
            d.text.as_deref().unwrap_or(""),
            d.command.map_or("nothing", |a| a.name())
        ));
    }
    let cpu = cpu_seconds() - cpu0;
    decode_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| percentile(&decode_ms, p);
    heard.after_clip_ms.sort_by(f64::total_cmp);
    let after_clip_ms = &heard.after_clip_ms;
    let rejected = rows
        .iter()
        .filter(|(k, _)| *k != "direction" && *k != "stop")
        .fold((0, 0), |a, (_, r)| (a.0 + r.0, a.1 + r.1));
    let label = cfg.decoder_id();
    eprintln!(
        "{label} on the {half} half of {} ({} clips{}):",
        dir.display(),
        clips.len(),
        if stream {
            ", as streams in their noise beds"
        } else {
            ""
        }
    );
    eprintln!("| clips | right |\n|---|---|");
    for (k, (ok, n)) in &rows {
        eprintln!(
            "| {k} | {ok}/{n} ({:.1} %) |",
            100.0 * *ok as f64 / *n as f64
        );
    }
    eprintln!(
        "| out of grammar rejected (near-miss, oog, human, noise) | {}/{} ({:.1} %) |",
        rejected.0,
        rejected.1,
        100.0 * rejected.0 as f64 / rejected.1.max(1) as f64
    );
    eprintln!("stops heard as a direction: {stops_as_directions}; false stops: {false_stops}");
    eprintln!(
        "decode per utterance: p50 {:.0} ms, p90 {:.0} ms; CPU {:.1} s for {:.1} s of speech ({:.1} s wall)",
        pct(0.5),
        pct(0.9),
        cpu,
        speech_ms as f64 / 1e3,
        wall0.elapsed().as_secs_f64()
    );
    if stream {
        eprintln!(
            "utterances between clips: {} ({} commands); a right command's clip end → utterance closed and decoded: p50 {:.0} ms, p90 {:.0} ms",
            heard.between.len(),
            between_commands.len(),
            percentile(after_clip_ms, 0.5),
            percentile(after_clip_ms, 0.9)
        );
    }
    eprintln!("misses:");
    for m in &misses {
        eprintln!("{m}");
    }
    let by_kind: serde_json::Map<String, serde_json::Value> = rows
        .iter()
        .map(|(k, (ok, n))| (k.clone(), serde_json::json!([ok, n])))
        .collect();
    println!(
        "{}",
        serde_json::json!({
            "decoder": label, "half": half, "clips": clips.len(),
            "rows": by_kind, "rejected": [rejected.0, rejected.1],
            "stops_as_directions": stops_as_directions, "false_stops": false_stops,
            "decode_ms_p50": pct(0.5), "decode_ms_p90": pct(0.9),
            "cpu_s": cpu, "speech_s": speech_ms as f64 / 1e3,
            "stream": stream, "between": heard.between.len(),
            "between_commands": between_commands.len(),
            "after_clip_ms_p50": percentile(after_clip_ms, 0.5),
            "after_clip_ms_p90": percentile(after_clip_ms, 0.9),
        })
    );
    Ok(())
}
