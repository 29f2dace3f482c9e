//! Where a question's words go: espeak-ng (to the loudspeaker or a WAV file
//! per question), or only the log. The service holds a `Box<dyn Speaker>`;
//! its tests use a fake that records what it was asked to say.

use serde::Deserialize;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use thiserror::Error;
use tracing::warn;

#[derive(Debug, Error)]
pub enum SpeakError {
    #[error("could not start {program}: {source}")]
    Spawn {
        program: String,
        #[source]
        source: std::io::Error,
    },
    #[error("could not make the WAV folder {path}: {source}")]
    WavDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// What became of one utterance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Utterance {
    /// The engine's name, as published: "espeak-ng", "log".
    pub engine: &'static str,
    /// It went to a loudspeaker or a sound file (not only the log).
    pub audible: bool,
    /// The WAV file it is written to, if any.
    pub wav: Option<PathBuf>,
}

pub trait Speaker {
    /// Start saying `text` (never waits for the speech to end); `id`
    /// names the utterance (a WAV file's name).
    fn say(&mut self, id: u64, text: &str) -> Result<Utterance, SpeakError>;

    /// Collect utterances that ended; log those that failed. Never blocks.
    fn reap(&mut self) {}

    /// Wait for every utterance under way (on stop, and in tests).
    fn finish(&mut self) {}
}

/// `[speech]`: the engine and its voice.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeechConfig {
    /// "espeak-ng" (the default) or "log" (no sound: the question is only
    /// logged and published).
    pub engine: Engine,
    /// The espeak-ng executable (a name on PATH or a path).
    pub program: String,
    /// espeak-ng's voice (`-v`): "en", "en-us", "ko".
    pub voice: String,
    /// Speaking rate (`-s`), words per minute.
    pub words_per_minute: u32,
    /// Write each question to `<wav_dir>/question-<n>.wav` (n counts this
    /// process's utterances from 1) instead of the loudspeaker: a machine
    /// without audio out, the simulated lab.
    pub wav_dir: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum Engine {
    #[serde(rename = "espeak-ng")]
    EspeakNg,
    #[serde(rename = "log")]
    Log,
}

impl Default for SpeechConfig {
    fn default() -> Self {
        Self {
            engine: Engine::EspeakNg,
            program: "espeak-ng".into(),
            voice: "en".into(),
            words_per_minute: 160,
            wav_dir: None,
        }
    }
}

impl SpeechConfig {
    pub fn validate(&self) -> anyhow::Result<()> {
        let wpm = self.words_per_minute as f64;
        hint_runtime::check_ranges(&[(
            "speech.words_per_minute",
            wpm,
            (80.0..=450.0).contains(&wpm),
            "in [80, 450] (espeak-ng's range)",
        )])?;
        anyhow::ensure!(!self.program.is_empty(), "speech.program is empty");
        anyhow::ensure!(!self.voice.is_empty(), "speech.voice is empty");
        Ok(())
    }

    /// The speaker this config names.
    pub fn speaker(&self) -> Result<Box<dyn Speaker>, SpeakError> {
        Ok(match self.engine {
            Engine::Log => Box::new(LogOnly),
            Engine::EspeakNg => Box::new(Espeak::new(self.clone())?),
        })
    }
}

/// No sound: the service's own log line is all there is.
pub struct LogOnly;

impl Speaker for LogOnly {
    fn say(&mut self, _id: u64, _text: &str) -> Result<Utterance, SpeakError> {
        Ok(Utterance {
            engine: "log",
            audible: false,
            wav: None,
        })
    }
}

/// espeak-ng, one child process per utterance; several may overlap (two
/// blimps asking at once), each reaped when it ends.
pub struct Espeak {
    config: SpeechConfig,
    running: Vec<(u64, Child)>,
}

