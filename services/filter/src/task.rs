//! When the live filter starts a new task: the robot has settled at its
//! committed goal (within `radius_m` of it for `dwell_s`, by the mocap's
//! stamps), the goal was committed on evidence since the last task began,
//! and no push is under way. The belief then goes back to the scene prior
//! (`IntentFilter::new_task`). Pure: poses with their stamps in, a yes out.

use hint_intent::TaskShapes;
use serde::{Deserialize, Serialize};

/// The `[task]` table of the filter's config.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Start a new task after each arrival (false: one belief for the whole session).
    pub new_after_arrival: bool,
    /// The robot has arrived within this distance of its committed goal (m).
    pub radius_m: f64,
    /// ... and stayed there this long (s).
    pub dwell_s: f64,
    /// What a new task does with the learned motion shapes: `kept` or `redrawn`.
    pub shapes: TaskShapes,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            new_after_arrival: true,
            // The participant's "reached" is 0.35 m; a settled blimp is well inside.
            radius_m: 0.3,
            // The LDS closes the last 0.3 m in about a second; a blimp that
            // stays that long has stopped there, not passed by.
            dwell_s: 1.0,
            shapes: TaskShapes::Redrawn,
        }
    }
}

impl TaskConfig {
    pub fn validate(&self) -> Result<(), hint_runtime::OutOfRange> {
        hint_runtime::check_ranges(&[
            ("task.radius_m", self.radius_m, self.radius_m > 0.0, "> 0"),
            ("task.dwell_s", self.dwell_s, self.dwell_s >= 0.0, ">= 0"),
        ])
    }
}

/// The task count and where the last one began, kept in the checkpoint so a
/// restarted filter neither forgets the count nor starts the same task twice.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskState {
    /// Tasks begun after an arrival.
    pub task: u64,
    /// The filter's commitment count when the last task began: the next
    /// needs a commitment on new evidence first.
    pub commitments_at_start: u64,
}

/// Watches the robot settle at its committed goal.
#[derive(Debug, Clone)]
pub struct ArrivalWatch {
    radius_m: f64,
    dwell_ns: u64,
    /// Stamp of the first pose of the current stay within the radius.
    inside_since_ns: Option<u64>,
    /// A cue came during the stay at this goal: the person is not done
    /// with it (correcting a blimp settled at the wrong goal), so no new
    /// task there until the blimp leaves or another goal is committed.
    corrected_at: Option<[f64; 2]>,
    /// The committed goal the robot was within the radius of at the last
    /// look, whether or not a new task could begin then (right after one
    /// has, say).
    inside_goal: Option<[f64; 2]>,
}

impl ArrivalWatch {
    pub fn new(cfg: &TaskConfig) -> Self {
        Self {
            radius_m: cfg.radius_m,
            dwell_ns: (cfg.dwell_s * 1e9) as u64,
            inside_since_ns: None,
            corrected_at: None,
            inside_goal: None,
        }
    }

    /// One look: the newest tracked position and its stamp (None if
    /// untracked), the committed goal's position, and whether a new task may
    /// begin now. True once the robot has stayed within the radius for the
    /// dwell time with no cue during the stay; the stay then starts over.
    pub fn settled(
        &mut self,
        stamp_ns: u64,
        position: Option<[f64; 2]>,
        goal: [f64; 2],
        may_begin: bool,
    ) -> bool {
        let inside =
            position.is_some_and(|p| (p[0] - goal[0]).hypot(p[1] - goal[1]) <= self.radius_m);
        let was_inside = std::mem::replace(&mut self.inside_goal, inside.then_some(goal));
        if !inside || self.corrected_at.is_some_and(|g| g != goal) {
            self.corrected_at = None;
        }
        if !(inside && may_begin) || self.corrected_at.is_some() {
            self.inside_since_ns = None;
            return false;
        }
        // A stay at another goal than the last look's starts over.
        if was_inside != Some(goal) {
            self.inside_since_ns = None;
        }
        let since = *self.inside_since_ns.get_or_insert(stamp_ns);
        if stamp_ns.saturating_sub(since) >= self.dwell_ns {
            self.inside_since_ns = None;
            return true;
        }
        false
    }

