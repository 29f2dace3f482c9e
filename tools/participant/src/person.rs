//! The simulated participant over a whole session: `hint_sim`'s participant
//! (decide → act → wait for the commitment → watch → judge) plus what a
//! person does when that cycle stalls. Pure: observations with their time
//! in, actions out, so the rules are tested with a made-up clock.
//!
//! - A cue that draws no commitment is followed by another once the person's
//!   patience runs out (a push needs longer: the blimp glides through the
//!   detector's window before it flies on its own).
//! - A push that drew nothing makes the next one harder, and no shove is
//!   gentler than a person gives on purpose.
//! - A satisfied person who sees the blimp head elsewhere (not closing on the
//!   target, or stopped away from it) for a while cues again.
//!
//! Every extra cue counts against the trial's limit; past it the person gives up.

use hint_sim::{Action, Observation, Participant, ParticipantPhase};
use nalgebra::Vector2;
use tracing::info;

/// The numbers of those rules, with their defaults and why.
#[derive(Debug, Clone, Copy, PartialEq, clap::Args)]
pub struct PersonRules {
    /// After a push with no visible effect, how long the person waits before
    /// the next cue (s). Longer than the push window (5 s): the blimp glides
    /// that long before it flies off under its own power.
    #[arg(long, default_value_t = 8.0)]
    pub push_patience_s: f64,
    /// After a spoken word with no visible effect (s): the recognizer's
    /// latency and a step, plus a moment's hesitation.
    #[arg(long, default_value_t = 4.0)]
    pub word_patience_s: f64,
    /// After a pointing hand with no visible effect (s): the 1.5 s it is
    /// held, the gesture service's hold and the filter's step, a moment's doubt.
    #[arg(long, default_value_t = 5.0)]
    pub point_patience_s: f64,
    /// The gentlest shove a person gives on purpose, |Δv| (m/s): pushing a
    /// blimp that already drifts the right way still gives it a jolt.
    #[arg(long, default_value_t = 0.15)]
    pub min_shove_mps: f64,
    /// Each push that drew nothing makes the next one this much harder.
    #[arg(long, default_value_t = 1.5)]
    pub harder_factor: f64,
    /// The hardest shove, |Δv| (m/s).
    #[arg(long, default_value_t = 0.6)]
    pub max_shove_mps: f64,
    /// A satisfied person who sees the blimp head elsewhere this long cues again (s).
    #[arg(long, default_value_t = 2.0)]
    pub doubt_s: f64,
    /// Closing on the target slower than this counts as not going there (m/s).
    #[arg(long, default_value_t = 0.03)]
    pub closing_mps: f64,
    /// Within this distance of the target the blimp counts as there (m).
    #[arg(skip = 0.35)]
    pub reach_m: f64,
}

impl Default for PersonRules {
    fn default() -> Self {
        Self {
            push_patience_s: 8.0,
            word_patience_s: 4.0,
            point_patience_s: 5.0,
            min_shove_mps: 0.15,
            harder_factor: 1.5,
            max_shove_mps: 0.6,
            doubt_s: 2.0,
            closing_mps: 0.03,
            reach_m: 0.35,
        }
    }
}

