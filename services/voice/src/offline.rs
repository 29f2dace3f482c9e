//! `hint-voice --decode a.wav b.wav`: each file through the end-pointer and
//! the decoder, one JSON line per utterance on stdout, no bus. The accuracy
//! tests and the clip scripts read these lines.

use crate::config::VoiceConfig;
use crate::decoder::{Decoder, Utterance};
use crate::endpoint::Endpointer;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

pub fn decode_files(decoder: &mut dyn Decoder, cfg: &VoiceConfig, files: &[PathBuf]) -> Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for file in files {
        let samples =
            crate::audio::read_wav(file).with_context(|| format!("reading {}", file.display()))?;
        let mut ep = Endpointer::new(cfg.endpoint.clone());
        let mut segments = ep.push(&samples);
        segments.extend(ep.push(&vec![0; 16_000]));
        segments.extend(ep.finish());
        if segments.is_empty() {
            let line = serde_json::json!({"file": file, "segment": null, "command": null, "why": "no speech"});
            writeln!(out, "{line}")?;
        }
        for (i, seg) in segments.into_iter().enumerate() {
            let t = Instant::now();
            let speech_ms = seg.speech_ms();
            let heard = crate::decoder::reject_long(
                decoder.decode(&Utterance::Audio(seg.samples))?,
                speech_ms,
                cfg.max_command_ms,
            );
            let decode_ms = t.elapsed().as_secs_f64() * 1e3;
            decoder.prepare()?;
            let (command, why) = match &heard {
                None => (None, Some("nothing heard".to_string())),
                Some(h) if h.rejected.is_some() => (None, h.rejected.clone()),
                Some(h) if h.confidence < cfg.min_confidence => {
                    (None, Some(format!("confidence {:.2}", h.confidence)))
                }
                Some(h) => match cfg.vocabulary.classify(&h.text) {
                    Ok(c) => (Some(c.name()), None),
                    Err(e) => (None, Some(e.to_string())),
                },
            };
            let line = serde_json::json!({
                "file": file, "segment": i,
                "text": heard.as_ref().map(|h| h.text.clone()),
                "confidence": heard.as_ref().map(|h| h.confidence),
                "command": command, "why": why, "note": heard.as_ref().and_then(|h| h.note.clone()), "decode_ms": (decode_ms * 10.0).round() / 10.0, "speech_ms": speech_ms,
            });
            writeln!(out, "{line}")?;
        }
    }
    Ok(())
}
