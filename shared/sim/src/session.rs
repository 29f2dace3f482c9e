//! A long session in-process: one filter and one blimp, many targets in a
//! row, as the lab uses the robot (the paper's trials each start afresh).
//! Each task has a participant of its own; the next target is drawn among
//! the goals the blimp is not at. With `new_task` set, the belief goes back
//! to the scene prior when a task ends with the blimp at its committed goal,
//! as the live filter does after its arrival dwell; without it the next task
//! starts from the last one's posterior.

use crate::seeds::{derive, stream};
use crate::trial::{TrialError, TrialRecord, TrialSetup, World};
use hint_intent::TaskShapes;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone)]
pub struct SessionSetup {
    /// Every task's setup; its `target` is the first task's, later targets
    /// are drawn. Its `time_limit_s` is per task.
    pub task: TrialSetup,
    /// Tasks in the session.
    pub tasks: usize,
    /// Start a new task (belief back to the prior) after an arrival; None:
    /// one belief for the whole session.
    pub new_task: Option<TaskShapes>,
    /// The blimp has arrived when it is this close to its committed goal, m
    /// (the live filter's `[task] radius_m`).
    pub arrival_radius_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionTask {
    /// The mocap clock when the task began, s.
    pub started_at: f64,
    /// The belief was put back to the prior before this task.
    pub after_new_task: bool,
    pub record: TrialRecord,
}

pub fn run_session(setup: &SessionSetup) -> Result<Vec<SessionTask>, TrialError> {
    let mut world = World::new(&setup.task)?;
    let mut task = setup.task.clone();
    let mut tasks = Vec::with_capacity(setup.tasks);
    let mut after_new_task = false;
    for leg in 0..setup.tasks {
        if leg > 0 {
            task.target = next_target(&setup.task, &world, leg as u64);
        }
        let started_at = world.t(task.mocap_rate_hz);
        let record = world.run_leg(&task, leg as u64)?;
        tasks.push(SessionTask {
            started_at,
            after_new_task,
            record,
        });
        after_new_task = false;
        if let Some(shapes) = setup.new_task {
            let committed = world.filter.committed().goal;
            let goal = task.scene.goals[committed].position;
            if (world.blimp.position - goal).norm() <= setup.arrival_radius_m {
                after_new_task = world.filter.new_task(shapes);
            }
        }
    }
    Ok(tasks)
}

/// A goal drawn uniformly among those the blimp is not at (all but the
/// nearest): a person sends it somewhere, not where it already is.
fn next_target(setup: &TrialSetup, world: &World, leg: u64) -> usize {
    let goals = &setup.scene.goals;
    let here = (0..goals.len())
        .min_by(|&a, &b| {
            let da = (goals[a].position - world.blimp.position).norm();
            let db = (goals[b].position - world.blimp.position).norm();
            da.total_cmp(&db)
        })
        .expect("a scene has goals");
    if goals.len() == 1 {
        return here;
    }
    let pick = (derive(setup.seed, leg, stream::TARGET) % (goals.len() as u64 - 1)) as usize;
    if pick >= here {
        pick + 1
    } else {
        pick
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::tests::setup;
    use crate::Strategy;

    fn session(new_task: Option<TaskShapes>, seed: u64) -> SessionSetup {
        let mut task = setup(Strategy::Combined, 0, seed);
        task.fly_to_arrival = true;
        task.trajectory_every = 0;
        SessionSetup {
            task,
            tasks: 6,
            new_task,
            arrival_radius_m: 0.3,
        }
    }

    #[test]
    fn each_task_starts_where_the_last_one_ended_and_never_at_its_own_target() {
        let tasks = run_session(&session(Some(TaskShapes::Kept), 4)).unwrap();
        assert_eq!(tasks.len(), 6);
        for w in tasks.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            assert_ne!(a.record.target, b.record.target, "{tasks:#?}");
            let ended = a.started_at + a.record.duration_s;
            assert!(
                (b.started_at - ended).abs() < 1e-6,
                "{ended} {}",
                b.started_at
            );
        }
    }

    #[test]
    fn a_new_task_follows_each_arrival_only_when_asked_for() {
        let with = run_session(&session(Some(TaskShapes::Kept), 4)).unwrap();
        let arrived = |t: &SessionTask| t.record.success && t.record.reached_target_at.is_some();
        // (A task that ended with the blimp at a wrong goal it was sent to
        // is followed by one too, as in the live filter.)
        for w in with.windows(2) {
            if arrived(&w[0]) {
                assert!(w[1].after_new_task, "{with:#?}");
            }
        }
        assert!(with.iter().skip(1).any(|t| t.after_new_task));
        let without = run_session(&session(None, 4)).unwrap();
        assert!(without.iter().all(|t| !t.after_new_task));
    }

    #[test]
    fn the_first_task_is_the_single_trial() {
        let s = session(None, 9);
        let alone = crate::run_trial(&s.task).unwrap();
        assert_eq!(run_session(&s).unwrap()[0].record, alone);
    }
}
