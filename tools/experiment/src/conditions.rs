//! The experimental conditions: how each builds its trials from a lab.

use crate::lab::{Lab, EXP1_SCENE, EXP2_SCENE, EXP3_SCENE};
use anyhow::Result;
use hint_intent::{GoalPrior, QuestionPolicy};
use hint_sim::seeds::{derive, stream};
use hint_sim::{Strategy, TrialSetup};

/// Experiment 1: a success is committing to the target within this many cues.
pub const EXP1_MAX_CUES: u32 = 5;
/// Experiment 3 lets the participant go on longer, so that the mean counts nearly every trial.
pub const EXP3_MAX_CUES: u32 = 10;
/// Share of the particles the informative Experiment 3 priors put on one goal.
pub const EXP3_PRIOR_SHARE: f64 = 0.4;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ConditionName {
    Exp1Push,
    Exp1Voice,
    Exp1Combined,
    /// Combined, and the robot asks "shelf or lamp?" when two goals are close.
    Exp1CombinedQuestions,
    /// A push, then pointing (not in the paper): the camera's reading
    /// modelled by `hint_sim::pointing`.
    Exp1PushPoint,
    Exp2,
    Exp3Uniform,
    Exp3Helpful,
    Exp3Adversarial,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PriorKind {
    Uniform,
    Helpful,
    Adversarial,
}

impl PriorKind {
    pub const ALL: [PriorKind; 3] = [
        PriorKind::Uniform,
        PriorKind::Helpful,
        PriorKind::Adversarial,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PriorKind::Uniform => "uniform",
            PriorKind::Helpful => "helpful",
            PriorKind::Adversarial => "adversarial",
        }
    }
}

impl ConditionName {
    pub fn builtin_scene(self) -> &'static str {
        match self {
            Self::Exp1Push
            | Self::Exp1Voice
            | Self::Exp1Combined
            | Self::Exp1CombinedQuestions
            | Self::Exp1PushPoint => EXP1_SCENE,
            Self::Exp2 => EXP2_SCENE,
            _ => EXP3_SCENE,
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Self::Exp1Push => "exp1-push",
            Self::Exp1Voice => "exp1-voice",
            Self::Exp1Combined => "exp1-combined",
            Self::Exp1CombinedQuestions => "exp1-combined-questions",
            Self::Exp1PushPoint => "exp1-push-point",
            Self::Exp2 => "exp2",
            Self::Exp3Uniform => "exp3-uniform",
            Self::Exp3Helpful => "exp3-helpful",
            Self::Exp3Adversarial => "exp3-adversarial",
        }
    }

    pub fn setups(self, lab: &Lab, trials: usize, seed: u64) -> Result<Vec<TrialSetup>> {
        match self {
            Self::Exp1Push => exp1(lab, Strategy::Push, trials, seed),
            Self::Exp1Voice => exp1(lab, Strategy::Voice, trials, seed),
            Self::Exp1Combined => exp1(lab, Strategy::Combined, trials, seed),
            Self::Exp1CombinedQuestions => {
                let mut setups = exp1(lab, Strategy::Combined, trials, seed)?;
                for s in &mut setups {
                    s.questions = Some(QuestionPolicy::default());
                }
                Ok(setups)
            }
            Self::Exp1PushPoint => exp1(lab, Strategy::PushPoint, trials, seed),
            Self::Exp2 => exp2(lab, trials, seed),
            Self::Exp3Uniform => exp3(lab, PriorKind::Uniform, trials, seed),
            Self::Exp3Helpful => exp3(lab, PriorKind::Helpful, trials, seed),
            Self::Exp3Adversarial => exp3(lab, PriorKind::Adversarial, trials, seed),
        }
    }
}

/// Trial i's seed: the same for every condition, so conditions are compared on
/// the same participants and targets (common random numbers).
pub fn trial_seed(seed: u64, i: usize) -> u64 {
    derive(seed, i as u64, 0)
}

/// Trial i's target, uniform over `k` goals.
pub fn target_for(seed: u64, i: usize, k: usize) -> usize {
    (derive(seed, i as u64, stream::TARGET) % k as u64) as usize
}

pub fn exp1(lab: &Lab, strategy: Strategy, trials: usize, seed: u64) -> Result<Vec<TrialSetup>> {
    (0..trials)
        .map(|i| {
            let target = target_for(seed, i, lab.scene.len());
            lab.trial(strategy, target, None, EXP1_MAX_CUES, trial_seed(seed, i))
        })
        .collect()
}

pub fn exp2(lab: &Lab, trials: usize, seed: u64) -> Result<Vec<TrialSetup>> {
    let target = lab.goal_index("target")?;
    (0..trials)
        .map(|i| {
            let mut s = lab.trial(
                Strategy::Combined,
                target,
                None,
                EXP1_MAX_CUES,
                trial_seed(seed, i),
            )?;
            s.fly_to_arrival = true;
            // 10 Hz is plenty for a plotted path.
            s.trajectory_every = 12;
            Ok(s)
        })
        .collect()
}

pub fn exp3(lab: &Lab, kind: PriorKind, trials: usize, seed: u64) -> Result<Vec<TrialSetup>> {
    (0..trials)
        .map(|i| {
            let target = target_for(seed, i, lab.scene.len());
            let prior = prior(lab, kind, target);
            lab.trial(
                Strategy::Combined,
                target,
                prior,
                EXP3_MAX_CUES,
                trial_seed(seed, i),
            )
        })
        .collect()
}

/// Experiment 3's priors: uniform; 40% of the particles on the target; 40% on
/// the goal farthest from the target. The rest spread evenly over the other goals.
pub fn prior(lab: &Lab, kind: PriorKind, target: usize) -> Option<GoalPrior> {
    let goals = lab.goal_positions();
    let k = goals.len();
    let favoured = match kind {
        PriorKind::Uniform => return None,
        PriorKind::Helpful => target,
        PriorKind::Adversarial => (0..k)
            .max_by(|&a, &b| {
                let da = (goals[a] - goals[target]).norm();
                let db = (goals[b] - goals[target]).norm();
                da.total_cmp(&db)
            })
            .expect("a scene has goals"),
    };
    if k == 1 {
        return None;
    }
    let rest = (1.0 - EXP3_PRIOR_SHARE) / (k - 1) as f64;
    let fractions = (0..k)
        .map(|i| {
            if i == favoured {
                EXP3_PRIOR_SHARE
            } else {
                rest
            }
        })
        .collect();
    Some(GoalPrior::Fractions(fractions))
}
