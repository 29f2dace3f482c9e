//! What an utterance becomes on the bus: the transcript always, a
//! directional hint (with the pose at the utterance's end) or an e-stop if
//! it is a command; and the hand-over between an old and a new voice
//! process during a hot swap.
//!
//! Hand-over: both processes hear the same microphone, so both would hint
//! every utterance. The new one starts as a *standby*: it decodes and
//! publishes transcripts (and honours "stop", which is idempotent) but
//! holds its hints. The old one, told to stop, keeps listening until it is
//! between utterances, then publishes a hand-over transcript (text
//! [`HANDOVER_TEXT`], `source_stamp_ns` = the moment it stopped listening)
//! and exits. The standby then publishes the held hints whose speech ended
//! after that moment and is active from then on. If the old one dies
//! without a hand-over, the standby takes over from the last transcript it
//! saw from it; a standby alone on the bus (no other transcript publisher
//! after 2 s) is active at once.

use crate::acceptance::Acceptance;
use crate::decoder::Heard;
use crate::vocab::{Command, Vocabulary};
use anyhow::{Context, Result};
use hint_bus::{Bus, TopicPublisher, TopicSubscriber};
use hint_msgs::{topics, BlimpId, DirectionalHint, EStop, HintSource, Label, Pose, Transcript};
use std::collections::VecDeque;
use tracing::{debug, info, warn};

/// The text of the hand-over transcript.
pub const HANDOVER_TEXT: &str = "<handover>";
/// Held hints older than this are forgotten (no active process took them).
const HOLD_NS: u64 = 30_000_000_000;
/// How long a standby waits before it counts the other voice processes.
const ALONE_GRACE_NS: u64 = 2_000_000_000;

/// An utterance's place in time (ns on the clock headers carry).
#[derive(Debug, Clone, Copy)]
pub struct UtteranceTimes {
    pub speech_end_ns: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Active,
    Standby,
}

pub struct VoicePublisher {
    label: Label,
    source: HintSource,
    vocabulary: Vocabulary,
    acceptance: Acceptance,
    role: Role,
    next_id: u64,
    hints: TopicPublisher<DirectionalHint>,
    transcripts: TopicPublisher<Transcript>,
    estops: TopicPublisher<EStop>,
    poses: TopicSubscriber<Pose>,
    others: TopicSubscriber<Transcript>,
    last_pose: Option<Pose>,
    /// The blimp whose pose stamps the cues (hint-attention re-expresses a
    /// cue for another blimp when the person names one).
    blimp: BlimpId,
    held: VecDeque<(u64, DirectionalHint)>,
    last_other_stamp: u64,
    opened_ns: u64,
    pub published_hints: u64,
}

impl VoicePublisher {
    /// Its ports on `bus`, opened at `now_ns` (a standby's grace counts from it).
    pub fn open(
        bus: &Bus,
        label: &str,
        source: HintSource,
        vocabulary: Vocabulary,
        acceptance: Acceptance,
        role: Role,
        now_ns: u64,
    ) -> Result<Self> {
        Ok(Self {
            label: Label::new("decoder id", label).context("the decoder id")?,
            source,
            vocabulary,
            acceptance,
            role,
            next_id: 1,
            hints: bus.publisher(&topics::DIRECTIONAL_HINT)?,
            transcripts: bus.publisher(&topics::TRANSCRIPT)?,
            estops: bus.publisher(&topics::ESTOP)?,
            poses: bus.subscriber(&topics::POSE)?,
            others: bus.subscriber(&topics::TRANSCRIPT)?,
            last_pose: None,
            blimp: bus.blimp().clone(),
            held: VecDeque::new(),
            last_other_stamp: 0,
            opened_ns: now_ns,
            published_hints: 0,
        })
    }

    /// Keep the newest tracked pose; a standby also watches for a hand-over.
    pub fn poll(&mut self, now_ns: u64) -> Result<()> {
        if let Some(p) = self.poses.latest()? {
            if p.is_tracked() {
                self.last_pose = Some(p);
            }
        }
        let events = self.others.take_events()?;
        let me = self.transcripts.publisher_id();
        while let Some(t) = self.others.receive()? {
            if t.header.publisher_id == me {
                continue;
            }
            self.last_other_stamp = self.last_other_stamp.max(t.header.source_stamp_ns);
            if self.role == Role::Standby && t.text.as_str() == Ok(HANDOVER_TEXT) {
                info!(
                    from = t.decoder.as_str().unwrap_or("?"),
                    "hand-over received"
                );
                self.take_over(t.header.source_stamp_ns)?;
            }
        }
        if self.role == Role::Standby && events.publisher_died {
            warn!("a voice process died without a hand-over; taking over from its last transcript");
            self.take_over(self.last_other_stamp)?;
        }
        // A standby with no other voice process on the bus (it was restarted
        // after its swap, or started alone) would hold hints for ever.
        if self.role == Role::Standby
            && now_ns.saturating_sub(self.opened_ns) > ALONE_GRACE_NS
            && self.others.publisher_count() <= 1
        {
            warn!("standby, but no other voice process is on the bus: active");
            self.take_over(self.last_other_stamp)?;
        }
        Ok(())
    }

