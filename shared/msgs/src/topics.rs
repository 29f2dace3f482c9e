//! Every HINT topic, with its message type and its QoS, and why.
//!
//! Scope: what belongs to one blimp (its poses, pushes, routed cues,
//! estimate, setpoints, simulated shoves) is [`Topic::per_blimp`], one
//! service per blimp named `hint/<blimp>/<service>/<stream>`; what belongs
//! to the room (what people say or point, the cue router's attention, the
//! e-stop, which stops every blimp) is lab-wide.
//!
//! Shared reasoning behind the numbers:
//! - Safe overflow is on everywhere ([`TopicQos::SAFE_OVERFLOW`]).
//! - History only on *state* topics, where a late joiner (a restarted radio,
//!   a monitor) needs the current value before the next one comes: the last
//!   estimate, push state, setpoint, e-stop, transcript. Never on *evidence*
//!   topics (push increments, hints): a restarted filter restores its belief
//!   from its checkpoint, and replaying old evidence into it would count it twice.
//! - Buffers hold about a second of the topic's rate (at least 8), so a
//!   subscriber that stalls briefly (a filter step, a log flush) loses nothing,
//!   while one that stalls for long loses only stale samples.
//! - Publisher, subscriber and node slots: what the lab runs, plus spares for
//!   the workstation tools (recorder, latency, live view, monitor), the
//!   bridge, a replay, and an `iox2` tap or two. Slots cost shared
//!   memory (each subscriber slot reserves `subscriber_buffer` samples in every
//!   publisher's data segment), so they are generous but not unbounded.

use crate::{
    Attention, DirectionalHint, EStop, Estimate, Impulse, NamedGoal, Pose, PushIncrement,
    PushState, Question, Setpoint, Spoken, Topic, TopicQos, Transcript,
};

/// Node slots per service: lab services (≈7) + tools (≈6) + bridge + taps, with room to spare.
const NODES: usize = 32;
/// Subscriber slots per service: every service and tool that might listen, plus taps.
const SUBSCRIBERS: usize = 16;
/// A subscriber may hold the sample it is working on while taking the next.
const BORROWED: usize = 2;

/// A topic's QoS from what differs between topics (history, buffer,
/// publisher slots); the slots every topic shares come from the constants above.
const fn qos(history: usize, subscriber_buffer: usize, max_publishers: usize) -> TopicQos {
    TopicQos {
        history,
        subscriber_buffer,
        subscriber_max_borrowed: BORROWED,
        max_publishers,
        max_subscribers: SUBSCRIBERS,
        max_nodes: NODES,
    }
}

/// Poses at f_m (120 Hz in the lab). Buffer 128 ≈ 1 s. No history: the next
/// pose is 8 ms away, and a stale one would look fresh to a late joiner that
/// did not check its stamp. Publishers: the mocap service or the simulator,
/// a replay, a test injector, one spare.
pub const POSE: Topic<Pose> = Topic::per_blimp("hint/mocap/pose", qos(0, 128, 4));

/// Push increments at the filter step rate (10 Hz) during a push. Buffer 16
/// ≈ 1.6 s: every increment is evidence and must reach the filter. No history
/// (evidence; see the module doc).
pub const PUSH_INCREMENT: Topic<PushIncrement> =
    Topic::per_blimp("hint/push/increment", qos(0, 16, 4));

/// Push detector state, on change and at a low steady rate. History 1: a
/// radio restarted mid-push must know at once that it has to yield.
pub const PUSH_STATE: Topic<PushState> = Topic::per_blimp("hint/push/state", qos(1, 16, 4));

/// Directional hints from every cue source (voice decoders, gestures, the
/// simulated participant, typed input), addressed to a blimp or not; "cue"
/// is the logical producer. `hint-attention` reads them and gives each to one
/// blimp on [`ROUTED_HINT`]. Rare, but a burst must not be lost: buffer 16.
/// No history (evidence). Publishers 8: two voice decoders during a hot
/// swap, gesture, participant, typed, replay, two spare.
pub const DIRECTIONAL_HINT: Topic<DirectionalHint> =
    Topic::new("hint/cue/direction", qos(0, 16, 8));

