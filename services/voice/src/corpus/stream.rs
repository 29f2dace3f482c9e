//! `--corpus DIR --stream`: the clips as a microphone hears them. A clip
//! alone is one utterance from its first sample to its last when its noise
//! is above the end-pointer's threshold, which no microphone gives: in a
//! room the noise is there before, between and after the words. Here the
//! clips of each condition are laid one after another into one continuous
//! stream, `GAP_S` of that condition's bed before each and after the last,
//! fed to one end-pointer in the service's input chunks (`audio::CHUNK`), and
//! each utterance counts for the clip its speech overlaps most (an
//! utterance over no clip counts as heard between clips).
//!
//! Beds: white and hum are the corpus's own (`<half>/white.wav`,
//! `<half>/hum.wav`, the files its clips were mixed with, at the same
//! level), looped; clean and babble have the clips' room tone (uniform
//! noise at their -66 dBFS RMS): a crowd also pauses,
//! and a babble bed would be other clips' words, scored as nobody's.

use super::{Clip, Heard};
use crate::audio::{CHUNK, DECODER_RATE};
use crate::config::VoiceConfig;
use crate::decoder::Decoder;
use crate::endpoint::{Endpointer, Segment};
use anyhow::{Context, Result};
use std::collections::BTreeMap;
use std::path::Path;

const RATE: f64 = DECODER_RATE as f64;
/// Between clips: a person waits a moment between hints.
const GAP_S: f64 = 2.0;
/// Room tone (full scale = 1), uniform noise of this RMS.
const ROOM_TONE_RMS: f64 = 0.0005;

/// The noise under a stream.
enum Bed {
    /// A bed file, looped.
    Loop { samples: Vec<i16>, at: usize },
    /// Room tone, from a seeded generator (the same stream every run).
    RoomTone { state: u64 },
}

impl Bed {
    fn for_condition(dir: &Path, half: &str, condition: &str) -> Result<Self> {
        match condition {
            "white" | "hum" => {
                let path = dir.join(half).join(format!("{condition}.wav"));
                let samples = crate::audio::read_wav(&path)
                    .with_context(|| format!("reading the {condition} bed {}", path.display()))?;
                anyhow::ensure!(!samples.is_empty(), "{}: an empty bed", path.display());
                Ok(Self::Loop { samples, at: 0 })
            }
            _ => Ok(Self::RoomTone {
                state: 0x9E37_79B9_7F4A_7C15,
            }),
        }
    }

    /// Appends `seconds` of the bed to `out`.
    fn extend(&mut self, out: &mut Vec<i16>, seconds: f64) {
        let n = (seconds * RATE).round() as usize;
        match self {
            Self::Loop { samples, at } => {
                for _ in 0..n {
                    out.push(samples[*at]);
                    *at = (*at + 1) % samples.len();
                }
            }
            Self::RoomTone { state } => {
                // The clips' own room tone measures -66 dBFS RMS (sox -m
                // halves each input): the same here, so the floor does not
                // step up 10 dB after every clip.
                let peak = ROOM_TONE_RMS * 3f64.sqrt() * 32768.0;
                for _ in 0..n {
                    // xorshift64: enough for noise, and no dependency.
                    *state ^= *state << 13;
                    *state ^= *state >> 7;
                    *state ^= *state << 17;
                    let unit = (*state >> 11) as f64 / (1u64 << 53) as f64;
                    out.push(((unit * 2.0 - 1.0) * peak) as i16);
                }
            }
        }
    }
}

/// Where a clip lies in its stream (sample indices).
struct Span {
    clip: usize,
    start: u64,
    end: u64,
}

impl Span {
    fn overlap(&self, seg: &Segment) -> u64 {
        self.end
            .min(seg.speech_end)
            .saturating_sub(self.start.max(seg.speech_start))
    }
}

/// One stream per condition, the clips in the manifest's order.
pub(super) fn hear(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    dir: &Path,
    half: &str,
    clips: &[Clip],
) -> Result<Heard> {
    let mut by_condition: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, c) in clips.iter().enumerate() {
        by_condition
            .entry(c.condition.as_str())
            .or_default()
            .push(i);
    }
    let mut heard = Heard::new(clips.len());
    for (condition, members) in by_condition {
        let mut bed = Bed::for_condition(dir, half, condition)?;
        let mut stream = Vec::new();
        let mut spans = Vec::new();
        for &i in &members {
            bed.extend(&mut stream, GAP_S);
            let path = dir.join(&clips[i].file);
            let samples = crate::audio::read_wav(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            let start = stream.len() as u64;
            stream.extend_from_slice(&samples);
            spans.push(Span {
                clip: i,
                start,
                end: stream.len() as u64,
            });
        }
        bed.extend(&mut stream, GAP_S);
        let between_before = heard.between.len();
        let mut ep = Endpointer::new(cfg.endpoint.clone());
        let mut fed = 0u64;
        for chunk in stream.chunks(CHUNK) {
            fed += chunk.len() as u64;
            for seg in ep.push(chunk) {
                place(decoder, cfg, &spans, clips, seg, fed, &mut heard)?;
            }
        }
        if let Some(seg) = ep.finish() {
            place(decoder, cfg, &spans, clips, seg, fed, &mut heard)?;
        }
        tracing::info!(
            condition,
            clips = members.len(),
            seconds = stream.len() as f64 / RATE,
            utterances_between = heard.between.len() - between_before,
            "hint-voice: stream scored"
        );
    }
    Ok(heard)
}

