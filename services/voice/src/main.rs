//! hint-voice: speech (or typed lines) → directional hints on the bus.
//!
//! config → decoder → open topics → loop (`listen.rs`): audio chunks
//! through the end-pointer, each utterance decoded, classified and
//! published with the pose at its end (`service.rs`). `--decode` runs WAV
//! files offline and prints JSON lines; `--corpus` scores the decoder.

mod acceptance;
mod args;
mod audio;
#[cfg_attr(not(feature = "moonshine"), allow(dead_code))] // read by the transcript decoder
mod command_prefix;
mod config;
mod corpus;
mod decoder;
mod endpoint;
mod highpass;
mod input;
mod listen;
mod offline;
#[cfg_attr(not(feature = "moonshine"), allow(dead_code))] // read by the transcript decoder
mod phonetic;
mod service;
mod vocab;

use anyhow::{Context, Result};
use clap::Parser;
use std::time::{Duration, Instant};
use tracing::info;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = args::Args::parse();
    let cfg = args.voice_config()?; // validated: nothing is open yet
    let label = cfg.decoder_id();
    let started = Instant::now();
    let mut decoder = decoder::open(&cfg).context("opening the decoder")?;
    info!(decoder = %label, engine = decoder.engine(), language = %cfg.vocabulary.language,
        min_confidence = cfg.min_confidence, load_ms = started.elapsed().as_millis() as u64, "hint-voice: decoder ready");
    if !args.decode.is_empty() {
        return offline::decode_files(decoder.as_mut(), &cfg, &args.decode);
    }
    if let Some(dir) = &args.corpus {
        return corpus::score(decoder.as_mut(), &cfg, dir, &args.half, args.stream);
    }
    // Before the bus opens: a command line that names no input ends here.
    let choice = input::choose(&args.input, &cfg)?;
    let bus = args.service.open_bus("hint-voice")?;
    let linger = Duration::from_millis(args.linger_ms);
    listen::serve(&bus, &cfg, decoder, &choice, args.role(), linger)
}
