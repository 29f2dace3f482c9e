//! One trial as logic: the person, the recognizer's delay, and when the trial
//! is over. Pure: observations with their time in, deeds and the end out;
//! `session` does the bus.

use crate::person::Person;
use hint_sim::{Action, Observation, ParticipantPhase, Recognizer, Word};
use nalgebra::Vector2;

/// What the participant does on the bus this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Deed {
    /// Shove the blimp by this velocity change (world frame, m/s).
    Shove(Vector2<f64>),
    /// Publish this word (already through the recognizer) as a hint, in the
    /// frame of the pose the person saw when saying it (`said_at`, the
    /// observation's time): hint-voice too stamps a cue with the pose at
    /// the utterance, not at its decoding, and a blimp at rest may turn a
    /// quarter turn in the recognizer's second.
    Say { word: Word, said_at: f64 },
    /// Hold a hand up to the camera pointing this way (world frame).
    Point(Vector2<f64>),
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialEnd {
    pub reached: bool,
    /// The blimp stood at its target, committed to it, before any cue.
    pub already_there: bool,
    pub gave_up: bool,
    pub committed_goal: usize,
    pub cues: u32,
    pub retries: u32,
    pub seconds: f64,
}

/// Before giving the next task a person waits for the blimp to come to rest
/// (it still glides in to the last target), at most a while: so a filter
/// that starts a new task after an arrival sees the arrival first.
#[derive(Debug, Clone, Default)]
pub struct RestWatch {
    since: Option<f64>,
    began: Option<f64>,
}

impl RestWatch {
    /// Below this speed the blimp is at rest (m/s): over the mocap's
    /// velocity noise (0.02 m/s per axis), which crosses it about once in 3000 samples.
    pub const SPEED_MPS: f64 = 0.08;
    /// ... for this long (s).
    pub const HOLD_S: f64 = 0.5;
    /// A blimp still moving after this long is not waited for any more (s).
    pub const MAX_WAIT_S: f64 = 6.0;

    pub fn new() -> Self {
        Self::default()
    }

    /// True once the blimp has been at rest long enough, or the wait is over.
    pub fn done(&mut self, t: f64, speed: f64) -> bool {
        let began = *self.began.get_or_insert(t);
        if t - began >= Self::MAX_WAIT_S {
            return true;
        }
        if speed >= Self::SPEED_MPS {
            self.since = None;
            return false;
        }
        t - *self.since.get_or_insert(t) >= Self::HOLD_S
    }
}

#[derive(Debug, Clone, Copy)]
struct Pending {
    heard_at: f64,
    said_at: f64,
    word: Word,
}

pub struct TrialRun {
    person: Person,
    recognizer: Recognizer,
    /// A word said at `said_at`, decoded by the recognizer at `heard_at`.
    pending: Option<Pending>,
    target: usize,
    target_position: Vector2<f64>,
    reach_m: f64,
    timeout_s: f64,
    t0: f64,
}

impl TrialRun {
    pub fn new(
        person: Person,
        recognizer: Recognizer,
        target: usize,
        target_position: Vector2<f64>,
        reach_m: f64,
        timeout_s: f64,
        t0: f64,
    ) -> Self {
        Self {
            person,
            recognizer,
            pending: None,
            target,
            target_position,
            reach_m,
            timeout_s,
            t0,
        }
    }

    /// One look at the world: what to do now, and whether the trial is over.
    pub fn tick(&mut self, obs: &Observation, deeds: &mut Vec<Deed>) -> Option<TrialEnd> {
        let t = obs.t;
        match self.person.step(obs) {
            Some(Action::Push { delta_v }) => deeds.push(Deed::Shove(delta_v)),
            Some(Action::Say(word)) => {
                let heard = self.recognizer.decode(word);
                self.pending = Some(Pending {
                    heard_at: t + self.recognizer.latency(),
                    said_at: t,
                    word: heard,
                });
            }
            // The camera and hint-gesture are real: no model of their delay.
            Some(Action::Point { direction }) => deeds.push(Deed::Point(direction)),
            None => {}
        }
        if let Some(p) = self.pending {
            if t >= p.heard_at {
                deeds.push(Deed::Say {
                    word: p.word,
                    said_at: p.said_at,
                });
                self.pending = None;
            }
        }
        let reached = (obs.position - self.target_position).norm() <= self.reach_m;
        // Arriving is not the end while a cue is still being taken in: a
        // push given just before arrival may yet move the commitment
        // elsewhere (CI saw a third shove, 0.4 s before arrival, send the
        // blimp on to another goal after its trial had been scored).
        let settled = !matches!(self.person.phase(), ParticipantPhase::AwaitingCommit { .. })
            && self.pending.is_none()
            && obs.committed_goal == self.target;
        let timed_out = t - self.t0 > self.timeout_s;
        let gave_up = self.person.phase() == ParticipantPhase::GaveUp;
        if (reached && settled) || timed_out || gave_up {
            return Some(TrialEnd {
                reached,
                already_there: reached && self.person.cues() == 0,
                gave_up,
                committed_goal: obs.committed_goal,
                cues: self.person.cues(),
                retries: self.person.retries(),
                seconds: t - self.t0,
            });
        }
        None
    }
}

