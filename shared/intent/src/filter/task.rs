//! A new task: once the robot has arrived at its committed goal, the
//! person's next cue is about a new goal, so the belief over goals goes back
//! to the scene prior. Without it each task starts from the last one's
//! posterior (nearly all particles on the goal just reached, the others at
//! the floor), and the first cue of a new task must first undo the last.
//!
//! When to start one (arrival within a radius, for a dwell time) is the live
//! service's business: the filter has no clock.

use super::IntentFilter;
use crate::particles::ParticleSet;
use rand::Rng;

/// What a new task does with the motion shapes (ϑ₁, ϑ₂, r) the particles learned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskShapes {
    /// Each particle takes the shape of a particle of the last task, drawn
    /// at random: how this person likes the robot to move carries over,
    /// and only the goals are dealt again by the scene prior.
    Kept,
    /// Shapes drawn again from the shape prior too: the belief as new. The
    /// default: in `hint-experiment session` it beat `Kept` by 1 to 3
    /// points of success for every strategy (the last task's shapes are a
    /// few resampled survivors, too narrow for a push towards another goal).
    #[default]
    Redrawn,
}

impl IntentFilter {
    /// Start a new task: goals back to the scene prior, shapes kept or
    /// redrawn, ς as before any push. The committed estimate (where the robot
    /// is held) and the step and commitment counts stay. Refused (false,
    /// nothing changed) while a push is under way: that push belongs to the
    /// task it began in.
    pub fn new_task(&mut self, shapes: TaskShapes) -> bool {
        if self.push_active() {
            return false;
        }
        let fresh = ParticleSet::from_prior(&self.scene, &self.params, &mut self.rng);
        self.particles = match shapes {
            TaskShapes::Redrawn => fresh,
            TaskShapes::Kept => {
                let (_, _, _, goal) = fresh.fields();
                let (t1, t2, r, _) = self.particles.fields();
                let n = goal.len();
                let (mut theta1, mut theta2, mut rs) = (
                    Vec::with_capacity(n),
                    Vec::with_capacity(n),
                    Vec::with_capacity(n),
                );
                for _ in 0..n {
                    let j = self.rng.random_range(0..t1.len());
                    theta1.push(t1[j]);
                    theta2.push(t2[j]);
                    rs.push(r[j]);
                }
                // The fresh goals keep the floor, so this draws nothing more.
                ParticleSet::restore(
                    &mut self.rng,
                    self.scene.len(),
                    theta1,
                    theta2,
                    rs,
                    goal.to_vec(),
                    &self.params,
                )
                .expect("shapes of valid particles on the prior's goals are valid")
            }
        };
        // As a filter just built: uniform weights over the prior's particles.
        self.varsigma = 1.0;
        self.log_w.fill(0.0);
        self.weigh_and_estimate(0.0);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evidence::{DirectionalHint, HintSource, PushIncrement};
    use crate::filter::tests::shapes;
    use crate::params::FilterConfig;
    use crate::scene::{Goal, GoalPrior, Scene};
    use nalgebra::Vector2;
    use std::collections::HashSet;

    /// Four goals around a robot at the origin facing +x, a quarter of the
    /// particles on each (exact fractions, so "the prior" is one number).
    fn scene() -> Scene {
        let g = |name: &str, x: f64, y: f64| Goal {
            name: name.into(),
            position: Vector2::new(x, y),
        };
        let goals = vec![
            g("door", 2.5, 0.0),
            g("window", 0.0, 2.5),
            g("desk", -2.5, 0.0),
            g("shelf", 0.0, -2.5),
        ];
        Scene::new(goals, GoalPrior::Fractions(vec![0.25; 4])).unwrap()
    }

    fn filter() -> IntentFilter {
        let c = FilterConfig {
            particles: 1000,
            ..FilterConfig::default()
        };
        IntentFilter::new(scene(), c.validate().unwrap(), 3).unwrap()
    }

    /// "Forward" to a robot facing +x: towards the door.
    fn forward() -> DirectionalHint {
        DirectionalHint {
            direction: Vector2::new(1.0, 0.0),
            position: Vector2::zeros(),
            heading: 0.0,
            source: HintSource::Voice,
        }
    }

    /// "Left" to a robot facing +x: towards the window.
    fn left() -> DirectionalHint {
        DirectionalHint {
            direction: Vector2::new(0.0, -1.0),
            ..forward()
        }
    }

    /// A filter that was told three times to go to the door.
    fn sure_of_the_door() -> IntentFilter {
        let mut f = filter();
        for _ in 0..3 {
            f.direction(&forward()).unwrap();
        }
        assert!(f.posterior()[0] > 0.95, "{:?}", f.posterior());
        f
    }

    #[test]
    fn a_new_task_puts_the_goals_back_to_the_prior_and_holds_the_robot_where_it_is() {
        let prior = filter().posterior().to_vec();
        for shapes in [TaskShapes::Kept, TaskShapes::Redrawn] {
            let mut f = sure_of_the_door();
            let (step, commitments, committed) = (f.step(), f.commitments(), *f.committed());
            assert!(f.new_task(shapes));
            assert_eq!(f.posterior(), prior.as_slice(), "{shapes:?}");
            assert_eq!(f.varsigma(), 1.0);
            assert_eq!(
                (f.step(), f.commitments(), *f.committed()),
                (step, commitments, committed),
                "{shapes:?}"
            );
        }
    }

    #[test]
    fn kept_shapes_are_the_last_tasks_and_redrawn_ones_are_new() {
        let f = sure_of_the_door();
        let before: HashSet<_> = shapes(&f).into_iter().collect();
        let mut kept = f.clone();
        kept.new_task(TaskShapes::Kept);
        assert!(shapes(&kept).iter().all(|s| before.contains(s)));
        let mut redrawn = f.clone();
        redrawn.new_task(TaskShapes::Redrawn);
        let new = shapes(&redrawn)
            .iter()
            .filter(|s| !before.contains(s))
            .count();
        assert!(new > 900, "{new} of 1000 shapes are new");
    }

    #[test]
    fn the_first_cue_of_a_new_task_need_not_undo_the_last_one() {
        // Without a new task one "left" does not outweigh three "forward"s...
        let mut carried_on = sure_of_the_door();
        carried_on.direction(&left()).unwrap();
        assert_eq!(
            carried_on.committed().goal,
            0,
            "{:?}",
            carried_on.posterior()
        );
        // ... after one, it is the window at once.
        let mut f = sure_of_the_door();
        f.new_task(TaskShapes::Kept);
        f.direction(&left()).unwrap();
        assert_eq!(f.committed().goal, 1, "{:?}", f.posterior());
    }

    #[test]
    fn a_push_under_way_keeps_its_task() {
        let mut f = sure_of_the_door();
        let xs = vec![Vector2::new(0.1, 0.0); 12];
        let vs = vec![Vector2::new(0.3, 0.0); 12];
        f.push(&PushIncrement {
            positions: &xs,
            velocities: &vs,
            last: false,
        })
        .unwrap();
        let before = f.clone();
        assert!(!f.new_task(TaskShapes::Redrawn));
        assert_eq!(f, before);
    }

    #[test]
    fn the_same_seed_starts_the_same_new_task() {
        let (mut a, mut b) = (sure_of_the_door(), sure_of_the_door());
        a.new_task(TaskShapes::Kept);
        b.new_task(TaskShapes::Kept);
        assert_eq!(a, b);
    }
}