impl Espeak {
    pub fn new(config: SpeechConfig) -> Result<Self, SpeakError> {
        if let Some(dir) = &config.wav_dir {
            std::fs::create_dir_all(dir).map_err(|source| SpeakError::WavDir {
                path: dir.clone(),
                source,
            })?;
        }
        Ok(Self {
            config,
            running: Vec::new(),
        })
    }

    fn reaped(id: u64, status: std::io::Result<std::process::ExitStatus>) {
        match status {
            Ok(s) if s.success() => {}
            Ok(s) => warn!(
                question = id,
                status = %s,
                "espeak-ng failed (no audio out? set speech.wav_dir or engine = \"log\")"
            ),
            Err(e) => warn!(question = id, error = %e, "could not wait for espeak-ng"),
        }
    }
}

impl Speaker for Espeak {
    fn say(&mut self, id: u64, text: &str) -> Result<Utterance, SpeakError> {
        let c = &self.config;
        let mut cmd = Command::new(&c.program);
        cmd.arg("-v")
            .arg(&c.voice)
            .arg("-s")
            .arg(c.words_per_minute.to_string());
        let wav = c
            .wav_dir
            .as_ref()
            .map(|dir| dir.join(format!("question-{id}.wav")));
        if let Some(path) = &wav {
            cmd.arg("-w").arg(path);
        }
        // The text after "--": a question never reads as a flag.
        cmd.arg("--").arg(text);
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        let child = cmd.spawn().map_err(|source| SpeakError::Spawn {
            program: c.program.clone(),
            source,
        })?;
        self.running.push((id, child));
        Ok(Utterance {
            engine: "espeak-ng",
            audible: true,
            wav,
        })
    }

    fn reap(&mut self) {
        self.running
            .retain_mut(|(id, child)| match child.try_wait() {
                Ok(None) => true,
                Ok(Some(status)) => {
                    Self::reaped(*id, Ok(status));
                    false
                }
                Err(e) => {
                    Self::reaped(*id, Err(e));
                    false
                }
            });
    }

    fn finish(&mut self) {
        for (id, mut child) in self.running.drain(..) {
            Self::reaped(id, child.wait());
        }
    }
}

impl Drop for Espeak {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn espeak_ng_writes_the_question_as_a_wav_file() {
        let dir = std::env::temp_dir().join(format!("hint-speak-wav-{}", std::process::id()));
        let mut s = Espeak::new(SpeechConfig {
            wav_dir: Some(dir.clone()),
            ..SpeechConfig::default()
        })
        .unwrap();
        let u = s.say(4, "Do you mean the door or the window?").unwrap();
        assert!(u.audible);
        s.finish();
        let path = u.wav.expect("a WAV file");
        assert_eq!(path, dir.join("question-4.wav"));
        let bytes = std::fs::read(&path).unwrap();
        // RIFF/WAVE header, then about 2 s of 22 kHz 16-bit speech.
        assert_eq!(&bytes[..4], b"RIFF");
        assert_eq!(&bytes[8..12], b"WAVE");
        assert!(bytes.len() > 22_050, "{} bytes", bytes.len());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_missing_program_is_an_error_naming_it() {
        let mut s = Espeak::new(SpeechConfig {
            program: "/nonexistent/espeak-ng".into(),
            ..SpeechConfig::default()
        })
        .unwrap();
        let e = s.say(1, "door or window?").unwrap_err().to_string();
        assert!(e.contains("/nonexistent/espeak-ng"), "{e}");
    }

    #[test]
    fn the_config_refuses_unknown_keys_and_a_rate_out_of_range() {
        let c: SpeechConfig = hint_runtime::parse_toml("engine = \"log\"").unwrap();
        assert_eq!(c.engine, Engine::Log);
        assert!(hint_runtime::parse_toml::<SpeechConfig>("volume = 3").is_err());
        let slow = SpeechConfig {
            words_per_minute: 10,
            ..SpeechConfig::default()
        };
        let e = format!("{:#}", slow.validate().unwrap_err());
        assert!(e.contains("words_per_minute"), "{e}");
    }
}
