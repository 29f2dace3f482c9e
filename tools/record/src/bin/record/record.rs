//! `hint-record record`: the tap's messages translated into the MCAP file.

use crate::cli::RecordArgs;
use anyhow::{ensure, Context, Result};
use hint_observe::Tap;
use hint_record::channels::Translator;
use hint_record::clock::WallClock;
use hint_record::file::{FileError, McapRecorder, MetadataMap};
use hint_record::metadata;
use hint_record::selection::{load_scene, TopicSelection};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};
use tracing::{info, warn};

/// Records until SIGINT/SIGTERM, `--duration` or a write error; then the
/// drop counts, and the file closed.
pub fn record(args: RecordArgs) -> Result<()> {
    ensure!(
        args.service.config.is_none(),
        "hint-record reads no --config file (--lab-config DIR stores a lab's)"
    );
    let selection = TopicSelection::new(&args.topics)?;
    let select = |name: &str| selection.accepts(name);
    let scene = load_scene(args.scene.as_deref())?;
    let bus = args.service.open_bus("hint-record")?;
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
