//! The live filter's questions and answers. After a committed cue,
//! `hint_intent::QuestionAsker` decides whether to ask ("the door or the
//! window?": the two most probable goals within `ratio`, at most every
//! `min_interval_s`, never during a push); the question goes out on
//! `hint/filter/question` and stays open for `answer_window_s`. A named goal
//! on `hint/cue/goal` is taken as evidence when it is addressed to this
//! blimp, or unaddressed while this blimp's question is open (in a lab of
//! several blimps an unaddressed "the window" belongs to the one that just
//! asked); its name must be one of the scene's. Pure: messages and times in,
//! decisions out.

use hint_intent::{IntentFilter, Question, QuestionAsker, QuestionPolicy, NAME_CONFUSION};
use hint_msgs::{BlimpId, Candidate, NamedGoal};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The `[questions]` table of the filter's config.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuestionsConfig {
    /// Ask at all (off by default: a lab turns it on where someone can hear
    /// and answer; the labs' configs do).
    pub ask: bool,
    /// Ask when P(second) ≥ ratio · P(first), after a committed cue.
    pub ratio: f64,
    /// Seconds between two questions at least.
    pub min_interval_s: f64,
    /// An unaddressed name counts as the answer this long after the question.
    pub answer_window_s: f64,
    /// P(the name heard is not the one said), for the named-goal likelihood.
    pub name_confusion: f64,
}

impl Default for QuestionsConfig {
    fn default() -> Self {
        let p = QuestionPolicy::default();
        Self {
            ask: false,
            ratio: p.ratio,
            min_interval_s: p.min_interval_s,
            answer_window_s: 15.0,
            name_confusion: NAME_CONFUSION,
        }
    }
}

impl QuestionsConfig {
    pub fn validate(&self) -> Result<(), hint_runtime::OutOfRange> {
        let c = self;
        hint_runtime::check_ranges(&[
            (
                "questions.ratio",
                c.ratio,
                c.ratio > 0.0 && c.ratio <= 1.0,
                "in (0, 1]",
            ),
            (
                "questions.min_interval_s",
                c.min_interval_s,
                c.min_interval_s >= 0.0,
                ">= 0",
            ),
            (
                "questions.answer_window_s",
                c.answer_window_s,
                c.answer_window_s > 0.0,
                "> 0",
            ),
            (
                "questions.name_confusion",
                c.name_confusion,
                c.name_confusion > 0.0 && c.name_confusion < 1.0,
                "in (0, 1)",
            ),
        ])
    }
}

/// Answers remembered for duplicate detection.
const REMEMBERED_ANSWERS: usize = 64;

/// What to do with a named goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerVerdict {
    /// Evidence for this scene goal.
    Apply {
        goal: usize,
        answers: Option<u64>,
    },
    Drop(&'static str),
}

/// The asker, the open question, the answers already taken.
#[derive(Debug)]
pub struct QuestionDesk {
    config: QuestionsConfig,
    asker: QuestionAsker,
    blimp: BlimpId,
    asked: u64,
    /// The open question's id and when it was asked (ns).
    open: Option<(u64, u64)>,
    answers: VecDeque<(u64, u64)>,
}

impl QuestionDesk {
    pub fn new(config: QuestionsConfig, blimp: BlimpId) -> Self {
        Self {
            asker: QuestionAsker::new(QuestionPolicy {
                ratio: config.ratio,
                min_interval_s: config.min_interval_s,
            }),
            config,
            blimp,
            asked: 0,
            open: None,
            answers: VecDeque::with_capacity(REMEMBERED_ANSWERS),
        }
    }

    pub fn config(&self) -> &QuestionsConfig {
        &self.config
    }

    /// After a committed cue at `now_ns`: the question to publish, if the
    /// policy asks one now.
    pub fn after_cue(
        &mut self,
        now_ns: u64,
        filter: &IntentFilter,
    ) -> Option<(Question, hint_msgs::Question)> {
        if !self.config.ask {
            return None;
        }
        let q = self.asker.after_cue(now_ns as f64 * 1e-9, filter)?;
        let p = filter.posterior();
        let goals = &filter.scene().goals;
        let candidate = |i: usize| Candidate {
            index: i as u32,
            name: goals[i].name.as_str(),
            posterior: p[i] as f32,
        };
        let id = self.asked + 1;
        match hint_msgs::Question::new(
            id,
            filter.step(),
            &self.blimp,
            candidate(q.first),
            candidate(q.second),
        ) {
            Ok(msg) => {
                self.asked = id;
                self.open = Some((id, now_ns));
                Some((q, msg))
            }
            Err(e) => {
                tracing::warn!(error = %e, "a goal's name does not fit a question: not asked");
                None
            }
        }
    }

