//! `hint-voice --decode a.wav b.wav`: each file through the end-pointer and
//! the decoder, one JSON line per utterance on stdout, no bus. The accuracy
//! tests and the clip scripts read these lines.

use crate::config::VoiceConfig;
use crate::decoder::{Decoder, Utterance};
use crate::endpoint::{Endpointer, Segment};
use crate::vocab::Command;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// One utterance of a file, as the service would judge it.
pub struct Decoded {
    pub text: Option<String>,
    pub confidence: Option<f32>,
    pub command: Option<Command>,
    pub why: Option<String>,
    pub note: Option<String>,
    pub decode_ms: f64,
    pub speech_ms: u64,
}

/// Every utterance the end-pointer finds in a WAV file, decoded and classified.
pub fn decode_file(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    file: &Path,
) -> Result<Vec<Decoded>> {
    let samples =
        crate::audio::read_wav(file).with_context(|| format!("reading {}", file.display()))?;
    decode_samples(decoder, cfg, samples)
}

/// [`decode_file`] on audio already read (16 kHz mono).
fn decode_samples(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    samples: Vec<i16>,
) -> Result<Vec<Decoded>> {
    let mut ep = Endpointer::new(cfg.endpoint.clone());
    let mut segments = ep.push(&samples);
    segments.extend(ep.push(&vec![0; 16_000]));
    segments.extend(ep.finish());
    segments
        .into_iter()
        .map(|seg| decode_segment(decoder, cfg, seg))
        .collect()
}

/// One utterance decoded and judged, the decoder made ready for the next.
pub fn decode_segment(
    decoder: &mut dyn Decoder,
    cfg: &VoiceConfig,
    seg: Segment,
) -> Result<Decoded> {
    let t = Instant::now();
    let speech_ms = seg.speech_ms();
    let heard = decoder.decode(&Utterance::Audio(seg.samples))?;
    let decode_ms = t.elapsed().as_secs_f64() * 1e3;
    decoder.prepare()?;
    let (command, why) = match &heard {
        None => (None, Some("nothing heard".to_string())),
        Some(h) => match cfg.acceptance().judge(&cfg.vocabulary, h) {
            Ok(u) => (Some(u.command), None),
            Err(why) => (None, Some(why)),
        },
    };
    Ok(Decoded {
        text: heard.as_ref().map(|h| h.text.clone()),
        confidence: heard.as_ref().map(|h| h.confidence),
        command,
        why,
        note: heard.and_then(|h| h.note),
        decode_ms,
        speech_ms,
    })
}

pub fn decode_files(decoder: &mut dyn Decoder, cfg: &VoiceConfig, files: &[PathBuf]) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut unreadable = 0;
    for file in files {
        // A file it cannot read is a line of its own, not the end of the run.
        let decoded = match crate::audio::read_wav(file) {
            Err(e) => {
                unreadable += 1;
                tracing::warn!(file = %file.display(), cause = %e, "hint-voice: file skipped");
                let line = serde_json::json!({"file": file, "segment": null, "command": null, "why": e.to_string()});
                writeln!(out, "{line}")?;
                continue;
            }
            Ok(samples) => decode_samples(decoder, cfg, samples)?,
        };
        if decoded.is_empty() {
            let line = serde_json::json!({"file": file, "segment": null, "command": null, "why": "no speech"});
            writeln!(out, "{line}")?;
        }
        for (i, d) in decoded.into_iter().enumerate() {
            let line = serde_json::json!({
                "file": file, "segment": i,
                "text": d.text, "confidence": d.confidence,
                "command": d.command.map(|c| c.name()), "why": d.why, "note": d.note,
                "decode_ms": (d.decode_ms * 10.0).round() / 10.0, "speech_ms": d.speech_ms,
            });
            writeln!(out, "{line}")?;
        }
    }
    if unreadable > 0 {
        anyhow::bail!("{unreadable} of {} files could not be read", files.len());
    }
    Ok(())
}
