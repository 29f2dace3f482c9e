//! The speaker in-process on a mock clock, with a fake engine that keeps
//! what it was asked to say.

use super::*;
use crate::speaker::{SpeakError, Utterance};
use hint_msgs::{BlimpId, Candidate};
use hint_service::testing::TestDomain;
use hint_service::{Clock, Harness, MockClock};
use std::sync::{Arc, Mutex};

/// Says nothing aloud; keeps the texts. `fails`: every `say` errs.
#[derive(Clone, Default)]
struct Fake {
    said: Arc<Mutex<Vec<String>>>,
    fails: bool,
}

impl Speaker for Fake {
    fn say(&mut self, _id: u64, text: &str) -> Result<Utterance, SpeakError> {
        if self.fails {
            return Err(SpeakError::Spawn {
                program: "fake".into(),
                source: std::io::Error::other("no engine"),
            });
        }
        self.said.lock().unwrap().push(text.to_string());
        Ok(Utterance {
            engine: "espeak-ng",
            audible: true,
            wav: None,
        })
    }
}

struct World {
    questions: TopicPublisher<Question>,
    said: TopicSubscriber<Spoken>,
    _bus: TestDomain,
}

fn speak(name: &str, fake: Fake) -> (Harness<Speak>, World) {
    let bus = TestDomain::new("hint-speak", &format!("speak-{name}"));
    let clock = MockClock::default();
    let (service, ports) = Speak::open(bus.service(), Box::new(fake), clock.now_ns()).unwrap();
    let t = bus.test();
    let world = World {
        questions: t.publisher(&topics::QUESTION).unwrap(),
        said: t.subscriber(&topics::SPOKEN).unwrap(),
        _bus: bus,
    };
    (Harness::new(service, ports, clock), world)
}

fn question(id: u64, blimp: &str) -> Question {
    let c = |index, name, posterior| Candidate {
        index,
        name,
        posterior,
    };
    Question::new(
        id,
        3,
        &BlimpId::new(blimp).unwrap(),
        c(1, "door", 0.45),
        c(4, "window", 0.4),
    )
    .unwrap()
}

fn said(w: &World) -> Vec<Spoken> {
    std::iter::from_fn(|| w.said.receive().unwrap()).collect()
}

#[test]
fn a_question_is_said_once_and_what_was_said_goes_out() {
    let fake = Fake::default();
    let (mut h, w) = speak("once", fake.clone());
    let q = question(1, "one");
    w.questions.publish_stamped(q, h.clock.now_ns()).unwrap();
    h.step(Duration::from_millis(10)).unwrap();
    assert_eq!(
        *fake.said.lock().unwrap(),
        ["Do you mean the door or the window?"]
    );
    let out = said(&w);
    assert_eq!(out.len(), 1);
    assert_eq!(
        out[0].text.as_str().unwrap(),
        "Do you mean the door or the window?"
    );
    assert_eq!((out[0].question_id, out[0].audible), (1, 1));
    // The same question again (one publisher, one id) is not said twice;
    // another blimp's question with the same id is.
    w.questions.publish_stamped(q, h.clock.now_ns()).unwrap();
    h.step(Duration::from_millis(10)).unwrap();
    assert_eq!(fake.said.lock().unwrap().len(), 1);
    w.questions
        .publish_stamped(question(2, "two"), h.clock.now_ns())
        .unwrap();
    h.step(Duration::from_millis(10)).unwrap();
    assert_eq!(
        fake.said.lock().unwrap().last().unwrap(),
        "two: do you mean the door or the window?"
    );
}

#[test]
fn without_an_engine_the_question_is_still_published_as_only_logged() {
    let fake = Fake {
        fails: true,
        ..Fake::default()
    };
    let (mut h, w) = speak("no-engine", fake);
    w.questions
        .publish_stamped(question(7, "one"), h.clock.now_ns())
        .unwrap();
    h.step(Duration::from_millis(10)).unwrap();
    let out = said(&w);
    assert_eq!(out.len(), 1);
    assert_eq!(out[0].audible, 0);
    assert_eq!(out[0].engine.as_str().unwrap(), "log");
    // The service lives on: the next tick and question are handled.
    h.step(REAP_PERIOD).unwrap();
}
