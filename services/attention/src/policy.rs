//! Who gets a cue: named, else last interacted with.

use crate::saved::Held;
use hint_msgs::{Attention, AttentionReason, BlimpId, DirectionalHint, PushPhase, PushState};
use hint_runtime::Roster;
use std::collections::HashMap;
use thiserror::Error;

/// Why a cue went to no blimp.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Unrouted {
    #[error("the cue names blimp {0}, which this lab's roster does not list")]
    UnknownBlimp(String),
    #[error("the cue names no blimp and nobody has interacted with any blimp yet: name one")]
    NobodyAddressed,
    #[error("no tracked pose of blimp {0} yet to express the cue in its frame")]
    NoPose(BlimpId),
}

/// The router's state: the roster and who holds the attention.
#[derive(Debug, Clone)]
pub struct Policy {
    roster: Roster,
    held: Option<(BlimpId, AttentionReason, u64)>,
    /// The push id last seen in each blimp's push state (a new id in phase
    /// `InPush` is a new push).
    last_push: HashMap<BlimpId, u64>,
    routed: u64,
    dropped: u64,
}

impl Policy {
    pub fn new(roster: Roster) -> Self {
        let held = match roster.blimps.as_slice() {
            [only] => Some((only.id.clone(), AttentionReason::Only, 0)),
            _ => None,
        };
        Self {
            roster,
            held,
            last_push: HashMap::new(),
            routed: 0,
            dropped: 0,
        }
    }

    pub fn roster(&self) -> &Roster {
        &self.roster
    }

    /// The blimp holding the attention now.
    pub fn holder(&self) -> Option<&BlimpId> {
        self.held.as_ref().map(|(b, _, _)| b)
    }

    /// Who holds the attention, why and since when (what a restart needs).
    pub fn held(&self) -> Option<Held> {
        self.held.as_ref().map(|(blimp, reason, since_ns)| Held {
            blimp: blimp.clone(),
            reason: *reason,
            since_ns: *since_ns,
        })
    }

    /// Carry on from a saved attention (a restarted router). Refused, with
    /// the attention left as it is, for a blimp the roster does not list, or
    /// in a lab of one blimp (which always holds it).
    pub fn restore(&mut self, saved: &Held) -> Result<(), Unrouted> {
        if self.roster.get(&saved.blimp).is_none() {
            return Err(Unrouted::UnknownBlimp(saved.blimp.to_string()));
        }
        if self.roster.blimps.len() > 1 {
            self.held = Some((saved.blimp.clone(), saved.reason, saved.since_ns));
        }
        Ok(())
    }

    /// Feed one push state of `blimp`; true if the attention moved.
    pub fn on_push_state(&mut self, blimp: &BlimpId, state: &PushState, now_ns: u64) -> bool {
        let is_new = self.last_push.insert(blimp.clone(), state.push_id) != Some(state.push_id);
        if state.phase() == Ok(PushPhase::InPush) && is_new {
            return self.hold(blimp, AttentionReason::Pushed, now_ns);
        }
        false
    }

    /// The blimp `hint` is for (and the attention moves to a named one).
    pub fn route(&mut self, hint: &DirectionalHint, now_ns: u64) -> Result<BlimpId, Unrouted> {
        let outcome = self.decide(hint, now_ns);
        match &outcome {
            Ok(_) => self.routed += 1,
            Err(_) => self.dropped += 1,
        }
        outcome
    }

    fn decide(&mut self, hint: &DirectionalHint, now_ns: u64) -> Result<BlimpId, Unrouted> {
        if !hint.addressee.is_empty() {
            let named = hint.addressee.as_str().unwrap_or("?").to_string();
            let Some(b) = hint.addressee().filter(|b| self.roster.get(b).is_some()) else {
                return Err(Unrouted::UnknownBlimp(named));
            };
            if self.roster.blimps.len() > 1 {
                self.hold(&b, AttentionReason::Named, now_ns);
            }
            return Ok(b);
        }
        self.holder().cloned().ok_or(Unrouted::NobodyAddressed)
    }

    /// A cue that was routed but then could not be delivered counts as dropped.
    pub fn undelivered(&mut self) {
        self.routed = self.routed.saturating_sub(1);
        self.dropped += 1;
    }

    fn hold(&mut self, blimp: &BlimpId, reason: AttentionReason, now_ns: u64) -> bool {
        let moved = self.holder() != Some(blimp);
        self.held = Some((blimp.clone(), reason, now_ns));
        moved
    }

