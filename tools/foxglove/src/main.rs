//! hint-foxglove: a Foxglove WebSocket server with the recorder's channels,
//! fed live from every topic of a domain. Open Foxglove (or Lichtblick),
//! "Open connection", `ws://HOST:PORT`, and load deploy/foxglove/hint-lab.json.

use anyhow::{Context as _, Result};
use clap::Parser;
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema};
use hint_bus::{Bus, BusConfig};
use hint_observe::Tap;
use hint_record::channels::Translator;
use hint_record::clock::WallClock;
use hint_record::selection::{load_scene, TopicSelection};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tracing::info;

#[derive(Parser, Debug)]
#[command(
    name = "hint-foxglove",
    version,
    about = "Serve a HINT lab's topics live to Foxglove over its WebSocket protocol"
)]
struct Args {
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
    /// Address to listen on (0.0.0.0 to let other machines connect).
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Port (0: any free one; the chosen one is printed).
    #[arg(long, default_value_t = 8765)]
    port: u16,
    /// The lab's scene TOML (goals and obstacles in the 3D scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Only these topics (comma-separated names); all by default.
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    let args = Args::parse();
    let selection = TopicSelection::new(&args.topics)?;
    let select = |name: &str| selection.accepts(name);
    let scene = load_scene(args.scene.as_deref())?;
    let bus = Bus::open(
        &BusConfig::new("hint-foxglove", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )?;
    let clock = WallClock::measure();
    let mut translator = Translator::new(scene.as_ref(), clock, select);

    let context = Context::new();
    let channels: Vec<Arc<RawChannel>> = translator
        .channels()
        .iter()
        .map(|c| {
            ChannelBuilder::new(&c.topic)
                .message_encoding(&c.message_encoding)
                .schema(Schema::new(
                    &c.schema_name,
                    &c.schema_encoding,
                    c.schema_data.clone(),
                ))
                .context(&context)
                .build_raw()
                .with_context(|| format!("creating the channel {}", c.topic))
        })
        .collect::<Result<_>>()?;
    let server = foxglove::WebSocketServer::new()
        .name("hint-foxglove")
        .bind(&args.host, args.port)
        .context(&context)
        .start_blocking()
        .with_context(|| {
            format!(
                "starting the WebSocket server on {}:{}",
                args.host, args.port
            )
        })?;
    let url = format!("ws://{}:{}", args.host, server.port());
    // On stdout, for people and scripts; logs go to stderr.
    println!("listening on {url}");
    info!(%url, domain = bus.domain().name(), channels = channels.len(), "serving the lab live");

    let tap = Tap::open(&bus, select)?;
    let send = |frames: Vec<hint_record::channels::Frame>| {
        for f in frames {
            channels[f.channel].log_with_meta(
                &f.data,
                PartialMetadata {
                    log_time: Some(f.log_time),
                },
            );
        }
    };
    send(translator.layout(clock.now()));
    // Both callbacks of the tap translate: one owner, borrowed in turn.
    let translator = std::cell::RefCell::new(translator);
    let started = Instant::now();
    let mut last_drops = Instant::now();
    let deadline = args.duration.map(Duration::from_secs_f64);
    tap.run(
        &bus,
        Duration::from_millis(100),
        |obs| send(translator.borrow_mut().translate(&obs)),
        |tap| {
            if last_drops.elapsed() >= Duration::from_secs(1) {
                last_drops = Instant::now();
                send(translator.borrow().drops(&tap.stats(), clock.now()));
            }
            match deadline {
                Some(d) if started.elapsed() >= d => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        },
    )?;
    info!("stopping");
    server.stop().wait_blocking();
    Ok(())
}
