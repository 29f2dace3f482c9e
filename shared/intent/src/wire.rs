//! Where the filter's types meet the bus's messages (`hint-msgs`, feature
//! `msgs`): one set of conversions, used by the live filter, instead of
//! field copies in each service. The filter itself never sees a message.

use crate::evidence::{DirectionalHint, HintSource, PushIncrement};
use crate::filter::Estimate;
use crate::scene::Scene;
use nalgebra::Vector2;

impl From<hint_msgs::HintSource> for HintSource {
    fn from(s: hint_msgs::HintSource) -> Self {
        match s {
            hint_msgs::HintSource::Voice => Self::Voice,
            hint_msgs::HintSource::Gesture => Self::Gesture,
            hint_msgs::HintSource::Typed => Self::Typed,
        }
    }
}

impl From<HintSource> for hint_msgs::HintSource {
    fn from(s: HintSource) -> Self {
        match s {
            HintSource::Voice => Self::Voice,
            HintSource::Gesture => Self::Gesture,
            HintSource::Typed => Self::Typed,
        }
    }
}

/// A hint message as evidence; refused when its source code is unknown.
impl TryFrom<&hint_msgs::DirectionalHint> for DirectionalHint {
    type Error = hint_msgs::InvalidMessage;

    fn try_from(m: &hint_msgs::DirectionalHint) -> Result<Self, Self::Error> {
        Ok(Self {
            direction: Vector2::new(m.direction[0], m.direction[1]),
            position: Vector2::new(m.position[0], m.position[1]),
            heading: m.heading,
            source: m.source()?.into(),
        })
    }
}

/// The filter's view of push increment messages: their samples in the
/// filter's vectors, in buffers reused from one increment to the next.
#[derive(Debug, Default)]
pub struct PushSamples {
    positions: Vec<Vector2<f64>>,
    velocities: Vec<Vector2<f64>>,
}

impl PushSamples {
    pub fn with_capacity(samples: usize) -> Self {
        Self {
            positions: Vec::with_capacity(samples),
            velocities: Vec::with_capacity(samples),
        }
    }

    /// `m`'s samples as the filter's increment (valid until the next load).
    pub fn load(&mut self, m: &hint_msgs::PushIncrement) -> PushIncrement<'_> {
        self.positions.clear();
        self.velocities.clear();
        for s in m.samples() {
            self.positions
                .push(Vector2::new(s.position[0], s.position[1]));
            self.velocities
                .push(Vector2::new(s.velocity[0], s.velocity[1]));
        }
        PushIncrement {
            positions: &self.positions,
            velocities: &self.velocities,
            last: m.is_last(),
        }
    }
}

impl Estimate {
    /// The message form: the goal's index and position in `scene`, A row by row, the shape.
    pub fn to_intent(&self, scene: &Scene) -> hint_msgs::Intent {
        let a = self.matrix();
        let g = scene.position(self.goal);
        hint_msgs::Intent::new(
            self.goal as u32,
            [g.x, g.y],
            [a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]],
            self.shape.theta1,
            self.shape.theta2,
            self.shape.r,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Goal;
    use crate::shape::Shape;

    #[test]
    fn every_hint_source_goes_both_ways_unchanged() {
        for s in [HintSource::Voice, HintSource::Gesture, HintSource::Typed] {
            assert_eq!(HintSource::from(hint_msgs::HintSource::from(s)), s);
        }
    }

    #[test]
    fn a_hint_message_becomes_the_same_evidence_and_a_bad_source_is_refused() {
        let decoder = hint_msgs::Label::new("decoder", "typed").unwrap();
        let m = hint_msgs::DirectionalHint::new(
            hint_msgs::HintSource::Gesture,
            decoder,
            4,
            [0.0, 1.0],
            [1.5, -2.0],
            0.25,
            0.9,
        );
        let h = DirectionalHint::try_from(&m).unwrap();
        assert_eq!(h.direction, Vector2::new(0.0, 1.0));
        assert_eq!(h.position, Vector2::new(1.5, -2.0));
        assert_eq!(h.heading, 0.25);
        assert_eq!(h.source, HintSource::Gesture);
        let mut bad = m;
        bad.source = 77;
        assert!(DirectionalHint::try_from(&bad).is_err());
    }

    #[test]
    fn an_increments_samples_and_last_flag_reach_the_filter() {
        let samples: Vec<hint_msgs::PushSample> = (0..3)
            .map(|i| hint_msgs::PushSample {
                stamp_ns: i,
                position: [i as f64, 0.5],
                velocity: [0.3, -0.1],
            })
            .collect();
        let m = hint_msgs::PushIncrement::new(1, 60, 0, &samples, true).unwrap();
        let mut buf = PushSamples::default();
        let inc = buf.load(&m);
        assert_eq!(inc.positions[2], Vector2::new(2.0, 0.5));
        assert_eq!(inc.velocities.len(), 3);
        assert!(inc.last);
    }

    #[test]
    fn an_estimate_carries_its_goals_position_and_a_row_by_row() {
        let scene = Scene::uniform(vec![
            Goal {
                name: "a".into(),
                position: Vector2::new(1.0, 2.0),
            },
            Goal {
                name: "b".into(),
                position: Vector2::new(-3.0, 0.5),
            },
        ])
        .unwrap();
        let e = Estimate {
            goal: 1,
            shape: Shape {
                theta1: 0.3,
                theta2: 1.4,
                r: 0.5,
            },
        };
        let i = e.to_intent(&scene);
        let a = e.matrix();
        assert_eq!(i.goal_position, [-3.0, 0.5]);
        assert_eq!(i.a, [a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]]);
    }
}