    fn take_over(&mut self, from_ns: u64) -> Result<()> {
        let held = std::mem::take(&mut self.held);
        let mut sent = 0;
        for (end_ns, hint) in held {
            if end_ns > from_ns {
                self.hints.publish(hint)?;
                self.published_hints += 1;
                sent += 1;
            }
        }
        self.role = Role::Active;
        info!(held_sent = sent, "hint-voice: active (took over)");
        Ok(())
    }

    /// The pose at the utterance's end: taken before decoding starts.
    pub fn pose_now(&mut self, now_ns: u64) -> Result<Option<Pose>> {
        self.poll(now_ns)?;
        Ok(self.last_pose)
    }

    /// Publish what was heard, at `now_ns`; returns the command if it made one.
    pub fn heard(
        &mut self,
        heard: Option<Heard>,
        times: UtteranceTimes,
        pose: Option<Pose>,
        now_ns: u64,
    ) -> Result<Option<Command>> {
        let id = self.next_id;
        self.next_id += 1;
        let Some(heard) = heard else {
            debug!(utterance = id, "nothing heard");
            return Ok(None);
        };
        let verdict = self.acceptance.judge(&self.vocabulary, &heard);
        let mut addressee = None;
        let command = match verdict {
            Ok(u) => {
                addressee = u.addressee;
                Some(u.command)
            }
            Err(why) => {
                info!(utterance = id, text = %heard.text, confidence = heard.confidence, why = %why, "dropped");
                None
            }
        };
        let mut produced = false;
        match command {
            Some(Command::Stop) => {
                let reason = format!(
                    "voice \"{}\" ({})",
                    heard.text,
                    self.label.as_str().unwrap_or("?")
                );
                let reason: String = reason.chars().take(90).collect();
                self.estops.publish(EStop::engage("hint-voice", &reason)?)?;
                warn!(utterance = id, text = %heard.text, "stop: e-stop engaged");
                produced = true;
            }
            Some(c) => match pose {
                None => warn!(
                    utterance = id,
                    command = c.name(),
                    "no tracked pose yet: hint dropped"
                ),
                Some(p) => {
                    let mut hint = DirectionalHint::new(
                        self.source,
                        self.label,
                        id,
                        c.direction().expect("a direction command"),
                        [p.position[0], p.position[1]],
                        p.heading,
                        heard.confidence.clamp(0.0, 1.0),
                    );
                    hint.header.source_stamp_ns = p.header.source_stamp_ns;
                    hint = hint.with_pose_of(&self.blimp);
                    if let Some(id) = addressee.as_deref() {
                        // Checked when the vocabulary was validated.
                        hint = hint.addressed_to(&BlimpId::new(id)?);
                    }
                    produced = true;
                    match self.role {
                        Role::Active => {
                            self.hints.publish(hint)?;
                            self.published_hints += 1;
                            let latency_ms =
                                now_ns.saturating_sub(times.speech_end_ns) as f64 / 1e6;
                            info!(utterance = id, command = c.name(), text = %heard.text,
                                confidence = heard.confidence, latency_ms = format!("{latency_ms:.0}"), "hint published");
                        }
                        Role::Standby => {
                            self.held
                                .retain(|(end, _)| now_ns.saturating_sub(*end) < HOLD_NS);
                            self.held.push_back((times.speech_end_ns, hint));
                            info!(utterance = id, command = c.name(), text = %heard.text,
                                confidence = heard.confidence, "standby: hint held");
                        }
                    }
                }
            },
            None => {}
        }
        let text: String = heard.text.chars().take(80).collect();
        let mut t = Transcript::new(
            id,
            self.label,
            &text,
            heard.confidence.clamp(0.0, 1.0),
            produced,
        )?;
        t.header.source_stamp_ns = times.speech_end_ns;
        self.transcripts.publish(t)?;
        Ok(command)
    }

    /// The old process's last word in a swap: it stopped listening at `now_ns`.
    pub fn hand_over(&mut self, now_ns: u64) -> Result<()> {
        if self.role != Role::Active {
            return Ok(());
        }
        let mut t = Transcript::new(0, self.label, HANDOVER_TEXT, 0.0, false)?;
        t.header.source_stamp_ns = now_ns;
        self.transcripts.publish(t)?;
        info!(hints = self.published_hints, "hand-over sent");
        Ok(())
    }
}

#[cfg(test)]
mod tests;