impl TrialRun {
    /// The person's answer to a question, if one is due now (`answer`).
    pub fn answer(
        &mut self,
        obs: &Observation,
        answering: &mut crate::answer::Answering,
    ) -> Option<crate::answer::Reply> {
        answering.tick(obs, &mut self.person, &mut self.recognizer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::person::testing::{compass_goals, speaking_person};
    use hint_sim::SpeechParams;

    fn goals() -> Vec<Vector2<f64>> {
        compass_goals(4)
    }

    fn run(target: usize) -> TrialRun {
        let person = speaking_person(&goals(), target);
        let speech = SpeechParams {
            word_error_rate: 0.0,
            decode_latency_s: 1.0,
        };
        TrialRun::new(
            person,
            Recognizer::new(speech, 1),
            target,
            goals()[target],
            0.35,
            90.0,
            0.0,
        )
    }

    fn at(t: f64, position: Vector2<f64>, committed_goal: usize) -> Observation {
        Observation {
            t,
            position,
            velocity: Vector2::zeros(),
            heading: 0.0,
            committed_goal,
            commitments: 0,
        }
    }

    #[test]
    fn the_next_task_waits_for_the_blimp_to_come_to_rest_but_not_for_ever() {
        let mut w = RestWatch::new();
        // Gliding in, slowing down: under 0.08 m/s from 0.74 s on, done 0.5 s later.
        let speed = |t: f64| (0.3 - 0.3 * t).max(0.0);
        let done_at = (0..200)
            .map(|i| i as f64 * 0.02)
            .find(|&t| w.done(t, speed(t)))
            .unwrap();
        assert!((1.2..=1.54).contains(&done_at), "{done_at}");
        // Still drifting after 6 s: the person goes on anyway.
        let mut w = RestWatch::new();
        let done_at = (0..400)
            .map(|i| i as f64 * 0.02)
            .find(|&t| w.done(t, 0.2))
            .unwrap();
        assert!((6.0 - 1e-9..=6.02).contains(&done_at), "{done_at}");
    }

    #[test]
    fn a_target_where_the_blimp_already_stands_ends_at_once_and_says_so() {
        let mut r = run(0);
        let mut deeds = Vec::new();
        let end = r.tick(&at(0.0, goals()[0], 0), &mut deeds).unwrap();
        assert!(end.reached && end.already_there && end.cues == 0);
        assert!(deeds.is_empty());
    }

    #[test]
    fn a_word_is_published_after_the_recognizers_latency() {
        let mut r = run(2);
        let mut deeds = Vec::new();
        let mut said_at = None;
        for i in 0..200 {
            let t = i as f64 * 0.02;
            assert!(r.tick(&at(t, Vector2::zeros(), 0), &mut deeds).is_none());
            if said_at.is_none() && !deeds.is_empty() {
                said_at = Some(t);
            }
        }
        let said_at = said_at.expect("a word within 4 s");
        // Decided after 0.5–1.1 s of reaction, heard 1 s later.
        assert!((1.5..=2.15).contains(&said_at), "{said_at}");
        let Deed::Say {
            said_at: spoken, ..
        } = deeds[0]
        else {
            panic!("a word, not {:?}", deeds[0]);
        };
        // The frame is the pose the person saw when speaking, a second before.
        assert!((said_at - spoken - 1.0).abs() < 0.021, "{said_at} {spoken}");
    }
}
