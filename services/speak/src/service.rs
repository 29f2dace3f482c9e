//! The speaker as a service: every blimp's question in, said once, and what
//! was said out on `hint/speak/said` (also when only logged).

use crate::speaker::{Speaker, SpeechConfig};
use hint_bus::{Bus, TopicPublisher, TopicSubscriber, Wakes};
use hint_msgs::{topics, Label, Message, Question, Spoken};
use hint_service::{Service, ServiceConfig};
use serde::Deserialize;
use std::collections::VecDeque;
use std::time::Duration;
use tracing::{info, warn};

/// How often finished utterances are collected without a new question.
pub const REAP_PERIOD: Duration = Duration::from_millis(500);

/// Questions remembered to say each once (a bridge or a replay may bring
/// one twice).
const REMEMBERED: usize = 64;

/// `--config`: the `[speech]` table.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeakConfig {
    #[serde(default)]
    pub speech: SpeechConfig,
}

impl ServiceConfig for SpeakConfig {
    fn validate(&self) -> anyhow::Result<()> {
        self.speech.validate()
    }
}

pub struct SpeakPorts {
    questions: TopicSubscriber<Question>,
}

impl hint_service::Ports for SpeakPorts {
    fn wakers(&self) -> Vec<&dyn Wakes> {
        vec![&self.questions]
    }
}

pub struct Speak {
    speaker: Box<dyn Speaker>,
    said: TopicPublisher<Spoken>,
    /// (publisher id, question id) of the questions said lately.
    seen: VecDeque<(u64, u64)>,
    utterances: u64,
    last_reap_ns: u64,
}

impl Speak {
    pub fn open(
        bus: &Bus,
        speaker: Box<dyn Speaker>,
        now_ns: u64,
    ) -> anyhow::Result<(Self, SpeakPorts)> {
        let ports = SpeakPorts {
            questions: bus.subscriber(&topics::QUESTION)?,
        };
        let speak = Self {
            speaker,
            said: bus.publisher(&topics::SPOKEN)?,
            seen: VecDeque::with_capacity(REMEMBERED),
            utterances: 0,
            last_reap_ns: now_ns,
        };
        info!(
            domain = bus.domain().name(),
            "hint-speak: waiting for questions"
        );
        Ok((speak, ports))
    }

    fn on_question(&mut self, q: &Question) -> anyhow::Result<()> {
        if let Err(e) = q.validate() {
            warn!(error = %e, "question dropped");
            return Ok(());
        }
        let key = (q.header.publisher_id, q.question_id);
        if self.seen.contains(&key) {
            return Ok(());
        }
        if self.seen.len() == REMEMBERED {
            self.seen.pop_front();
        }
        self.seen.push_back(key);
        let text = q.text();
        self.utterances += 1;
        let (engine, audible) = match self.speaker.say(self.utterances, &text) {
            Ok(u) => {
                info!(blimp = q.blimp.as_str().unwrap_or("?"), question = q.question_id,
                    text, engine = u.engine, wav = ?u.wav, "said");
                (u.engine, u.audible)
            }
            Err(e) => {
                // The words still go out on the bus and in the log.
                warn!(blimp = q.blimp.as_str().unwrap_or("?"), question = q.question_id,
                    text, error = %e, "could not say it: only logged");
                ("log", false)
            }
        };
        let engine = Label::new("speech engine", engine)?;
        let msg = Spoken::new(q.question_id, engine, &text, audible)?;
        if let Err(e) = self.said.publish(msg) {
            warn!(error = %e, "could not publish what was said");
        }
        Ok(())
    }
}

impl Service for Speak {
    type Ports = SpeakPorts;

    fn deadline_ns(&self) -> u64 {
        self.last_reap_ns + REAP_PERIOD.as_nanos() as u64
    }

    fn on_wake(&mut self, ports: &SpeakPorts, _now_ns: u64) -> anyhow::Result<()> {
        while let Some(q) = ports.questions.receive()? {
            self.on_question(&q)?;
        }
        Ok(())
    }

    fn on_tick(&mut self, _ports: &SpeakPorts, now_ns: u64) -> anyhow::Result<()> {
        self.speaker.reap();
        self.last_reap_ns = now_ns;
        Ok(())
    }

    /// The question under way is said to its end.
    fn on_stop(&mut self, _ports: &SpeakPorts) -> anyhow::Result<()> {
        self.speaker.finish();
        Ok(())
    }
}

#[cfg(test)]
mod tests;
