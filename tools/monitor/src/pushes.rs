//! What happened to each push, read off `hint/push/state` as it changes:
//! pushes that started and ended, and shoves the detector saw in the
//! velocity that stayed below its threshold (so a lab can tune it).

use hint_msgs::{PushPhase, PushState};
use std::collections::VecDeque;

/// Events kept for the screen.
const EVENTS_SHOWN: usize = 4;

#[derive(Debug, Clone, PartialEq)]
pub struct PushEvent {
    pub received_ns: u64,
    pub text: String,
}

#[derive(Debug, Default)]
pub struct PushLog {
    last: Option<PushState>,
    /// Newest first.
    pub events: VecDeque<PushEvent>,
}

impl PushLog {
    pub fn observe(&mut self, s: &PushState, received_ns: u64) {
        let phase = s.phase().ok();
        let (was_phase, was_id, was_weak) = match &self.last {
            Some(l) => (l.phase().ok(), l.push_id, l.weak_shoves),
            // A monitor that joins late learns the counts without announcing them.
            None => (phase, s.push_id, s.weak_shoves),
        };
        if phase == Some(PushPhase::InPush) && (was_phase != phase || was_id != s.push_id) {
            self.add(received_ns, format!("push {} started", s.push_id));
        }
        if was_phase == Some(PushPhase::InPush) && phase != Some(PushPhase::InPush) {
            // The detector keeps the push's final count until the next one.
            let n = s.samples_seen;
            self.add(received_ns, format!("push {was_id} ended ({n} samples)"));
        }
        if s.weak_shoves > was_weak {
            self.add(
                received_ns,
                format!(
                    "shove of {:.2} m/s, under {:.2}: no push",
                    s.weak_peak_m_s, s.threshold_m_s
                ),
            );
        }
        self.last = Some(*s);
    }

    /// Weak shoves counted by the detector (since it started).
    pub fn weak_shoves(&self) -> u32 {
        self.last.map_or(0, |l| l.weak_shoves)
    }

    fn add(&mut self, received_ns: u64, text: String) {
        if self.events.len() >= EVENTS_SHOWN {
            self.events.pop_back();
        }
        self.events.push_front(PushEvent { received_ns, text });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(phase: PushPhase, id: u64, seen: u32, weak: u32, peak: f32) -> PushState {
        PushState::new(phase, id, 600, seen).with_weak_shoves(weak, peak, 0.12)
    }

    #[test]
    fn a_push_that_starts_and_ends_and_a_weak_shove_each_get_one_line() {
        let mut log = PushLog::default();
        log.observe(&state(PushPhase::Idle, 0, 0, 0, 0.0), 1);
        log.observe(&state(PushPhase::Idle, 0, 0, 0, 0.0), 2);
        log.observe(&state(PushPhase::Idle, 0, 0, 1, 0.07), 3);
        log.observe(&state(PushPhase::InPush, 1, 12, 1, 0.07), 4);
        log.observe(&state(PushPhase::InPush, 1, 600, 1, 0.07), 5);
        log.observe(&state(PushPhase::Cooldown, 1, 600, 1, 0.07), 6);
        log.observe(&state(PushPhase::Cooldown, 1, 600, 1, 0.07), 7);
        let texts: Vec<&str> = log.events.iter().rev().map(|e| e.text.as_str()).collect();
        assert_eq!(
            texts,
            [
                "shove of 0.07 m/s, under 0.12: no push",
                "push 1 started",
                "push 1 ended (600 samples)",
            ]
        );
        assert_eq!(log.weak_shoves(), 1);
    }

    #[test]
    fn a_monitor_that_joins_mid_session_announces_only_what_happens_next() {
        let mut log = PushLog::default();
        log.observe(&state(PushPhase::InPush, 4, 300, 2, 0.08), 1);
        assert!(log.events.is_empty());
        log.observe(&state(PushPhase::Cooldown, 4, 600, 2, 0.08), 2);
        assert_eq!(log.events[0].text, "push 4 ended (600 samples)");
    }
}
