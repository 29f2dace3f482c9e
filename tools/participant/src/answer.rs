//! The person answers the blimp's question. Pure, like `trial`: the
//! question in when it arrives, the answer out when it is said and heard.
//!
//! As in the in-process trial loop (`hint_sim::trial`): the person hears the
//! question through ([`QUESTION_SPEECH_S`]) and reacts (the participant's
//! `reaction_s`), then names the target, even when it is neither of the two
//! (`Participant::answer`: no answer while busy with a cue of its own or out
//! of interactions; an answer counts as an interaction). The recognizer
//! mishears the name at its word error rate (`Recognizer::decode_name`), and
//! the name heard goes out after its decode latency.

use crate::person::Person;
use hint_msgs::Question;
use hint_sim::trial::QUESTION_SPEECH_S;
use hint_sim::{Observation, Recognizer};

/// An answer to publish: the goal heard, the goal said, the question.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Answer {
    pub heard: usize,
    pub said: usize,
    pub question: Question,
}

/// What became of a question.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reply {
    /// Named, heard, to publish now.
    Answer(Answer),
    /// The person did not answer (busy with a cue, done, or out of cues).
    NoAnswer(Question),
}

#[derive(Debug, Clone)]
pub struct Answering {
    /// From the question's arrival to the person's answer, s.
    delay_s: f64,
    goals: usize,
    /// The question heard, and when the person answers it.
    asked: Option<(f64, Question)>,
    /// The answer said, and when the recognizer has it.
    said: Option<(f64, Answer)>,
}

impl Answering {
    pub fn new(reaction_s: f64, goals: usize) -> Self {
        Self {
            delay_s: QUESTION_SPEECH_S + reaction_s,
            goals,
            asked: None,
            said: None,
        }
    }

    /// A question for this person's blimp arrived at `t` (a newer one
    /// replaces one not answered yet).
    pub fn asked(&mut self, t: f64, question: Question) {
        self.asked = Some((t + self.delay_s, question));
    }

    /// One look at the world at `obs.t`.
    pub fn tick(
        &mut self,
        obs: &Observation,
        person: &mut Person,
        recognizer: &mut Recognizer,
    ) -> Option<Reply> {
        let t = obs.t;
        if let Some((at, question)) = self.asked {
            if t >= at {
                self.asked = None;
                let Some(said) = person.answer(obs) else {
                    return Some(Reply::NoAnswer(question));
                };
                let heard = recognizer.decode_name(said, self.goals);
                self.said = Some((
                    t + recognizer.latency(),
                    Answer {
                        heard,
                        said,
                        question,
                    },
                ));
            }
        }
        match self.said {
            Some((at, answer)) if t >= at => {
                self.said = None;
                Some(Reply::Answer(answer))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::person::testing::{compass_goals, speaking_person};
    use crate::person::PersonRules;
    use hint_msgs::{BlimpId, Candidate};
    use hint_sim::{Participant, ParticipantParams, ParticipantTask, SpeechParams, Strategy};
    use nalgebra::Vector2;

    fn goals() -> Vec<Vector2<f64>> {
        compass_goals(3)
    }

    fn person(target: usize) -> Person {
        speaking_person(&goals(), target)
    }

    fn recognizer(word_error_rate: f64) -> Recognizer {
        Recognizer::new(
            SpeechParams {
                word_error_rate,
                decode_latency_s: 1.0,
            },
            3,
        )
    }

    fn question() -> Question {
        let c = |index, name, posterior| Candidate {
            index,
            name,
            posterior,
        };
        Question::new(
            1,
            2,
            &BlimpId::new("one").unwrap(),
            c(0, "door", 0.45),
            c(1, "window", 0.4),
        )
        .unwrap()
    }

    fn at(t: f64) -> Observation {
        Observation {
            t,
            position: Vector2::zeros(),
            velocity: Vector2::zeros(),
            heading: 0.0,
            committed_goal: 0,
            commitments: 1,
        }
    }

    /// Ticks every 20 ms from `from` to `to`: the first reply and its time.
    fn run(
        a: &mut Answering,
        p: &mut Person,
        r: &mut Recognizer,
        from: f64,
        to: f64,
    ) -> Option<(f64, Reply)> {
        let mut t = from;
        while t < to {
            if let Some(reply) = a.tick(&at(t), p, r) {
                return Some((t, reply));
            }
            t += 0.02;
        }
        None
    }

    fn answered(reply: Reply) -> Answer {
        match reply {
            Reply::Answer(answer) => answer,
            Reply::NoAnswer(_) => panic!("{reply:?}"),
        }
    }

    /// Asked at `t`, ticked until the reply.
    fn ask(a: &mut Answering, p: &mut Person, r: &mut Recognizer, t: f64) -> (f64, Reply) {
        a.asked(t, question());
        run(a, p, r, t, t + 10.0).expect("a reply within 10 s")
    }

    #[test]
    fn the_person_names_the_target_even_when_it_is_neither_of_the_two() {
        let mut p = person(2);
        let mut r = recognizer(0.0);
        // Let the person see the blimp committed (watching), then ask.
        p.step(&at(0.0));
        let mut a = Answering::new(0.8, 3);
        let (t, reply) = ask(&mut a, &mut p, &mut r, 1.0);
        // Heard out (1.5 s), reacted (0.8 s), decoded (1 s).
        assert!((4.28..=4.34).contains(&t), "{t}");
        let answer = answered(reply);
        assert_eq!((answer.said, answer.heard), (2, 2));
        assert_eq!(answer.question.question_id, 1);
        assert_eq!(p.cues(), 1, "an answer counts as an interaction");
    }

    #[test]
    fn a_misheard_name_is_another_goal_of_the_scene() {
        let mut p = person(0);
        let mut r = recognizer(1.0);
        p.step(&at(0.0));
        let mut a = Answering::new(0.8, 3);
        let (_, reply) = ask(&mut a, &mut p, &mut r, 0.0);
        let answer = answered(reply);
        assert_eq!(answer.said, 0);
        assert!(answer.heard == 1 || answer.heard == 2, "{answer:?}");
    }

    #[test]
    fn a_person_out_of_interactions_does_not_answer() {
        let task = ParticipantTask {
            goals: goals(),
            target: 1,
            obstacles: vec![],
            max_cues: 0,
        };
        let inner = Participant::new(ParticipantParams::default(), Strategy::Voice, task, 1, 0.0);
        let mut p = Person::new(inner, PersonRules::default(), goals()[1]);
        let mut r = recognizer(0.0);
        let mut a = Answering::new(0.8, 3);
        let (_, reply) = ask(&mut a, &mut p, &mut r, 0.0);
        assert!(matches!(reply, Reply::NoAnswer(_)), "{reply:?}");
    }
}
