//! The listener in-process on a mock clock: when an utterance's speech
//! ended, and how long a stopping process waits for the one in flight.

use super::*;
use crate::decoder::testing::GoRight;
use crate::service::Role;
use hint_bus::{TopicPublisher, TopicSubscriber};
use hint_msgs::{topics, DirectionalHint, HintSource, Pose, Transcript};
use hint_service::testing::TestDomain;
use hint_service::MockClock;

const CHUNK_NS: u64 = 20_000_000; // audio::CHUNK at 16 kHz

struct Lab {
    hints: TopicSubscriber<DirectionalHint>,
    transcripts: TopicSubscriber<Transcript>,
    poses: TopicPublisher<Pose>,
    clock: MockClock,
    /// Last: the ports above close before the domain is swept.
    _bus: TestDomain,
}

fn listener(name: &str, decoder: Box<dyn Decoder>, source: HintSource) -> (Lab, Listener) {
    let bus = TestDomain::new("hint-voice", &format!("voice-l{name}"));
    let clock = MockClock::default();
    let cfg = VoiceConfig::typed();
    let out = VoicePublisher::open(
        bus.service(),
        "test-en",
        source,
        cfg.vocabulary.clone(),
        cfg.acceptance(),
        Role::Active,
        clock.now_ns(),
    )
    .unwrap();
    let t = bus.test();
    let lab = Lab {
        hints: t.subscriber(&topics::DIRECTIONAL_HINT).unwrap(),
        transcripts: t.subscriber(&topics::TRANSCRIPT).unwrap(),
        poses: t.publisher(&topics::POSE).unwrap(),
        clock: clock.clone(),
        _bus: bus,
    };
    lab.poses
        .publish(Pose::tracked([1.5, -0.5, 1.0], [0.0; 3], 0.25))
        .unwrap();
    (lab, Listener::new(decoder, &cfg, out, Box::new(clock)))
}

fn chunk(amplitude: f64) -> Vec<i16> {
    (0..audio::CHUNK)
        .map(|i| ((i as f64 * 0.3).sin() * amplitude) as i16)
        .collect()
}

impl Lab {
    /// A 20 ms chunk arriving now, 20 ms after the last.
    fn feed(&self, l: &mut Listener, amplitude: f64) {
        self.clock.advance(Duration::from_nanos(CHUNK_NS));
        assert!(l
            .on_event(Event::Chunk(chunk(amplitude)), self.clock.now_ns())
            .unwrap());
    }
}

#[test]
fn an_utterance_is_stamped_when_its_speech_ended_not_when_the_quiet_after_it_closed_it() {
    let (lab, mut l) = listener("stamp", Box::new(GoRight), HintSource::Voice);
    for _ in 0..25 {
        lab.feed(&mut l, 20.0); // room tone
    }
    for _ in 0..20 {
        lab.feed(&mut l, 8000.0); // 400 ms of speech
    }
    let speech_end = lab.clock.now_ns();
    for _ in 0..14 {
        lab.feed(&mut l, 20.0);
    }
    assert!(
        lab.transcripts.receive().unwrap().is_none(),
        "in the hangover"
    );
    lab.feed(&mut l, 20.0); // 300 ms of quiet: the end-pointer closes it
    let t = lab.transcripts.receive().unwrap().expect("a transcript");
    assert_eq!(t.header.source_stamp_ns, speech_end);
    let h = lab.hints.receive().unwrap().expect("a hint");
    assert_eq!((h.direction, h.position), ([0.0, 1.0], [1.5, -0.5]));
    assert_eq!(h.source(), Ok(HintSource::Voice));
}

#[test]
fn a_stopping_listener_waits_for_the_utterance_in_flight_at_most_its_longest_and_a_second() {
    let (lab, mut l) = listener("stop", Box::new(GoRight), HintSource::Voice);
    assert!(
        l.may_stop(lab.clock.now_ns()),
        "between utterances: at once"
    );
    for _ in 0..10 {
        lab.feed(&mut l, 8000.0);
    }
    let stop = lab.clock.now_ns();
    assert!(!l.may_stop(stop), "mid-utterance");
    // The input stalls mid-word: 5 s (max_utterance_ms) + 1 s, no more.
    lab.clock.advance(Duration::from_millis(6000));
    assert!(!l.may_stop(stop));
    lab.clock.advance(Duration::from_nanos(1));
    assert!(l.may_stop(stop));
    // Or the utterance ends: at once.
    let (lab, mut l) = listener("stop2", Box::new(GoRight), HintSource::Voice);
    for _ in 0..10 {
        lab.feed(&mut l, 8000.0);
    }
    let stop = lab.clock.now_ns();
    for _ in 0..15 {
        lab.feed(&mut l, 0.0);
    }
    assert!(l.may_stop(stop));
    assert!(lab.hints.receive().unwrap().is_some());
}

#[test]
fn a_typed_line_is_a_typed_hint_stamped_on_arrival_and_the_end_ends_the_input() {
    let (lab, mut l) = listener(
        "typed",
        Box::new(crate::decoder::typed::TypedDecoder),
        HintSource::Typed,
    );
    let at = lab.clock.now_ns();
    lab.clock.advance(Duration::from_millis(5));
    assert!(l.on_event(Event::Line("go left".into()), at).unwrap());
    let h = lab.hints.receive().unwrap().expect("a hint");
    assert_eq!(
        (h.direction, h.source()),
        ([0.0, -1.0], Ok(HintSource::Typed))
    );
    let t = lab.transcripts.receive().unwrap().unwrap();
    assert_eq!(t.header.source_stamp_ns, at);
    assert!(!l.on_event(Event::End, lab.clock.now_ns()).unwrap());
}
