//! hint-voice: speech (or typed lines) → directional hints on the bus.
//!
//! config → decoder → open topics → loop: audio chunks through the
//! end-pointer, each utterance decoded, classified and published with the
//! pose at its end. `--decode` runs WAV files offline and prints JSON lines.

mod audio;
mod config;
mod corpus;
mod decoder;
mod endpoint;
mod offline;
mod service;
mod vocab;

use anyhow::{Context, Result};
use clap::Parser;
use config::{Engine, VoiceConfig};
use decoder::Utterance;
use hint_bus::{Bus, BusConfig};
use hint_msgs::{monotonic_ns, HintSource};
use service::{Role, UtteranceTimes, VoicePublisher};
use std::path::PathBuf;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};
use tracing::{info, warn};

#[derive(Debug, Parser)]
#[command(about = "Voice commands to directional hints")]
struct Args {
    /// The voice config (deploy/lab/voice-*.toml); without it: typed, English.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Overrides the config's engine.
    #[arg(long, value_enum)]
    engine: Option<Engine>,
    /// Overrides the config's decoder_id (the label on hints).
    #[arg(long)]
    decoder_id: Option<String>,
    /// The bus domain (HINT_DOMAIN wins).
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
    /// The lab's blimps (deploy/lab/multi/blimps.toml): their spoken names
    /// join the vocabulary ("two, go left"), unless the config's
    /// `[vocabulary.blimps]` names them already.
    #[arg(long)]
    roster: Option<PathBuf>,
    /// Input: lines of text on stdin (the default for the typed engine).
    #[arg(long)]
    typed: bool,
    /// Input: WAV files, one after another with a pause between.
    #[arg(long, num_args = 1..)]
    wav: Vec<PathBuf>,
    /// Pace WAV input at real time, as a microphone gives it.
    #[arg(long)]
    realtime: bool,
    /// Input: raw mono s16le on stdin at this rate (Hz).
    #[arg(long)]
    raw_rate: Option<u32>,
    /// Input: the default microphone (build with `--features mic`).
    #[arg(long)]
    mic: bool,
    /// Start as the standby of a hot swap: hints held until the active
    /// voice process hands over.
    #[arg(long)]
    standby: bool,
    /// After the input ends, stay this long so subscribers take the last messages.
    #[arg(long, default_value_t = 500)]
    linger_ms: u64,
    /// Offline: decode these WAV files, print one JSON line per utterance, no bus.
    #[arg(long, num_args = 1..)]
    decode: Vec<PathBuf>,
    /// Offline: score the decoder on a corpus made by tools/voice/corpus.sh
    /// (its folder): the clips of the config's language in `--half`; a JSON
    /// summary on stdout, the table and every miss on stderr.
    #[arg(long)]
    corpus: Option<PathBuf>,
    /// The corpus half to score: dev (tuning may look at it) or eval.
    #[arg(long, default_value = "eval")]
    half: String,
}

enum Input {
    Chunk(Vec<i16>),
    Line(String),
    End,
}

