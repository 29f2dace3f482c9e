//! The recorder's channels as a Foxglove server's, fed from the tap.

use anyhow::{Context as _, Result};
use foxglove::{ChannelBuilder, Context, PartialMetadata, RawChannel, Schema};
use hint_bus::Bus;
use hint_observe::Tap;
use hint_record::channels::{Frame, Translator};
use hint_record::clock::WallClock;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One raw channel per translator channel, in the translator's order (a
/// frame's `channel` indexes it).
pub fn channels(context: &Arc<Context>, translator: &Translator) -> Result<Vec<Arc<RawChannel>>> {
    translator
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
                .context(context)
                .build_raw()
                .with_context(|| format!("creating the channel {}", c.topic))
        })
        .collect()
}

/// Sends the scene's layout, then every message the tap sees and the drop
/// counts once a second, until `duration` (or SIGINT/SIGTERM).
pub fn serve(
    bus: &Bus,
    tap: &Tap,
    mut translator: Translator,
    channels: &[Arc<RawChannel>],
    clock: WallClock,
    duration: Option<Duration>,
) -> Result<()> {
    let send = |frames: Vec<Frame>| {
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
    tap.run(
        bus,
        Duration::from_millis(100),
        |obs| send(translator.borrow_mut().translate(&obs)),
        |tap| {
            if last_drops.elapsed() >= Duration::from_secs(1) {
                last_drops = Instant::now();
                send(translator.borrow().drops(&tap.stats(), clock.now()));
            }
            match duration {
                Some(d) if started.elapsed() >= d => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        },
    )?;
    Ok(())
}
