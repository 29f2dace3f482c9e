//! Where utterances come from: typed lines or audio (WAV files, raw s16le
//! on stdin, the microphone), chosen from the flags, else the config's
//! `input`. A thread reads it and hands each chunk or line, stamped on
//! arrival, to the loop over a channel.

use crate::audio::{self, AudioSource};
use crate::config::{Engine, InputKind, VoiceConfig};
use hint_msgs::{monotonic_ns, HintSource};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;
use tracing::warn;

/// The input flags (at most one kind is used: `--typed` wins).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct InputFlags {
    /// Input: lines of text on stdin (the default for the typed engine).
    #[arg(long)]
    pub typed: bool,
    /// Input: WAV files, one after another with a pause between.
    #[arg(long, num_args = 1..)]
    pub wav: Vec<PathBuf>,
    /// Pace WAV input at real time, as a microphone gives it.
    #[arg(long)]
    pub realtime: bool,
    /// Input: raw mono s16le on stdin at this rate (Hz).
    #[arg(long)]
    pub raw_rate: Option<u32>,
    /// Input: the default microphone (build with `--features mic`).
    #[arg(long)]
    pub mic: bool,
}

/// The audio inputs, played one after another in this order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AudioInputs {
    pub wav: Vec<PathBuf>,
    pub realtime: bool,
    pub raw_rate: Option<u32>,
    pub mic: bool,
}

/// What the person does: types, or speaks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Choice {
    Typed,
    Audio(AudioInputs),
}

impl Choice {
    /// What the hints say they came from.
    pub fn hint_source(&self) -> HintSource {
        match self {
            Choice::Typed => HintSource::Typed,
            Choice::Audio(_) => HintSource::Voice,
        }
    }
}

/// The flags' input, else the config's; the typed engine types by default.
pub fn choose(flags: &InputFlags, cfg: &VoiceConfig) -> anyhow::Result<Choice> {
    let mut f = flags.clone();
    let named = f.typed || !f.wav.is_empty() || f.raw_rate.is_some() || f.mic;
    if !named {
        match cfg.input {
            Some(InputKind::Typed) => f.typed = true,
            Some(InputKind::Mic) => f.mic = true,
            Some(InputKind::Stdin) => f.raw_rate = Some(cfg.raw_rate_hz),
            None => {}
        }
    }
    let audio = !f.wav.is_empty() || f.raw_rate.is_some() || f.mic;
    if f.typed || (cfg.engine == Engine::Typed && !audio) {
        return Ok(Choice::Typed);
    }
    anyhow::ensure!(audio, "no input: give --typed, --wav, --raw-rate or --mic");
    anyhow::ensure!(
        !f.mic || cfg!(feature = "mic"),
        "--mic needs a build with `--features mic`"
    );
    Ok(Choice::Audio(AudioInputs {
        wav: f.wav,
        realtime: f.realtime,
        raw_rate: f.raw_rate,
        mic: f.mic,
    }))
}

/// One thing the input thread hands over.
pub enum Event {
    Chunk(Vec<i16>),
    Line(String),
    End,
}

/// The running input: its events, each with its arrival (monotonic ns).
pub struct Stream {
    pub events: mpsc::Receiver<(Event, u64)>,
    /// For the logs ("typed lines on stdin", the files, the device).
    pub what: String,
}

fn send(tx: &mpsc::SyncSender<(Event, u64)>, e: Event) -> bool {
    tx.send((e, monotonic_ns())).is_ok()
}

/// Start reading `choice` on its own thread.
pub fn spawn(choice: &Choice) -> anyhow::Result<Stream> {
    let (tx, events) = mpsc::sync_channel::<(Event, u64)>(1024);
    let a = match choice {
        Choice::Typed => {
            std::thread::spawn(move || {
                for line in std::io::stdin().lines() {
                    let Ok(line) = line else { break };
                    if !send(&tx, Event::Line(line)) {
                        return;
                    }
                }
                send(&tx, Event::End);
            });
            let what = "typed lines on stdin".into();
            return Ok(Stream { events, what });
        }
        Choice::Audio(a) => a,
    };
    let mut sources: Vec<Box<dyn AudioSource>> = Vec::new();
    for p in &a.wav {
        sources.push(Box::new(audio::WavSource::open(p, a.realtime)?));
    }
    if let Some(rate) = a.raw_rate {
        sources.push(Box::new(audio::StdinSource::new(rate)));
    }
    if a.mic {
        #[cfg(feature = "mic")]
        sources.push(Box::new(audio::MicSource::open()?));
        #[cfg(not(feature = "mic"))]
        unreachable!("choose() refuses --mic without the feature");
    }
    let what = sources
        .iter()
        .map(|s| s.describe())
        .collect::<Vec<_>>()
        .join(", then ");
    let realtime = a.realtime;
    std::thread::spawn(move || {
        for mut s in sources {
            loop {
                match s.next_chunk() {
                    Ok(Some(c)) => {
                        if !send(&tx, Event::Chunk(c)) {
                            return;
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        warn!(error = %e, "audio input failed");
                        break;
                    }
                }
            }
            // A pause after each file, so its last utterance ends.
            for _ in 0..30 {
                if realtime {
                    std::thread::sleep(Duration::from_millis(20));
                }
                if !send(&tx, Event::Chunk(vec![0; audio::CHUNK])) {
                    return;
                }
            }
        }
        send(&tx, Event::End);
    });
    Ok(Stream { events, what })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine(e: Engine) -> VoiceConfig {
        VoiceConfig {
            engine: e,
            ..VoiceConfig::typed()
        }
    }

    #[test]
    fn the_typed_engine_types_unless_audio_is_named() {
        let none = InputFlags::default();
        assert_eq!(
            choose(&none, &engine(Engine::Typed)).unwrap(),
            Choice::Typed
        );
        let wav = InputFlags {
            wav: vec!["a.wav".into()],
            ..InputFlags::default()
        };
        let Choice::Audio(a) = choose(&wav, &engine(Engine::Typed)).unwrap() else {
            panic!("--wav is audio");
        };
        assert_eq!(a.wav, vec![PathBuf::from("a.wav")]);
        assert_eq!(Choice::Typed.hint_source(), HintSource::Typed);
        assert_eq!(Choice::Audio(a).hint_source(), HintSource::Voice);
    }

    #[test]
    fn the_configs_input_applies_only_when_no_flag_names_one() {
        let cfg = VoiceConfig {
            input: Some(InputKind::Stdin),
            raw_rate_hz: 22_050,
            ..engine(Engine::Pocketsphinx)
        };
        let Choice::Audio(a) = choose(&InputFlags::default(), &cfg).unwrap() else {
            panic!("stdin audio");
        };
        assert_eq!((a.raw_rate, a.mic), (Some(22_050), false));
        let typed = InputFlags {
            typed: true,
            ..InputFlags::default()
        };
        assert_eq!(choose(&typed, &cfg).unwrap(), Choice::Typed);
        let e = choose(&InputFlags::default(), &engine(Engine::Vosk)).unwrap_err();
        assert!(e.to_string().contains("no input"), "{e}");
        let mic = InputFlags {
            mic: true,
            ..InputFlags::default()
        };
        assert_eq!(choose(&mic, &cfg).is_ok(), cfg!(feature = "mic"));
    }
}