fn spawn_input(
    args: &mut Args,
    cfg: &VoiceConfig,
) -> Result<(mpsc::Receiver<(Input, u64)>, String)> {
    let named = args.typed || !args.wav.is_empty() || args.raw_rate.is_some() || args.mic;
    if !named {
        match cfg.input {
            Some(config::InputKind::Typed) => args.typed = true,
            Some(config::InputKind::Mic) => args.mic = true,
            Some(config::InputKind::Stdin) => args.raw_rate = Some(cfg.raw_rate_hz),
            None => {}
        }
    }
    let engine = cfg.engine;
    let (tx, rx) = mpsc::sync_channel::<(Input, u64)>(1024);
    let send =
        move |tx: &mpsc::SyncSender<(Input, u64)>, i: Input| tx.send((i, monotonic_ns())).is_ok();
    if args.typed
        || (engine == Engine::Typed && args.wav.is_empty() && args.raw_rate.is_none() && !args.mic)
    {
        std::thread::spawn(move || {
            for line in std::io::stdin().lines() {
                let Ok(line) = line else { break };
                if !send(&tx, Input::Line(line)) {
                    return;
                }
            }
            send(&tx, Input::End);
        });
        return Ok((rx, "typed lines on stdin".into()));
    }
    let mut sources: Vec<Box<dyn audio::AudioSource>> = Vec::new();
    for p in &args.wav {
        sources.push(Box::new(audio::WavSource::open(p, args.realtime)?));
    }
    if let Some(rate) = args.raw_rate {
        sources.push(Box::new(audio::StdinSource::new(rate)));
    }
    if args.mic {
        #[cfg(feature = "mic")]
        sources.push(Box::new(audio::MicSource::open()?));
        #[cfg(not(feature = "mic"))]
        anyhow::bail!("--mic needs a build with `--features mic`");
    }
    anyhow::ensure!(
        !sources.is_empty(),
        "no input: give --typed, --wav, --raw-rate or --mic"
    );
    let what = sources
        .iter()
        .map(|s| s.describe())
        .collect::<Vec<_>>()
        .join(", then ");
    let realtime = args.realtime;
    std::thread::spawn(move || {
        for mut s in sources {
            loop {
                match s.next_chunk() {
                    Ok(Some(c)) => {
                        if !send(&tx, Input::Chunk(c)) {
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
                if !send(&tx, Input::Chunk(vec![0; audio::CHUNK])) {
                    return;
                }
            }
        }
        send(&tx, Input::End);
    });
    Ok((rx, what))
}

/// An utterance the end-pointer closed while handling the chunk that
/// arrived at `arrival_ns`, `fed` samples into the stream: its speech ended
/// that many samples before.
fn on_segment(
    decoder: &mut dyn decoder::Decoder,
    out: &mut VoicePublisher,
    seg: endpoint::Segment,
    arrival_ns: u64,
    fed: u64,
) -> Result<()> {
    let back_ns = fed.saturating_sub(seg.speech_end) * 1_000_000_000 / audio::DECODER_RATE as u64;
    let times = UtteranceTimes {
        speech_end_ns: arrival_ns.saturating_sub(back_ns),
    };
    let pose = out.pose_now()?;
    let heard = decoder.decode(&Utterance::Audio(seg.samples))?;
    out.heard(heard, times, pose)?;
    Ok(())
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let mut args = Args::parse();
    let mut cfg = match &args.config {
        Some(p) => hint_runtime::load_toml::<VoiceConfig>(p)?,
        None => VoiceConfig::typed(),
    };
    if let Some(e) = args.engine {
        cfg.engine = e;
    }
    if let Some(id) = &args.decoder_id {
        cfg.decoder_id = Some(id.clone());
    }
    if let Some(path) = &args.roster {
        let roster = hint_runtime::Roster::load(path)?;
        cfg.vocabulary.name_blimps(
            roster
                .blimps
                .iter()
                .map(|b| (b.id.as_str(), b.names.as_slice())),
        );
    }
    cfg.validate()
        .map_err(anyhow::Error::msg)
        .context("the voice config")?;
    let label = cfg.decoder_id();
    let started = Instant::now();
    let mut decoder = decoder::open(&cfg).context("opening the decoder")?;
    info!(decoder = %label, engine = decoder.engine(), language = %cfg.vocabulary.language,
        min_confidence = cfg.min_confidence, load_ms = started.elapsed().as_millis() as u64, "hint-voice: decoder ready");
    if !args.decode.is_empty() {
        return offline::decode_files(decoder.as_mut(), &cfg, &args.decode);
    }
    if let Some(dir) = &args.corpus {
        return corpus::score(decoder.as_mut(), &cfg, dir, &args.half);
    }

    let bus = Bus::open(
        &BusConfig::new("hint-voice", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )
    .context("opening the bus")?;
    let (rx, input) = spawn_input(&mut args, &cfg)?;
    let typed_input = input.starts_with("typed");
    let source = if typed_input {
        HintSource::Typed
    } else {
        HintSource::Voice
    };
    let role = if args.standby {
        Role::Standby
    } else {
        Role::Active
    };
    let mut out = VoicePublisher::open(
        &bus,
        &label,
        source,
        cfg.vocabulary.clone(),
        cfg.min_confidence,
        role,
    )?;
    let mut endpointer = endpoint::Endpointer::new(cfg.endpoint.clone());
    let max_utterance = Duration::from_millis(cfg.endpoint.max_utterance_ms as u64 + 1000);
    info!(domain = bus.domain().name(), decoder = %label, %input, ?role, "hint-voice: listening");

    let mut fed: u64 = 0;
    let mut stopping: Option<Instant> = None;
    loop {
        if stopping.is_none() && bus.stop_requested() {
            info!(
                in_speech = endpointer.in_speech(),
                "stop requested: finishing the utterance in flight"
            );
            stopping = Some(Instant::now());
        }
        if let Some(t) = stopping {
            if !endpointer.in_speech() || t.elapsed() > max_utterance {
                break;
            }
        }
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok((Input::Chunk(c), at)) => {
                fed += c.len() as u64;
                for seg in endpointer.push(&c) {
                    on_segment(decoder.as_mut(), &mut out, seg, at, fed)?;
                }
            }
            Ok((Input::Line(line), at)) => {
                let pose = out.pose_now()?;
                let heard = decoder.decode(&Utterance::Text(line))?;
                out.heard(heard, UtteranceTimes { speech_end_ns: at }, pose)?;
            }
            Ok((Input::End, _)) | Err(RecvTimeoutError::Disconnected) => {
                if let Some(seg) = endpointer.finish() {
                    let at = monotonic_ns();
                    on_segment(decoder.as_mut(), &mut out, seg, at, fed)?;
                }
                info!("input ended");
                break;
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        out.poll()?;
        bus.maintain();
    }
    out.hand_over()?;
    std::thread::sleep(Duration::from_millis(args.linger_ms));
    info!(hints = out.published_hints, "hint-voice: stopped");
    Ok(())
}
