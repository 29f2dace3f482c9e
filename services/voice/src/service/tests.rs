//! The hot swap's hand-over in-process on a mock clock: an active and a
//! standby voice publisher on one private domain, the utterances and the
//! hand-over stamped on the time the test sets, not slept.

use super::*;
use hint_service::testing::TestDomain;
use hint_service::{Clock, MockClock};
use std::time::Duration;

const MS: Duration = Duration::from_millis(1);

/// The test's side of the domain, and the clock every publisher reads.
struct Lab {
    hints: TopicSubscriber<DirectionalHint>,
    estops: TopicSubscriber<EStop>,
    clock: MockClock,
    /// Last: the ports above close before the domain is swept.
    bus: TestDomain,
}

/// One voice process: its publisher on a node of its own, gone with it.
struct Voice {
    out: VoicePublisher,
    _bus: Bus,
}

fn lab(name: &str) -> Lab {
    let bus = TestDomain::new("hint-voice", &format!("voice-{name}"));
    Lab {
        hints: bus.test().subscriber(&topics::DIRECTIONAL_HINT).unwrap(),
        estops: bus.test().subscriber(&topics::ESTOP).unwrap(),
        clock: MockClock::default(),
        bus,
    }
}

impl Lab {
    fn voice(&self, label: &str, role: Role) -> Voice {
        let bus = self.bus.another("hint-voice");
        let out = VoicePublisher::open(
            &bus,
            label,
            HintSource::Voice,
            Vocabulary::english(),
            Acceptance {
                min_confidence: 0.5,
                stop_min_confidence: 0.0,
            },
            role,
            self.clock.now_ns(),
        )
        .unwrap();
        Voice { out, _bus: bus }
    }

    fn now(&self) -> u64 {
        self.clock.now_ns()
    }

    /// Speech of `text` that ends now, heard by each of `voices` after
    /// `delay` (the decoding).
    fn hear<const N: usize>(&self, voices: [&mut Voice; N], text: &str, delay: Duration) {
        let end = self.now();
        self.clock.advance(delay);
        for v in voices {
            v.hear(text, end, self.now());
        }
    }

    /// The hints on the topic since the last look: (decoder, direction).
    fn hints(&self) -> Vec<(String, [f64; 2])> {
        let mut got = Vec::new();
        while let Some(h) = self.hints.receive().unwrap() {
            got.push((h.decoder.as_str().unwrap().to_string(), h.direction));
        }
        got
    }
}

impl Voice {
    /// `text` heard, its speech having ended at `end_ns`, handled at `now_ns`.
    fn hear(&mut self, text: &str, end_ns: u64, now_ns: u64) -> Option<Command> {
        let heard = Heard {
            text: text.into(),
            confidence: 0.9,
            rejected: None,
            note: None,
        };
        let pose = Pose::tracked([1.5, -0.5, 1.0], [0.0; 3], 0.25);
        let times = UtteranceTimes {
            speech_end_ns: end_ns,
        };
        self.out
            .heard(Some(heard), times, Some(pose), now_ns)
            .unwrap()
    }

    fn held(&self) -> usize {
        self.out.held.len()
    }
}

const RIGHT: [f64; 2] = [0.0, 1.0];
const LEFT: [f64; 2] = [0.0, -1.0];
const BACK: [f64; 2] = [-1.0, 0.0];
const STRAIGHT: [f64; 2] = [1.0, 0.0];

fn from(label: &str, direction: [f64; 2]) -> (String, [f64; 2]) {
    (label.to_string(), direction)
}