/// The hints `hint-attention` gave to this blimp, with this blimp's pose:
/// what its filter takes as evidence. As for [`DIRECTIONAL_HINT`]: buffer
/// 16, no history. Publishers: the router, a replay, a test, spares.
pub const ROUTED_HINT: Topic<DirectionalHint> = Topic::per_blimp("hint/cue/routed", qos(0, 16, 4));

/// Which blimp an unaddressed cue goes to, and why (named, pushed, the only
/// one). History 1: a monitor that starts shows it at once. (A restarted
/// router starts with nobody: history lives in the publisher that died.)
pub const ATTENTION: Topic<Attention> = Topic::new("hint/cue/attention", qos(1, 16, 4));

/// What the voice decoders heard. History 1 so a monitor that starts shows
/// the last utterance. Publishers 8 as for hints.
pub const TRANSCRIPT: Topic<Transcript> = Topic::new("hint/voice/transcript", qos(1, 16, 8));

/// The filter's estimate after every evidence step (≤ 10 Hz). History 1: the
/// radio, restarted, must steer by the last committed estimate without
/// waiting for new evidence. Publishers: the filter, a replay, spares.
pub const ESTIMATE: Topic<Estimate> = Topic::per_blimp("hint/filter/estimate", qos(1, 16, 4));

/// What the radio commanded, every radio tick (50 Hz). Buffer 64 ≈ 1.3 s.
/// History 1 for the monitor's mode display.
pub const SETPOINT: Topic<Setpoint> = Topic::per_blimp("hint/radio/setpoint", qos(1, 64, 4));

/// Emergency stop, lab-wide (docs/decisions/estop-lab-wide.md). Anyone may publish: 16 slots.
/// History 1 so a radio that (re)starts while an e-stop is engaged sees it,
/// as long as the publisher that sent it is alive (history lives in the
/// publisher).
pub const ESTOP: Topic<EStop> = Topic::new("hint/radio/estop", qos(1, 8, 16));

/// The simulated participant's pushes to `hint-sim` (simulation only). Rare;
/// buffer 8, no history (a replayed shove would push twice).
pub const SIM_IMPULSE: Topic<Impulse> = Topic::per_blimp("hint/sim/impulse", qos(0, 8, 4));

/// A filter's question ("the door or the window?"), lab-wide: one speaker
/// says every blimp's questions, and the message names the blimp. Rare (at
/// most one per blimp every `min_interval_s`); buffer 8. No history: a
/// speaker (re)started later must not ask an old question again.
/// Publishers: a filter per blimp (8 blimps), a replay, spares.
pub const QUESTION: Topic<Question> = Topic::new("hint/filter/question", qos(0, 8, 12));

/// A goal named by a person (an answer, or unprompted), lab-wide, addressed
/// to a blimp or not. Evidence: no history. Publishers as for hints.
pub const NAMED_GOAL: Topic<NamedGoal> = Topic::new("hint/cue/goal", qos(0, 16, 8));

/// What `hint-speak` said. History 1 so a monitor that starts shows the
/// last question.
pub const SPOKEN: Topic<Spoken> = Topic::new("hint/speak/said", qos(1, 8, 4));

/// Every topic's name, for tools that list or record them all.
pub const ALL_NAMES: [&str; 14] = [
    POSE.name,
    PUSH_INCREMENT.name,
    PUSH_STATE.name,
    DIRECTIONAL_HINT.name,
    ROUTED_HINT.name,
    ATTENTION.name,
    TRANSCRIPT.name,
    ESTIMATE.name,
    SETPOINT.name,
    ESTOP.name,
    SIM_IMPULSE.name,
    QUESTION.name,
    NAMED_GOAL.name,
    SPOKEN.name,
];