/// Decodes an utterance closed when `closed_at` samples had been fed and
/// counts it for the clip it overlaps most.
fn place(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    spans: &[Span],
    clips: &[Clip],
    seg: Segment,
    closed_at: u64,
    heard: &mut Heard,
) -> Result<()> {
    let best = spans
        .iter()
        .map(|s| (s.overlap(&seg), s))
        .filter(|(o, _)| *o > 0)
        .max_by_key(|(o, _)| *o)
        .map(|(_, s)| s);
    let decoded = crate::offline::decode_segment(decoder, cfg, seg)?;
    match best {
        Some(span) => {
            if decoded.command.is_some() && decoded.command == clips[span.clip].expect {
                let waited = closed_at.saturating_sub(span.end) as f64 * 1e3 / RATE;
                heard.after_clip_ms.push(waited + decoded.decode_ms);
            }
            heard.per_clip[span.clip].push(decoded);
        }
        None => heard.between.push(decoded),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decoder::testing::GoRight;
    use crate::vocab::Command;

    fn write_wav(path: &Path, samples: &[i16]) {
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: 16_000,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(path, spec).unwrap();
        for &s in samples {
            w.write_sample(s).unwrap();
        }
        w.finalize().unwrap();
    }

    /// A clip as corpus.sh pads one: quiet, a 0.5 s tone, quiet.
    fn spoken() -> Vec<i16> {
        let mut v = vec![0i16; 6_400];
        v.extend((0..8_000).map(|i| ((i as f64 * 0.2).sin() * 6_000.0) as i16));
        v.extend(std::iter::repeat(0).take(9_600));
        v
    }

    fn clip(file: &str, condition: &str) -> Clip {
        Clip {
            file: file.into(),
            voice: "test".into(),
            condition: condition.into(),
            kind: "command".into(),
            expect: Some(Command::Right),
            text: "go right".into(),
        }
    }

    #[test]
    fn each_clips_utterance_counts_for_it_and_none_lies_between() {
        let dir = std::env::temp_dir().join(format!("hint-voice-stream-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("dev")).unwrap();
        // A hum bed (about -41 dBFS) for the one clip in hum; the clean
        // ones get room tone.
        let hum: Vec<i16> = (0..16_000)
            .map(|i| ((i as f64 * 0.04).sin() * 400.0) as i16)
            .collect();
        write_wav(&dir.join("dev/hum.wav"), &hum);
        for f in ["a", "b", "c"] {
            write_wav(&dir.join(format!("{f}.wav")), &spoken());
        }
        let clips = [
            clip("a.wav", "clean"),
            clip("b.wav", "hum"),
            clip("c.wav", "clean"),
        ];
        let cfg = VoiceConfig::typed();
        let heard = hear(&mut GoRight, &cfg, &dir, "dev", &clips).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        for (c, d) in clips.iter().zip(&heard.per_clip) {
            assert_eq!(d.len(), 1, "{}: {} utterances", c.file, d.len());
            assert_eq!(d[0].command, Some(Command::Right));
        }
        assert!(heard.between.is_empty());
        assert_eq!(heard.after_clip_ms.len(), 3);
    }

    fn span(start: u64, end: u64) -> Span {
        Span {
            clip: 0,
            start,
            end,
        }
    }

    fn seg(speech_start: u64, speech_end: u64) -> Segment {
        Segment {
            samples: Vec::new(),
            speech_start,
            speech_end,
        }
    }

    #[test]
    fn an_utterance_overlaps_a_clip_by_their_shared_samples() {
        assert_eq!(span(100, 200).overlap(&seg(150, 400)), 50);
        assert_eq!(span(100, 200).overlap(&seg(0, 100)), 0);
        assert_eq!(span(100, 200).overlap(&seg(120, 130)), 10);
    }

    #[test]
    fn room_tone_is_quiet_seeded_noise() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        Bed::RoomTone { state: 7 }.extend(&mut a, 0.5);
        Bed::RoomTone { state: 7 }.extend(&mut b, 0.5);
        assert_eq!(a.len(), 8_000);
        assert_eq!(a, b);
        let rms = (a.iter().map(|&s| f64::from(s).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        let dbfs = 20.0 * (rms / 32768.0).log10();
        assert!((-67.0..-65.0).contains(&dbfs), "{dbfs}");
    }

    #[test]
    fn a_bed_file_loops() {
        let mut bed = Bed::Loop {
            samples: vec![1, 2, 3],
            at: 0,
        };
        let mut out = Vec::new();
        bed.extend(&mut out, 5.0 / RATE);
        assert_eq!(out, [1, 2, 3, 1, 2]);
    }
}
