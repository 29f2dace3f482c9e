//! Which messages count as new evidence: every push sample and every hint
//! must move the belief exactly once.

use hint_msgs::{DirectionalHint, PushIncrement};
use std::collections::VecDeque;

/// Hints remembered for duplicate detection (a few minutes of talking).
const REMEMBERED_HINTS: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Apply,
    Drop(&'static str),
}

/// A push as the detector that published it names it: push ids restart
/// when `hint-push` restarts, its publisher id does not repeat.
type PushKey = (u64, u64);

/// Remembers what was applied, to refuse repeats.
#[derive(Debug, Default)]
pub struct EvidenceGate {
    /// The push being received and the index of its next sample.
    push: Option<(PushKey, u32)>,
    /// The push whose last increment was applied.
    finished_push: Option<PushKey>,
    hints: VecDeque<HintKey>,
}

/// A hint as its decoder names it, under the publisher that delivered it:
/// hint ids restart with their decoder (a new publisher id), and one
/// publisher may deliver several decoders' hints (a `hint-bridge` from
/// another host), so neither the id nor the publisher alone names a hint.
type HintKey = (u64, hint_msgs::Label, u64);

impl EvidenceGate {
    /// The push under way will not be finished (see `Live::abandon_stale_push`):
    /// any late increment of it is refused, as after its last one.
    pub fn abandon_push(&mut self) {
        if let Some((key, _)) = self.push.take() {
            self.finished_push = Some(key);
        }
    }

    pub fn increment(&mut self, m: &PushIncrement) -> Verdict {
        let key = (m.header.publisher_id, m.push_id);
        if self.finished_push == Some(key) {
            return Verdict::Drop("its push already ended");
        }
        match self.push {
            Some((k, next)) if k == key && m.first_index < next => {
                return Verdict::Drop("samples already applied");
            }
            Some((k, next)) if k == key && m.first_index > next => {
                tracing::warn!(
                    push = m.push_id,
                    expected = next,
                    got = m.first_index,
                    "push increments missing (a restart or a drop); applying what arrived"
                );
            }
            _ if m.first_index > 0 && self.push.map(|p| p.0) != Some(key) => {
                tracing::info!(
                    push = m.push_id,
                    first = m.first_index,
                    "joining a push already under way"
                );
            }
            _ => {}
        }
        let next = m.first_index + m.count;
        if m.is_last() {
            self.push = None;
            self.finished_push = Some(key);
        } else {
            self.push = Some((key, next));
        }
        Verdict::Apply
    }

    pub fn hint(&mut self, m: &DirectionalHint) -> Verdict {
        let key = (m.header.publisher_id, m.decoder, m.hint_id);
        if self.hints.contains(&key) {
            return Verdict::Drop("hint already applied");
        }
        if self.hints.len() == REMEMBERED_HINTS {
            self.hints.pop_front();
        }
        self.hints.push_back(key);
        Verdict::Apply
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_msgs::{Label, PushSample};

    fn inc(push: u64, first: u32, n: usize, last: bool) -> PushIncrement {
        PushIncrement::new(push, 600, first, &vec![PushSample::default(); n], last).unwrap()
    }

    #[test]
    fn an_abandoned_push_takes_no_more_increments() {
        let mut g = EvidenceGate::default();
        assert_eq!(g.increment(&inc(1, 0, 12, false)), Verdict::Apply);
        g.abandon_push();
        assert!(matches!(
            g.increment(&inc(1, 12, 12, false)),
            Verdict::Drop(_)
        ));
        assert_eq!(g.increment(&inc(2, 0, 12, false)), Verdict::Apply);
    }

    #[test]
    fn each_push_sample_is_applied_once() {
        let mut g = EvidenceGate::default();
        assert_eq!(g.increment(&inc(1, 0, 12, false)), Verdict::Apply);
        assert!(matches!(
            g.increment(&inc(1, 0, 12, false)),
            Verdict::Drop(_)
        ));
        assert_eq!(g.increment(&inc(1, 12, 12, false)), Verdict::Apply);
        // A gap (missed while restarting) is still evidence.
        assert_eq!(g.increment(&inc(1, 48, 12, true)), Verdict::Apply);
        assert!(matches!(
            g.increment(&inc(1, 60, 12, true)),
            Verdict::Drop(_)
        ));
        assert_eq!(g.increment(&inc(2, 0, 12, false)), Verdict::Apply);
    }

    #[test]
    fn a_restarted_detector_reusing_push_ids_is_heard() {
        let mut g = EvidenceGate::default();
        let mut first = inc(1, 0, 12, true);
        first.header.publisher_id = 7;
        assert_eq!(g.increment(&first), Verdict::Apply);
        assert!(matches!(g.increment(&first), Verdict::Drop(_)));
        // hint-push restarted: push ids start at 1 again, under a new publisher id.
        let mut again = inc(1, 0, 12, false);
        again.header.publisher_id = 8;
        assert_eq!(g.increment(&again), Verdict::Apply);
    }

    #[test]
    fn a_repeated_hint_is_dropped() {
        let mut g = EvidenceGate::default();
        let label = Label::new("decoder", "typed").unwrap();
        let mut h = DirectionalHint::new(
            hint_msgs::HintSource::Typed,
            label,
            1,
            [0.0, 1.0],
            [0.0; 2],
            0.0,
            1.0,
        );
        h.header.publisher_id = 9;
        assert_eq!(g.hint(&h), Verdict::Apply);
        assert!(matches!(g.hint(&h), Verdict::Drop(_)));
        h.hint_id = 2;
        assert_eq!(g.hint(&h), Verdict::Apply);
        h.header.publisher_id = 10; // another decoder's hint 2
        assert_eq!(g.hint(&h), Verdict::Apply);
    }

    #[test]
    fn two_decoders_hints_through_one_publisher_are_both_heard() {
        // A hint-bridge republishes every remote decoder's hints under its own publisher id.
        let mut g = EvidenceGate::default();
        let hint = |decoder: &str| {
            let mut h = DirectionalHint::new(
                hint_msgs::HintSource::Voice,
                Label::new("decoder", decoder).unwrap(),
                1,
                [0.0, 1.0],
                [0.0; 2],
                0.0,
                1.0,
            );
            h.header.publisher_id = 77;
            h
        };
        assert_eq!(g.hint(&hint("sim-voice")), Verdict::Apply);
        assert_eq!(g.hint(&hint("typed-on-b")), Verdict::Apply);
        assert!(matches!(g.hint(&hint("typed-on-b")), Verdict::Drop(_)));
    }
}