/// One action per topic, whatever its message type: a tool that records,
/// replays, times or shows every topic implements this once, and
/// [`visit_all`] hands it each typed topic in turn (so no tool keeps its own
/// list, and a new topic reaches every tool).
pub trait TopicVisitor {
    fn visit<T: crate::Message>(&mut self, topic: &'static Topic<T>);
}

/// Calls `visitor.visit` for every topic, in [`ALL_NAMES`] order.
pub fn visit_all<V: TopicVisitor>(visitor: &mut V) {
    visitor.visit(&POSE);
    visitor.visit(&PUSH_INCREMENT);
    visitor.visit(&PUSH_STATE);
    visitor.visit(&DIRECTIONAL_HINT);
    visitor.visit(&ROUTED_HINT);
    visitor.visit(&ATTENTION);
    visitor.visit(&TRANSCRIPT);
    visitor.visit(&ESTIMATE);
    visitor.visit(&SETPOINT);
    visitor.visit(&ESTOP);
    visitor.visit(&SIM_IMPULSE);
    visitor.visit(&QUESTION);
    visitor.visit(&NAMED_GOAL);
    visitor.visit(&SPOKEN);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Message;

    fn check<T: Message>(t: &Topic<T>) {
        let parts: Vec<&str> = t.name.split('/').collect();
        assert_eq!(parts.len(), 3, "{} is not hint/<service>/<stream>", t.name);
        assert_eq!(parts[0], "hint");
        assert!(parts.iter().all(|p| !p.is_empty()));
        // iceoryx2 refuses a service whose buffer cannot hold its history.
        assert!(t.qos.subscriber_buffer >= t.qos.history, "{}", t.name);
        assert!(t.qos.subscriber_buffer >= 8, "{}", t.name);
        // Room for at least one tap beyond the lab's own processes.
        assert!(t.qos.max_subscribers >= 8 && t.qos.max_nodes > t.qos.max_subscribers);
    }

    #[test]
    fn every_topic_is_named_hint_service_stream_with_a_sane_qos() {
        check(&POSE);
        check(&PUSH_INCREMENT);
        check(&PUSH_STATE);
        check(&DIRECTIONAL_HINT);
        check(&ROUTED_HINT);
        check(&ATTENTION);
        check(&TRANSCRIPT);
        check(&ESTIMATE);
        check(&SETPOINT);
        check(&ESTOP);
        check(&SIM_IMPULSE);
        check(&QUESTION);
        check(&NAMED_GOAL);
        check(&SPOKEN);
        let mut names = ALL_NAMES.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ALL_NAMES.len(), "two topics share a name");
    }

    #[test]
    fn visit_all_visits_every_topic_once_in_order() {
        struct Names(Vec<(&'static str, &'static str)>);
        impl TopicVisitor for Names {
            fn visit<T: Message>(&mut self, topic: &'static Topic<T>) {
                self.0.push((topic.name, T::KIND));
            }
        }
        let mut names = Names(Vec::new());
        visit_all(&mut names);
        let visited: Vec<&str> = names.0.iter().map(|(n, _)| *n).collect();
        assert_eq!(visited, ALL_NAMES);
        assert_eq!(names.0[0].1, "Pose");
    }

    #[test]
    fn state_topics_keep_history_and_evidence_topics_do_not() {
        assert_eq!(ESTIMATE.qos.history, 1);
        assert_eq!(ESTOP.qos.history, 1);
        assert_eq!(PUSH_STATE.qos.history, 1);
        assert_eq!(PUSH_INCREMENT.qos.history, 0);
        assert_eq!(DIRECTIONAL_HINT.qos.history, 0);
        assert_eq!(ROUTED_HINT.qos.history, 0);
        assert_eq!(ATTENTION.qos.history, 1);
        assert_eq!(SPOKEN.qos.history, 1);
        assert_eq!(QUESTION.qos.history, 0);
        assert_eq!(NAMED_GOAL.qos.history, 0);
    }

    #[test]
    fn a_blimps_topics_carry_its_id_and_the_rooms_do_not() {
        use crate::{BlimpId, Scope};
        let two = BlimpId::new("two").unwrap();
        assert_eq!(POSE.service_name(&two), "hint/two/mocap/pose");
        assert_eq!(ROUTED_HINT.service_name(&two), "hint/two/cue/routed");
        assert_eq!(DIRECTIONAL_HINT.service_name(&two), "hint/cue/direction");
        assert_eq!(ESTOP.scope, Scope::Lab);
        assert_eq!(ESTIMATE.scope, Scope::Blimp);
        assert_eq!(SETPOINT.scope, Scope::Blimp);
    }
}
