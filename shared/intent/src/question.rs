//! When the robot asks: after a cue has been taken in, if the two most
//! probable goals are close (the second within `ratio` of the first), the
//! robot can settle it faster by asking "shelf or lamp?" than by waiting for
//! another cue. It asks at most every `min_interval_s`, and never while a
//! push is being taken in (the person is busy with the blimp).

use crate::filter::IntentFilter;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuestionPolicy {
    /// Ask when P(second) ≥ ratio · P(first).
    pub ratio: f64,
    /// Seconds between two questions at least.
    pub min_interval_s: f64,
}

impl Default for QuestionPolicy {
    fn default() -> Self {
        Self {
            ratio: 0.5,
            min_interval_s: 10.0,
        }
    }
}

/// "first or second?": the two goals the robot hesitates between, the more
/// probable first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Question {
    pub first: usize,
    pub second: usize,
}

impl Question {
    /// The question as the robot says it, with the scene's names.
    pub fn text(&self, filter: &IntentFilter) -> String {
        let name = |i: usize| filter.scene().goals[i].name.as_str();
        format!("{} or {}?", name(self.first), name(self.second))
    }
}

/// The policy and when it last asked.
#[derive(Debug, Clone, PartialEq)]
pub struct QuestionAsker {
    policy: QuestionPolicy,
    last_asked: Option<f64>,
}

impl QuestionAsker {
    pub fn new(policy: QuestionPolicy) -> Self {
        Self {
            policy,
            last_asked: None,
        }
    }

    /// Call after a cue has been committed, at time `t` (s): the question to
    /// ask now, if any.
    pub fn after_cue(&mut self, t: f64, filter: &IntentFilter) -> Option<Question> {
        if filter.push_active() || filter.commitments() == 0 {
            return None;
        }
        if self
            .last_asked
            .is_some_and(|last| t - last < self.policy.min_interval_s)
        {
            return None;
        }
        let q = top_two(filter.posterior())?;
        let p = filter.posterior();
        if p[q.second] < self.policy.ratio * p[q.first] {
            return None;
        }
        self.last_asked = Some(t);
        Some(q)
    }
}

/// The two most probable goals (ties to the lower index); None with one goal.
pub fn top_two(posterior: &[f64]) -> Option<Question> {
    if posterior.len() < 2 {
        return None;
    }
    let mut order: Vec<usize> = (0..posterior.len()).collect();
    order.sort_by(|&a, &b| posterior[b].total_cmp(&posterior[a]).then(a.cmp(&b)));
    Some(Question {
        first: order[0],
        second: order[1],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evidence::{DirectionalHint, HintSource, PushIncrement};
    use crate::params::FilterConfig;
    use crate::scene::{Goal, Scene};
    use nalgebra::Vector2;

    /// Two goals ahead-left and ahead-right, 10° either side of the heading,
    /// and one behind: "straight" cannot tell the front two apart.
    fn scene() -> Scene {
        let at = |name: &str, deg: f64| Goal {
            name: name.into(),
            position: Vector2::new(3.0 * deg.to_radians().cos(), 3.0 * deg.to_radians().sin()),
        };
        Scene::uniform(vec![
            at("shelf", 10.0),
            at("lamp", -10.0),
            at("door", 180.0),
        ])
        .unwrap()
    }

    fn filter() -> IntentFilter {
        let p = FilterConfig {
            particles: 600,
            ..FilterConfig::default()
        };
        IntentFilter::new(scene(), p.validate().unwrap(), 1).unwrap()
    }

    fn straight() -> DirectionalHint {
        DirectionalHint {
            direction: Vector2::new(1.0, 0.0),
            position: Vector2::zeros(),
            heading: 0.0,
            source: HintSource::Voice,
        }
    }

    #[test]
    fn asks_between_two_close_goals_after_a_cue_at_most_every_interval() {
        let mut f = filter();
        let mut asker = QuestionAsker::new(QuestionPolicy {
            ratio: 0.5,
            min_interval_s: 10.0,
        });
        assert_eq!(asker.after_cue(0.0, &f), None, "no cue yet");
        f.direction(&straight()).unwrap();
        let q = asker.after_cue(1.0, &f).expect("shelf and lamp are close");
        assert_eq!(
            [q.first.min(q.second), q.first.max(q.second)],
            [0, 1],
            "{:?}",
            f.posterior()
        );
        let text = q.text(&f);
        assert!(
            text == "shelf or lamp?" || text == "lamp or shelf?",
            "{text}"
        );
        f.direction(&straight()).unwrap();
        assert_eq!(asker.after_cue(5.0, &f), None, "asked 4 s ago");
        assert!(asker.after_cue(11.0, &f).is_some());
    }

    #[test]
    fn does_not_ask_when_one_goal_leads_or_during_a_push() {
        let mut f = filter();
        let mut asker = QuestionAsker::new(QuestionPolicy::default());
        // "back" leaves only the door.
        f.direction(&DirectionalHint {
            direction: Vector2::new(-1.0, 0.0),
            ..straight()
        })
        .unwrap();
        assert_eq!(asker.after_cue(1.0, &f), None, "{:?}", f.posterior());
        let x = [Vector2::zeros(); 12];
        let v = [Vector2::new(0.3, 0.0); 12];
        f.push(&PushIncrement {
            positions: &x,
            velocities: &v,
            last: false,
        })
        .unwrap();
        assert!(f.push_active());
        assert_eq!(asker.after_cue(30.0, &f), None, "never during a push");
    }

    #[test]
    fn top_two_orders_by_posterior_and_breaks_ties_by_index() {
        assert_eq!(
            top_two(&[0.2, 0.5, 0.3]),
            Some(Question {
                first: 1,
                second: 2
            })
        );
        assert_eq!(
            top_two(&[0.4, 0.2, 0.4]),
            Some(Question {
                first: 0,
                second: 2
            })
        );
        assert_eq!(top_two(&[1.0]), None);
    }
}
