//! hint-foxglove: a Foxglove WebSocket server with the recorder's channels,
//! fed live from every topic of a domain. Open Foxglove (or Lichtblick),
//! "Open connection", `ws://HOST:PORT`, and load deploy/foxglove/hint-lab.json.
//!
//! Layout: `cli` (the flags), `live` (the channels and the tap feeding them).

mod cli;
mod live;

use anyhow::{ensure, Context as _, Result};
use clap::Parser;
use hint_observe::Tap;
use hint_record::channels::Translator;
use hint_record::clock::WallClock;
use hint_record::selection::{load_scene, TopicSelection};
use std::time::Duration;
use tracing::info;

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = cli::Args::parse();
    ensure!(
        args.service.config.is_none(),
        "hint-foxglove reads no --config file"
    );
    let selection = TopicSelection::new(&args.topics)?;
    let select = |name: &str| selection.accepts(name);
    let scene = load_scene(args.scene.as_deref())?;
    let bus = args.service.open_bus("hint-foxglove")?;
    let clock = WallClock::measure();
    let translator = Translator::new(scene.as_ref(), clock, select);

    let context = foxglove::Context::new();
    let channels = live::channels(&context, &translator)?;
    let (host, port) = (&args.host, args.port);
    let server = foxglove::WebSocketServer::new()
        .name("hint-foxglove")
        .bind(host, port)
        .context(&context)
        .start_blocking()
        .with_context(|| format!("starting the WebSocket server on {host}:{port}"))?;
    let url = format!("ws://{host}:{}", server.port());
    // On stdout, for people and scripts; logs go to stderr.
    println!("listening on {url}");
    info!(%url, domain = bus.domain().name(), channels = channels.len(), "serving the lab live");

    let tap = Tap::open(&bus, select)?;
    let duration = args.duration.map(Duration::from_secs_f64);
    live::serve(&bus, &tap, translator, &channels, clock, duration)?;
    info!("stopping");
    server.stop().wait_blocking();
    Ok(())
}