    /// The state as a message for `hint/cue/attention`.
    pub fn snapshot(&self) -> Attention {
        let mut a = match &self.held {
            Some((b, reason, since)) => Attention::new(Some(b), *reason, *since),
            None => Attention::new(None, AttentionReason::Nobody, 0),
        };
        a.routed = self.routed;
        a.dropped = self.dropped;
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{id, left};
    use hint_msgs::Message;

    fn roster3() -> Roster {
        Roster::parse(
            "[[blimp]]\nid = \"one\"\n[[blimp]]\nid = \"two\"\nnames = [\"two\", \"blue\"]\n[[blimp]]\nid = \"three\"",
        )
        .unwrap()
    }

    fn hint(to: Option<&str>) -> DirectionalHint {
        left(1, to)
    }

    fn pushing(push_id: u64) -> PushState {
        PushState::new(PushPhase::InPush, push_id, 30, 3)
    }

    #[test]
    fn a_named_cue_goes_to_the_named_blimp_and_takes_the_attention() {
        let mut p = Policy::new(roster3());
        assert_eq!(p.route(&hint(Some("two")), 1), Ok(id("two")));
        assert_eq!(p.route(&hint(None), 2), Ok(id("two")));
        assert_eq!(p.snapshot().reason(), Ok(AttentionReason::Named));
        assert_eq!(p.route(&hint(Some("three")), 3), Ok(id("three")));
        assert_eq!(p.route(&hint(None), 4), Ok(id("three")));
    }

    #[test]
    fn a_push_takes_the_attention_once_per_push() {
        let mut p = Policy::new(roster3());
        assert!(p.on_push_state(&id("one"), &pushing(1), 5));
        assert_eq!(p.route(&hint(None), 6), Ok(id("one")));
        assert_eq!(p.route(&hint(Some("two")), 7), Ok(id("two")));
        // The same push of one, still in progress, does not take it back.
        assert!(!p.on_push_state(&id("one"), &pushing(1), 8));
        assert_eq!(p.route(&hint(None), 9), Ok(id("two")));
        // A new push of one does.
        assert!(p.on_push_state(&id("one"), &pushing(2), 10));
        assert_eq!(p.holder(), Some(&id("one")));
        assert_eq!(p.snapshot().reason(), Ok(AttentionReason::Pushed));
        // Idle and cooldown states never move it.
        let idle = PushState::new(PushPhase::Idle, 3, 0, 0);
        assert!(!p.on_push_state(&id("three"), &idle, 11));
        assert_eq!(p.holder(), Some(&id("one")));
    }

    #[test]
    fn before_any_interaction_an_unaddressed_cue_is_dropped_among_several() {
        let mut p = Policy::new(roster3());
        assert_eq!(p.route(&hint(None), 1), Err(Unrouted::NobodyAddressed));
        assert_eq!(p.snapshot().reason(), Ok(AttentionReason::Nobody));
        assert!(p.snapshot().is_valid());
        assert_eq!(p.snapshot().dropped, 1);
    }

    #[test]
    fn in_a_lab_of_one_every_cue_is_for_it() {
        let mut p = Policy::new(Roster::default());
        assert_eq!(p.route(&hint(None), 1), Ok(id("one")));
        assert_eq!(p.route(&hint(Some("one")), 2), Ok(id("one")));
        assert_eq!(p.snapshot().reason(), Ok(AttentionReason::Only));
    }

    #[test]
    fn an_unknown_name_is_dropped_and_the_attention_stays() {
        let mut p = Policy::new(roster3());
        p.route(&hint(Some("one")), 1).unwrap();
        assert_eq!(
            p.route(&hint(Some("four")), 2),
            Err(Unrouted::UnknownBlimp("four".into()))
        );
        assert_eq!(p.holder(), Some(&id("one")));
        let s = p.snapshot();
        assert_eq!((s.routed, s.dropped), (1, 1));
    }

    #[test]
    fn a_restored_attention_takes_unaddressed_cues_and_an_unknown_one_is_refused() {
        let mut p = Policy::new(roster3());
        p.on_push_state(&id("two"), &pushing(4), 7);
        let saved = p.held().unwrap();
        assert_eq!((saved.reason, saved.since_ns), (AttentionReason::Pushed, 7));
        let mut restarted = Policy::new(roster3());
        restarted.restore(&saved).unwrap();
        assert_eq!(restarted.route(&hint(None), 8), Ok(id("two")));
        let mut other = Policy::new(roster3());
        let stranger = Held {
            blimp: id("four"),
            ..saved
        };
        assert_eq!(
            other.restore(&stranger),
            Err(Unrouted::UnknownBlimp("four".into()))
        );
        assert_eq!(other.holder(), None);
    }
}
