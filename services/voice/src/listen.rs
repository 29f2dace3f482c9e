//! The live loop: the input's events through the end-pointer and the
//! decoder to the bus. Its input is a thread's channel, not the bus, so it
//! keeps its own loop (polling the channel every 20 ms) rather than
//! `hint_service::serve`; and on SIGTERM it does not stop at once: it
//! finishes the utterance in flight, then hands over (a hot swap's old
//! process). The time comes from the clock it is given, so the tests run
//! it on a mock clock.

use crate::audio;
use crate::config::VoiceConfig;
use crate::decoder::{Decoder, Utterance};
use crate::endpoint::{Endpointer, Segment};
use crate::input::{Choice, Event, Stream};
use crate::service::{Role, UtteranceTimes, VoicePublisher};
use anyhow::Result;
use hint_bus::Bus;
use hint_service::{Clock, SystemClock};
use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;
use tracing::info;

/// How long the loop waits on the input before it looks at the bus.
const POLL: Duration = Duration::from_millis(20);
/// An utterance may run this long past `max_utterance_ms` before a
/// stopping process gives up waiting for its end.
const STOP_SLACK_NS: u64 = 1_000_000_000;

/// The decoder, the end-pointer and the publisher, on one clock.
pub struct Listener {
    decoder: Box<dyn Decoder>,
    endpointer: Endpointer,
    pub out: VoicePublisher,
    clock: Box<dyn Clock>,
    /// Samples fed to the end-pointer so far.
    fed: u64,
    /// The open utterance decoded while the end-pointer's hangover runs
    /// (its early cut), kept until the utterance closes as that cut.
    guess: Option<(Segment, Option<crate::decoder::Heard>)>,
    max_utterance_ns: u64,
}

impl Listener {
    pub fn new(
        decoder: Box<dyn Decoder>,
        cfg: &VoiceConfig,
        out: VoicePublisher,
        clock: Box<dyn Clock>,
    ) -> Self {
        Self {
            decoder,
            endpointer: Endpointer::new(cfg.endpoint.clone()),
            out,
            clock,
            fed: 0,
            guess: None,
            max_utterance_ns: cfg.endpoint.max_utterance_ms as u64 * 1_000_000 + STOP_SLACK_NS,
        }
    }

    pub fn now_ns(&self) -> u64 {
        self.clock.now_ns()
    }

    /// One event of the input, which arrived at `at_ns`. False once the
    /// input has ended.
    pub fn on_event(&mut self, event: Event, at_ns: u64) -> Result<bool> {
        match event {
            Event::Chunk(c) => {
                self.fed += c.len() as u64;
                for seg in self.endpointer.push(&c) {
                    self.on_segment(seg, at_ns)?;
                }
                // Decoded now, the hint is out as soon as the hangover ends.
                if let Some(early) = self.endpointer.take_early() {
                    let heard = self
                        .decoder
                        .decode(&Utterance::Audio(early.samples.clone()))?;
                    self.guess = Some((early, heard));
                }
            }
            Event::Line(line) => {
                let pose = self.out.pose_now(self.now_ns())?;
                let heard = self.decoder.decode(&Utterance::Text(line))?;
                let times = UtteranceTimes {
                    speech_end_ns: at_ns,
                };
                self.out.heard(heard, times, pose, self.now_ns())?;
            }
            Event::End => {
                if let Some(seg) = self.endpointer.finish() {
                    self.on_segment(seg, self.now_ns())?;
                }
                info!("input ended");
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// An utterance the end-pointer closed while handling the chunk that
    /// arrived at `arrival_ns`, `fed` samples into the stream: its speech
    /// ended that many samples before.
    fn on_segment(&mut self, seg: Segment, arrival_ns: u64) -> Result<()> {
        let back_ns =
            self.fed.saturating_sub(seg.speech_end) * 1_000_000_000 / audio::DECODER_RATE as u64;
        let times = UtteranceTimes {
            speech_end_ns: arrival_ns.saturating_sub(back_ns),
        };
        let pose = self.out.pose_now(self.now_ns())?;
        let heard = match self.guess.take() {
            Some((early, heard))
                if early.speech_end == seg.speech_end && early.samples == seg.samples =>
            {
                heard
            }
            _ => self.decoder.decode(&Utterance::Audio(seg.samples))?,
        };
        self.out.heard(heard, times, pose, self.now_ns())?;
        // The next utterance's set-up, now that this hint is out.
        self.decoder.prepare()?;
        Ok(())
    }

    /// Asked to stop at `stop_ns`: it may end now if it is between
    /// utterances, or if the one in flight has outrun the longest an
    /// utterance can be (the input stalled mid-word).
    pub fn may_stop(&self, stop_ns: u64) -> bool {
        !self.endpointer.in_speech()
            || self.now_ns().saturating_sub(stop_ns) > self.max_utterance_ns
    }
}

/// The live service on `bus`: the publisher, the input's thread, the loop.
pub fn serve(
    bus: &Bus,
    cfg: &VoiceConfig,
    decoder: Box<dyn Decoder>,
    choice: &Choice,
    role: Role,
    linger: Duration,
) -> Result<()> {
    let label = cfg.decoder_id();
    let out = VoicePublisher::open(
        bus,
        &label,
        choice.hint_source(),
        cfg.vocabulary.clone(),
        cfg.acceptance(),
        role,
        SystemClock.now_ns(),
    )?;
    let input = crate::input::spawn(choice)?;
    info!(domain = bus.domain().name(), decoder = %label, input = %input.what, ?role, "hint-voice: listening");
    let listener = Listener::new(decoder, cfg, out, Box::new(SystemClock));
    run(bus, listener, input, linger)
}

/// Listen until the input ends or SIGTERM (the utterance in flight
/// finished first), hand over, and linger so subscribers take the last
/// messages.
pub fn run(bus: &Bus, mut l: Listener, input: Stream, linger: Duration) -> Result<()> {
    let mut stop_ns = None;
    loop {
        if stop_ns.is_none() && bus.stop_requested() {
            info!(
                in_speech = l.endpointer.in_speech(),
                "stop requested: finishing the utterance in flight"
            );
            stop_ns = Some(l.now_ns());
        }
        if stop_ns.is_some_and(|t| l.may_stop(t)) {
            break;
        }
        let going_on = match input.events.recv_timeout(POLL) {
            Ok((event, at_ns)) => l.on_event(event, at_ns)?,
            Err(RecvTimeoutError::Disconnected) => l.on_event(Event::End, 0)?,
            Err(RecvTimeoutError::Timeout) => true,
        };
        if !going_on {
            break;
        }
        let now = l.now_ns();
        l.out.poll(now)?;
        bus.maintain();
    }
    let now = l.now_ns();
    l.out.hand_over(now)?;
    std::thread::sleep(linger);
    info!(hints = l.out.published_hints, "hint-voice: stopped");
    Ok(())
}

#[cfg(test)]
mod tests;