#[test]
fn the_standby_holds_its_hints_until_the_active_hands_over_then_only_it_hints() {
    let lab = lab("handover");
    let mut old = lab.voice("old", Role::Active);
    let mut new = lab.voice("new", Role::Standby);

    // Both hear "go right": only the active one's hint is on the topic.
    lab.hear([&mut old, &mut new], "go right", 300 * MS);
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("old", RIGHT)]);
    assert_eq!(new.held(), 1);

    // Past the standby's 2 s grace: the active one is on the bus, so it
    // still holds ("go left", heard by both).
    lab.clock.advance(3000 * MS);
    new.out.poll(lab.now()).unwrap();
    lab.hear([&mut old, &mut new], "go left", 300 * MS);
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("old", LEFT)]);
    assert_eq!(new.held(), 2);

    // The old one stops listening (SIGTERM) and hands over; "go back",
    // whose speech ended after that moment, only the standby heard.
    lab.clock.advance(100 * MS);
    let stopped = lab.now();
    old.out.hand_over(stopped).unwrap();
    drop(old); // the process exits
    lab.clock.advance(50 * MS);
    lab.hear([&mut new], "go back", 300 * MS);
    assert!(lab.hints().is_empty(), "held until the hand-over is read");

    // Reading the hand-over it publishes only the held hint of speech
    // after the old one stopped: the old one published the others.
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("new", BACK)]);
    assert_eq!(new.held(), 0);
    // Active from now on: its hints go out at once.
    lab.clock.advance(MS);
    lab.hear([&mut new], "straight", Duration::ZERO);
    assert_eq!(lab.hints(), vec![from("new", STRAIGHT)]);
}

#[test]
fn a_hint_whose_speech_ended_at_the_hand_over_stamp_is_the_old_ones() {
    let lab = lab("stamp");
    let mut old = lab.voice("old", Role::Active);
    let mut new = lab.voice("new", Role::Standby);
    lab.clock.advance(500 * MS);
    let stopped = lab.now();
    // Speech that ended exactly as the old one stopped listening, and 1 ns after.
    new.hear("go left", stopped, lab.now());
    new.hear("go right", stopped + 1, lab.now());
    old.out.hand_over(stopped).unwrap();
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("new", RIGHT)]);
}

#[test]
fn a_standby_alone_on_the_bus_waits_out_its_grace_then_hints_what_it_held() {
    let lab = lab("alone");
    let mut new = lab.voice("new", Role::Standby);
    lab.clock.advance(500 * MS);
    lab.hear([&mut new], "go left", Duration::ZERO);
    lab.clock.advance(1499 * MS); // 1.999 s after it opened
    new.out.poll(lab.now()).unwrap();
    assert!(lab.hints().is_empty(), "holding within the 2 s grace");
    lab.clock.advance(MS); // exactly 2 s: not yet past it
    new.out.poll(lab.now()).unwrap();
    assert!(lab.hints().is_empty());
    lab.clock.advance(MS);
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("new", LEFT)]);
    lab.hear([&mut new], "go right", Duration::ZERO);
    assert_eq!(lab.hints(), vec![from("new", RIGHT)]);
}

#[test]
fn an_active_gone_without_a_hand_over_leaves_the_standby_the_hints_after_its_last_transcript() {
    let lab = lab("gone");
    let mut old = lab.voice("old", Role::Active);
    let mut new = lab.voice("new", Role::Standby);
    // "go left" held, then nothing for 31 s: forgotten once the next is held.
    lab.hear([&mut old, &mut new], "go left", Duration::ZERO);
    lab.clock.advance(31_000 * MS);
    // Both hear "go back" (the old one's last transcript); only the
    // standby hears "straight": the old one dies before its end.
    lab.hear([&mut old, &mut new], "go back", Duration::ZERO);
    assert_eq!(new.held(), 1, "a hint held over 30 s is forgotten");
    lab.clock.advance(400 * MS);
    lab.hear([&mut new], "straight", Duration::ZERO);
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("old", LEFT), from("old", BACK)]);
    drop(old); // gone, no hand-over
    new.out.poll(lab.now()).unwrap();
    assert_eq!(lab.hints(), vec![from("new", STRAIGHT)]);
}

#[test]
fn a_standby_honours_stop_at_once() {
    let lab = lab("stop");
    let _old = lab.voice("old", Role::Active);
    let mut new = lab.voice("new", Role::Standby);
    let end = lab.now();
    assert_eq!(new.hear("stop", end, lab.now()), Some(Command::Stop));
    assert!(lab.estops.receive().unwrap().unwrap().is_engaged());
    assert!(lab.hints().is_empty());
}