impl PersonRules {
    /// Each value in its range, named when it is not.
    pub fn validate(&self) -> Result<(), hint_runtime::OutOfRange> {
        hint_runtime::check_ranges(&[
            (
                "push_patience_s",
                self.push_patience_s,
                self.push_patience_s > 0.0,
                "> 0",
            ),
            (
                "word_patience_s",
                self.word_patience_s,
                self.word_patience_s > 0.0,
                "> 0",
            ),
            (
                "point_patience_s",
                self.point_patience_s,
                self.point_patience_s > 0.0,
                "> 0",
            ),
            (
                "min_shove_mps",
                self.min_shove_mps,
                self.min_shove_mps >= 0.0,
                ">= 0",
            ),
            (
                "harder_factor",
                self.harder_factor,
                self.harder_factor >= 1.0,
                ">= 1",
            ),
            (
                "max_shove_mps",
                self.max_shove_mps,
                self.max_shove_mps >= self.min_shove_mps,
                ">= min_shove_mps",
            ),
            ("doubt_s", self.doubt_s, self.doubt_s > 0.0, "> 0"),
            (
                "closing_mps",
                self.closing_mps,
                self.closing_mps >= 0.0,
                ">= 0",
            ),
            ("reach_m", self.reach_m, self.reach_m > 0.0, "> 0"),
        ])
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CueKind {
    Push,
    Word,
    Point,
}

/// The cue in flight: what, when, and the commitment count it waits past.
#[derive(Debug, Clone, Copy)]
struct LastCue {
    kind: CueKind,
    at: f64,
}

/// A participant who never waits for ever.
#[derive(Debug, Clone)]
pub struct Person {
    inner: Participant,
    rules: PersonRules,
    target_position: Vector2<f64>,
    last_cue: Option<LastCue>,
    /// Pushes in a row that drew no commitment.
    unanswered_pushes: u32,
    /// Since when a satisfied person sees the blimp head elsewhere.
    doubting_since: Option<f64>,
    /// Cues that drew nothing, and doubts that led to another cue.
    retries: u32,
}

impl Person {
    pub fn new(inner: Participant, rules: PersonRules, target_position: Vector2<f64>) -> Self {
        Self {
            inner,
            rules,
            target_position,
            last_cue: None,
            unanswered_pushes: 0,
            doubting_since: None,
            retries: 0,
        }
    }

    pub fn phase(&self) -> ParticipantPhase {
        self.inner.phase()
    }

    /// Cues given so far.
    pub fn cues(&self) -> u32 {
        self.inner.cues()
    }

    /// Cues given again because the one before drew nothing or the blimp went elsewhere.
    pub fn retries(&self) -> u32 {
        self.retries
    }

    /// The strongest shove the next push may be at least (m/s).
    pub fn shove_floor(&self) -> f64 {
        let r = &self.rules;
        (r.min_shove_mps * r.harder_factor.powi(self.unanswered_pushes as i32)).min(r.max_shove_mps)
    }

    /// The robot asked "first or second?": the goal this person names, if
    /// it answers (`Participant::answer`). An answer is a spoken cue: the
    /// word's patience applies to it.
    pub fn answer(&mut self, obs: &Observation) -> Option<usize> {
        let said = self.inner.answer(obs)?;
        self.doubting_since = None;
        self.last_cue = Some(LastCue {
            kind: CueKind::Word,
            at: obs.t,
        });
        Some(said)
    }

    /// Observe the world at `obs.t`; maybe act.
    pub fn step(&mut self, obs: &Observation) -> Option<Action> {
        let before = self.inner.phase();
        let action = self.inner.step(obs);
        if matches!(before, ParticipantPhase::AwaitingCommit { .. })
            && matches!(self.inner.phase(), ParticipantPhase::Watching { .. })
        {
            // The cue was taken up: the blimp flies on a new commitment.
            self.unanswered_pushes = 0;
        }
        if let Some(action) = action {
            return Some(self.acted(obs, action));
        }
        match self.inner.phase() {
            ParticipantPhase::AwaitingCommit { .. } => self.check_patience(obs.t),
            ParticipantPhase::Satisfied => self.check_doubt(obs),
            _ => self.doubting_since = None,
        }
        None
    }

    fn acted(&mut self, obs: &Observation, action: Action) -> Action {
        self.doubting_since = None;
        match action {
            Action::Push { delta_v } => {
                self.last_cue = Some(LastCue {
                    kind: CueKind::Push,
                    at: obs.t,
                });
                Action::Push {
                    delta_v: firm(delta_v, obs.velocity, self.shove_floor()),
                }
            }
            Action::Say(word) => {
                self.last_cue = Some(LastCue {
                    kind: CueKind::Word,
                    at: obs.t,
                });
                Action::Say(word)
            }
            Action::Point { direction } => {
                self.last_cue = Some(LastCue {
                    kind: CueKind::Point,
                    at: obs.t,
                });
                Action::Point { direction }
            }
        }
    }

    fn check_patience(&mut self, t: f64) {
        let Some(cue) = self.last_cue else {
            return;
        };
        let patience = match cue.kind {
            CueKind::Push => self.rules.push_patience_s,
            CueKind::Word => self.rules.word_patience_s,
            CueKind::Point => self.rules.point_patience_s,
        };
        if t - cue.at < patience {
            return;
        }
        if cue.kind == CueKind::Push {
            self.unanswered_pushes += 1;
        }
        self.retries += 1;
        self.last_cue = None;
        info!(after_s = t - cue.at, cue = ?cue.kind, cues = self.cues(), "no reaction to the cue: cueing again");
        self.inner.cue_again(t);
    }

    fn check_doubt(&mut self, obs: &Observation) {
        if !self.heading_elsewhere(obs) {
            self.doubting_since = None;
            return;
        }
        let since = *self.doubting_since.get_or_insert(obs.t);
        if obs.t - since >= self.rules.doubt_s {
            self.doubting_since = None;
            self.retries += 1;
            info!(
                perceived = self.inner.perceived_goal(obs),
                cues = self.cues(),
                "the blimp heads elsewhere: cueing again"
            );
            self.inner.cue_again(obs.t);
        }
    }

    /// Not at the target, and either stopped or not closing on it while
    /// seemingly bound for another goal.
    fn heading_elsewhere(&self, obs: &Observation) -> bool {
        let to_target = self.target_position - obs.position;
        let distance = to_target.norm();
        if distance <= self.rules.reach_m {
            return false;
        }
        // Stopped away from the target is elsewhere, whatever way the
        // velocity's noise points (a soak found a person satisfied for
        // 80 s by a blimp at rest at the wrong goal, its noisy "course"
        // pointing at the target one look in four).
        if obs.velocity.norm() < crate::trial::RestWatch::SPEED_MPS {
            return true;
        }
        let closing = obs.velocity.dot(&to_target) / distance;
        closing < self.rules.closing_mps && self.inner.perceived_goal(obs) != self.inner.target()
    }
}

/// The shove a person gives: `delta_v`, or, if that is gentler than `floor`,
/// a shove of `floor` the way the person means the blimp to go (the
/// velocity it would have after `delta_v`).
fn firm(delta_v: Vector2<f64>, velocity: Vector2<f64>, floor: f64) -> Vector2<f64> {
    if delta_v.norm() >= floor {
        return delta_v;
    }
    let meant = velocity + delta_v;
    let way = if meant.norm() > 1e-9 {
        meant.normalize()
    } else if delta_v.norm() > 1e-9 {
        delta_v.normalize()
    } else {
        return delta_v;
    };
    way * floor
}

#[cfg(test)]
mod tests;

/// What the crate's unit tests build a person from.
#[cfg(test)]
pub(crate) mod testing {
    use super::{Person, PersonRules};
    use hint_sim::{Participant, ParticipantParams, ParticipantTask, Strategy};
    use nalgebra::Vector2;

    /// The first `n` of four goals 2.5 m east, north, west and south of the start.
    pub fn compass_goals(n: usize) -> Vec<Vector2<f64>> {
        let all = [(2.5, 0.0), (0.0, 2.5), (-2.5, 0.0), (0.0, -2.5)];
        all[..n].iter().map(|&(x, y)| Vector2::new(x, y)).collect()
    }

    /// A person who speaks (voice only, default rules) and wants `goals[target]`.
    pub fn speaking_person(goals: &[Vector2<f64>], target: usize) -> Person {
        let task = ParticipantTask {
            goals: goals.to_vec(),
            target,
            obstacles: vec![],
            max_cues: 5,
        };
        let p = Participant::new(ParticipantParams::default(), Strategy::Voice, task, 1, 0.0);
        Person::new(p, PersonRules::default(), goals[target])
    }
}
