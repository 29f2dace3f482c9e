//! hint-record: every topic of a domain into an MCAP file; `export --csv`
//! and `info` read one back.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use hint_bus::{Bus, BusConfig};
use hint_observe::Tap;
use hint_record::channels::Translator;
use hint_record::clock::WallClock;
use hint_record::file::{self, FileError, McapRecorder, MetadataMap};
use hint_record::metadata;
use hint_record::selection::{load_scene, TopicSelection};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tracing::{info, warn};

#[derive(Parser, Debug)]
#[command(
    name = "hint-record",
    version,
    about = "Record a HINT lab's topics into MCAP (Foxglove schemas), and read recordings back"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Record every topic of a domain until SIGINT/SIGTERM or --duration.
    Record(RecordArgs),
    /// Export a recording's HINT topics: one CSV file per topic.
    Export {
        /// Folder for the CSV files (`hint_mocap_pose.csv`, ...).
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
        /// The MCAP file.
        file: PathBuf,
    },
    /// Print a recording's channels, message counts, metadata and drops.
    Info {
        file: PathBuf,
        /// As JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args, Debug)]
struct RecordArgs {
    /// The MCAP file to write (replaced if it exists).
    #[arg(short, long)]
    out: PathBuf,
    /// iceoryx2 domain (else $HINT_DOMAIN, else "lab").
    #[arg(long)]
    domain: Option<String>,
    /// The blimp this process serves: its per-blimp topics are
    /// `hint/<blimp>/...` (else $HINT_BLIMP, else "one").
    #[arg(long)]
    blimp: Option<String>,
    /// The lab's scene TOML (goals and obstacles drawn in the 3D scene; stored in the file).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// A folder of the lab's service configs (deploy/lab): each TOML stored in the file.
    #[arg(long, value_name = "DIR")]
    lab_config: Option<PathBuf>,
    /// Only these topics (comma-separated names); all by default.
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Close a chunk and flush the file at least this often: a recorder
    /// killed with SIGKILL loses at most this much.
    #[arg(long, default_value_t = 1000)]
    flush_ms: u64,
}

fn main() -> Result<()> {
    hint_runtime::init_logging();
    match Cli::parse().command {
        Command::Record(args) => record(args),
        Command::Export { csv, file } => {
            let recording = file::read(&file)?;
            if let Some(why) = &recording.truncated {
                warn!(file = %file.display(), why, "the file ends early (recorder killed?): exporting up to the last complete chunk");
            }
            for (path, rows) in hint_record::csv::export(&recording, &csv)
                .with_context(|| format!("writing CSV files to {}", csv.display()))?
            {
                println!("{}\t{rows} rows", path.display());
            }
            Ok(())
        }
        Command::Info { file, json } => info_command(&file, json),
    }
}

fn record(args: RecordArgs) -> Result<()> {
    let selection = TopicSelection::new(&args.topics)?;
    let select = |name: &str| selection.accepts(name);
    let scene = load_scene(args.scene.as_deref())?;
    let bus = Bus::open(
        &BusConfig::new("hint-record", args.domain.as_deref()).for_blimp(args.blimp.as_deref()),
    )?;
    let clock = WallClock::measure();
    let mut translator = Translator::new(scene.as_ref(), clock, select);
    let start_metadata = metadata::at_start(
        bus.domain().name(),
        bus.blimp().as_str(),
        clock,
        args.scene.as_deref(),
        args.lab_config.as_deref(),
    );
    let mut recorder = McapRecorder::create(
        &args.out,
        translator.channels(),
        &start_metadata,
        Duration::from_millis(args.flush_ms),
    )?;
    let tap = Tap::open(&bus, select)?;
    for frame in translator.layout(clock.now()) {
        recorder.write(&frame)?;
    }
    info!(file = %args.out.display(), domain = bus.domain().name(), topics = tap.topics().len(),
        channels = translator.channels().len(), "recording");

    let started = Instant::now();
    let deadline = args.duration.map(Duration::from_secs_f64);
    // Both callbacks of the tap write to the file: one owner, borrowed in turn.
    let session = RefCell::new(Session {
        translator,
        recorder,
        failure: None,
        written: 0,
        last_drops: Instant::now(),
        reported: BTreeMap::new(),
    });
    let result = tap.run(
        &bus,
        Duration::from_millis(100),
        |obs| session.borrow_mut().message(&obs),
        |tap| {
            let mut s = session.borrow_mut();
            s.tick(tap, clock);
            match (s.failure.is_some(), deadline) {
                (true, _) => ControlFlow::Break(()),
                (false, Some(d)) if started.elapsed() >= d => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        },
    );
    let Session {
        translator,
        mut recorder,
        failure,
        written,
        ..
    } = session.into_inner();
    if let Some(e) = failure {
        return Err(e).context("writing the recording");
    }
    result?;

    let stats = tap.stats();
    for frame in translator.drops(&stats, clock.now()) {
        recorder.write(&frame)?;
    }
    let mut drops = BTreeMap::new();
    for s in &stats {
        drops.insert(
            s.topic.name.to_string(),
            format!(
                "received {} lost {} invalid {}",
                s.received, s.lost, s.invalid
            ),
        );
        if s.lost > 0 || s.invalid > 0 {
            warn!(
                topic = s.topic.name,
                lost = s.lost,
                invalid = s.invalid,
                "messages not recorded"
            );
        }
    }
    let mut end = MetadataMap::new();
    end.insert("hint.drops".into(), drops);
    recorder.finish(&end)?;
    info!(file = %args.out.display(), messages = written,
        received = stats.iter().map(|s| s.received).sum::<u64>(),
        lost = stats.iter().map(|s| s.lost).sum::<u64>(), "recording closed");
    Ok(())
}

fn info_command(path: &std::path::Path, as_json: bool) -> Result<()> {
    let recording = file::read(path)?;
    let mut counts: BTreeMap<&str, (u64, &str)> = BTreeMap::new();
    for m in &recording.messages {
        let e = counts
            .entry(m.topic.as_str())
            .or_insert((0, m.schema_name.as_str()));
        e.0 += 1;
    }
    let first = recording
        .messages
        .iter()
        .map(|m| m.log_time)
        .min()
        .unwrap_or(0);
    let last = recording
        .messages
        .iter()
        .map(|m| m.log_time)
        .max()
        .unwrap_or(0);
    if as_json {
        let value = serde_json::json!({
            "messages": recording.messages.len(),
            "duration_s": (last - first) as f64 / 1e9,
            "topics": counts.iter().map(|(t, (n, s))| (t.to_string(), serde_json::json!({"messages": n, "schema": s}))).collect::<serde_json::Map<_, _>>(),
            "metadata": recording.metadata,
            "truncated": recording.truncated,
        });
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    println!(
        "{}: {} messages over {:.1} s",
        path.display(),
        recording.messages.len(),
        (last - first) as f64 / 1e9
    );
    for (topic, (n, schema)) in &counts {
        println!("  {topic:<28} {n:>8}  {schema}");
    }
    for (name, entries) in &recording.metadata {
        let keys: Vec<&str> = entries.keys().map(|k| k.as_str()).collect();
        println!("  metadata {name}: {}", keys.join(", "));
    }
    if let Some(d) = recording.metadata.get("hint.drops") {
        for (topic, counts) in d {
            println!("  drops {topic}: {counts}");
        }
    }
    if let Some(why) = &recording.truncated {
        println!(
            "  the file ends early (recorder killed?): read up to the last complete chunk ({why})"
        );
    }
    Ok(())
}

/// The recording in progress: what the tap's callbacks share.
struct Session {
    translator: Translator,
    recorder: McapRecorder,
    failure: Option<FileError>,
    written: u64,
    last_drops: Instant,
    /// Lost + invalid per topic at the last drop report, to log news only.
    reported: BTreeMap<&'static str, u64>,
}

impl Session {
    fn message(&mut self, obs: &hint_observe::Observed) {
        if self.failure.is_some() {
            return;
        }
        for frame in self.translator.translate(obs) {
            if let Err(e) = self.recorder.write(&frame) {
                self.failure = Some(e);
                return;
            }
            self.written += 1;
        }
    }

    /// Flushes when due, and writes the drop counts once a second.
    fn tick(&mut self, tap: &Tap, clock: WallClock) {
        let mut result = self.recorder.maybe_flush();
        if result.is_ok() && self.last_drops.elapsed() >= Duration::from_secs(1) {
            self.last_drops = Instant::now();
            let stats = tap.stats();
            for s in &stats {
                let bad = s.lost + s.invalid;
                let before = self.reported.insert(s.topic.name, bad).unwrap_or(0);
                if bad > before {
                    warn!(
                        topic = s.topic.name,
                        lost = s.lost,
                        invalid = s.invalid,
                        "messages not recorded (counted in /foxglove/drops)"
                    );
                }
            }
            for frame in self.translator.drops(&stats, clock.now()) {
                result = result.and(self.recorder.write(&frame));
            }
        }
        if let Err(e) = result {
            self.failure = Some(e);
        }
    }
}