    /// A named goal received at `now_ns`: evidence for which goal, or why not.
    pub fn answer(&mut self, m: &NamedGoal, now_ns: u64, filter: &IntentFilter) -> AnswerVerdict {
        let addressee = m.addressee.as_str().unwrap_or("");
        let open = self.open.filter(|(_, at)| {
            now_ns.saturating_sub(*at) as f64 * 1e-9 <= self.config.answer_window_s
        });
        if addressee.is_empty() {
            if open.is_none() {
                return AnswerVerdict::Drop("unaddressed, and this blimp asked nothing lately");
            }
        } else if addressee != self.blimp.as_str() {
            return AnswerVerdict::Drop("for another blimp");
        }
        let key = (m.header.publisher_id, m.answer_id);
        if self.answers.contains(&key) {
            return AnswerVerdict::Drop("answer already applied");
        }
        let name = m.name.as_str().unwrap_or("");
        let Some(goal) = filter.scene().goals.iter().position(|g| g.name == name) else {
            return AnswerVerdict::Drop("no goal of the scene has that name");
        };
        if self.answers.len() == REMEMBERED_ANSWERS {
            self.answers.pop_front();
        }
        self.answers.push_back(key);
        let answers = open.map(|(id, _)| id).filter(|id| *id == m.question_id);
        if answers.is_some() {
            self.open = None;
        }
        AnswerVerdict::Apply { goal, answers }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hint_intent::{DirectionalHint, FilterConfig, Goal, HintSource, Scene};
    use hint_msgs::{HintSource as Source, Label};
    use nalgebra::Vector2;

    /// Door and window ahead, 10° either side; the shelf behind.
    fn filter() -> IntentFilter {
        let at = |name: &str, deg: f64| Goal {
            name: name.into(),
            position: Vector2::new(3.0 * deg.to_radians().cos(), 3.0 * deg.to_radians().sin()),
        };
        let scene = Scene::uniform(vec![
            at("door", 10.0),
            at("window", -10.0),
            at("shelf", 180.0),
        ])
        .unwrap();
        let p = FilterConfig {
            particles: 300,
            ..FilterConfig::default()
        };
        IntentFilter::new(scene, p.validate().unwrap(), 1).unwrap()
    }

    fn straight(f: &mut IntentFilter) {
        f.direction(&DirectionalHint {
            direction: Vector2::new(1.0, 0.0),
            position: Vector2::zeros(),
            heading: 0.0,
            source: HintSource::Voice,
        })
        .unwrap();
    }

    fn desk(ask: bool) -> QuestionDesk {
        QuestionDesk::new(
            QuestionsConfig {
                ask,
                ..QuestionsConfig::default()
            },
            BlimpId::new("one").unwrap(),
        )
    }

    fn named(name: &str, id: u64) -> NamedGoal {
        let decoder = Label::new("decoder", "typed").unwrap();
        NamedGoal::new(Source::Typed, decoder, id, name, 1.0).unwrap()
    }

    const S: u64 = 1_000_000_000;

    #[test]
    fn asks_between_the_two_close_goals_by_name_only_when_told_to() {
        let mut f = filter();
        straight(&mut f);
        assert!(desk(false).after_cue(S, &f).is_none(), "ask = false");
        let mut d = desk(true);
        let (q, msg) = d.after_cue(S, &f).expect("door and window are close");
        assert_eq!([q.first.min(q.second), q.first.max(q.second)], [0, 1]);
        assert_eq!(msg.question_id, 1);
        assert_eq!(msg.blimp.as_str().unwrap(), "one");
        let text = msg.text();
        assert!(
            text == "Do you mean the door or the window?"
                || text == "Do you mean the window or the door?",
            "{text}"
        );
        straight(&mut f);
        assert!(d.after_cue(2 * S, &f).is_none(), "asked a second ago");
    }

    #[test]
    fn an_unaddressed_name_is_the_answer_only_while_the_question_is_open() {
        let mut f = filter();
        let mut d = desk(true);
        assert_eq!(
            d.answer(&named("window", 1), S, &f),
            AnswerVerdict::Drop("unaddressed, and this blimp asked nothing lately")
        );
        straight(&mut f);
        let (_, q) = d.after_cue(S, &f).unwrap();
        assert_eq!(
            d.answer(&named("window", 2).answering(&q), 3 * S, &f),
            AnswerVerdict::Apply {
                goal: 1,
                answers: Some(1)
            }
        );
        assert_eq!(
            d.answer(&named("window", 2).answering(&q), 3 * S, &f),
            AnswerVerdict::Drop("answer already applied")
        );
        // Answered: an unaddressed name is no answer any more.
        assert!(matches!(
            d.answer(&named("door", 3), 4 * S, &f),
            AnswerVerdict::Drop(_)
        ));
    }

    #[test]
    fn a_late_answer_another_blimps_or_an_unknown_name_is_dropped() {
        let mut f = filter();
        let mut d = desk(true);
        straight(&mut f);
        d.after_cue(S, &f).unwrap();
        assert!(
            matches!(
                d.answer(&named("door", 1), 17 * S, &f),
                AnswerVerdict::Drop(_)
            ),
            "15 s window"
        );
        let two = BlimpId::new("two").unwrap();
        assert_eq!(
            d.answer(&named("door", 2).addressed_to(&two), 2 * S, &f),
            AnswerVerdict::Drop("for another blimp")
        );
        let one = BlimpId::new("one").unwrap();
        assert_eq!(
            d.answer(&named("lamp", 3).addressed_to(&one), 2 * S, &f),
            AnswerVerdict::Drop("no goal of the scene has that name")
        );
        // Addressed to this blimp, a name counts unprompted too.
        assert_eq!(
            d.answer(&named("shelf", 4).addressed_to(&one), 40 * S, &f),
            AnswerVerdict::Apply {
                goal: 2,
                answers: None
            }
        );
    }

    #[test]
    fn the_table_refuses_a_confusion_of_zero_naming_the_field() {
        let c = QuestionsConfig {
            name_confusion: 0.0,
            ..QuestionsConfig::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("name_confusion"));
    }
}