    /// Evidence arrived. With the robot at its committed goal it means the
    /// person is still at this goal's task (also right after a new task
    /// began there); before it arrives (the cue that sends it) it changes
    /// nothing.
    pub fn evidence(&mut self) {
        self.inside_since_ns = None;
        if self.inside_goal.is_some() {
            self.corrected_at = self.inside_goal;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;
    const GOAL: [f64; 2] = [2.5, 0.0];

    fn watch() -> ArrivalWatch {
        ArrivalWatch::new(&TaskConfig::default())
    }

    #[test]
    fn a_robot_that_stays_at_its_goal_for_the_dwell_time_has_settled() {
        let mut w = watch();
        let at = Some([2.4, 0.1]);
        assert!(!w.settled(0, at, GOAL, true));
        assert!(!w.settled(900 * MS, at, GOAL, true));
        assert!(w.settled(1000 * MS, at, GOAL, true));
        // The stay starts over: not again at once.
        assert!(!w.settled(1100 * MS, at, GOAL, true));
    }

    #[test]
    fn a_cue_during_the_stay_holds_off_a_new_task_until_the_blimp_leaves_or_the_goal_changes() {
        let mut w = watch();
        let at = Some([2.4, 0.1]);
        assert!(!w.settled(0, at, GOAL, true));
        // The person corrects the blimp where it stands.
        w.evidence();
        for t in [600, 1000, 3000, 9000] {
            assert!(
                !w.settled(t * MS, at, GOAL, true),
                "{t} ms: still correcting"
            );
        }
        // Another goal committed: a stay there may end the task.
        let other = [0.0, 2.5];
        let there = Some([0.1, 2.4]);
        assert!(!w.settled(10_000 * MS, there, other, true));
        assert!(w.settled(11_000 * MS, there, other, true));
        // Or the blimp left and came back.
        let mut w = watch();
        assert!(!w.settled(0, at, GOAL, true));
        w.evidence();
        assert!(!w.settled(500 * MS, Some([1.0, 0.0]), GOAL, true), "out");
        assert!(!w.settled(600 * MS, at, GOAL, true));
        assert!(w.settled(1600 * MS, at, GOAL, true));
    }

    #[test]
    fn a_cue_right_after_a_new_task_at_the_same_goal_holds_off_another() {
        let mut w = watch();
        let at = Some([2.4, 0.1]);
        assert!(!w.settled(0, at, GOAL, true));
        assert!(w.settled(1000 * MS, at, GOAL, true), "the first new task");
        // Just after it no new task may begin (nothing committed since) ...
        assert!(!w.settled(1100 * MS, at, GOAL, false));
        // ... then a cue that leaves the blimp where it is.
        w.evidence();
        for t in [1200, 2200, 5000] {
            assert!(!w.settled(t * MS, at, GOAL, true), "{t} ms");
        }
    }

    #[test]
    fn the_cue_that_sends_the_blimp_does_not_hold_off_its_arrival() {
        let mut w = watch();
        w.evidence();
        let at = Some([2.4, 0.1]);
        assert!(!w.settled(0, at, GOAL, true));
        assert!(w.settled(1000 * MS, at, GOAL, true));
    }

    #[test]
    fn passing_through_leaving_or_losing_track_starts_the_stay_over() {
        let mut w = watch();
        assert!(!w.settled(0, Some([2.4, 0.0]), GOAL, true));
        assert!(!w.settled(600 * MS, Some([2.0, 0.0]), GOAL, true), "out");
        assert!(!w.settled(700 * MS, Some([2.4, 0.0]), GOAL, true));
        assert!(!w.settled(1500 * MS, None, GOAL, true), "untracked");
        assert!(!w.settled(1600 * MS, Some([2.4, 0.0]), GOAL, true));
        assert!(!w.settled(2500 * MS, Some([2.4, 0.0]), GOAL, true));
        assert!(w.settled(2600 * MS, Some([2.4, 0.0]), GOAL, true));
    }

    #[test]
    fn no_new_task_while_one_may_not_begin() {
        // No commitment since the last task, or a push under way.
        let mut w = watch();
        for i in 0..30 {
            assert!(!w.settled(i * 100 * MS, Some(GOAL), GOAL, false));
        }
        assert!(!w.settled(3000 * MS, Some(GOAL), GOAL, true));
        assert!(w.settled(4000 * MS, Some(GOAL), GOAL, true));
    }

    #[test]
    fn a_config_out_of_range_is_named_and_unknown_keys_are_refused() {
        let bad = TaskConfig {
            radius_m: 0.0,
            ..TaskConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().field, "task.radius_m");
        let e = hint_runtime::parse_toml::<TaskConfig>("dwell = 2.0").unwrap_err();
        assert!(e.contains("dwell"), "{e}");
        let c: TaskConfig = hint_runtime::parse_toml("shapes = \"redrawn\"").unwrap();
        assert_eq!(c.shapes, TaskShapes::Redrawn);
        assert!(c.new_after_arrival);
    }
}
