//! What the participant is fitted to: the paper's figures, each with the
//! spread its own sample size gives it, and how far a batch of simulated
//! trials is from them.

use crate::conditions::{ConditionName, EXP1_MAX_CUES, EXP3_MAX_CUES};
use crate::metrics::{mean_95, success_figures, wilson_95, SuccessFigures};
use hint_sim::TrialRecord;
use serde::Serialize;

/// The six conditions one evaluation runs, Experiment 1's then Experiment 3's.
pub const CONDITIONS: [ConditionName; 6] = [
    ConditionName::Exp1Push,
    ConditionName::Exp1Voice,
    ConditionName::Exp1Combined,
    ConditionName::Exp3Uniform,
    ConditionName::Exp3Helpful,
    ConditionName::Exp3Adversarial,
];

/// "Peaks sharply at two": the share of successes at two cues must beat the
/// share at one and at three by at least this much.
pub const SHARP_PEAK_MARGIN: f64 = 0.15;

/// One figure: ours, the paper's, and the scale a miss is measured in.
#[derive(Debug, Clone, Serialize)]
pub struct Term {
    pub name: &'static str,
    pub ours: f64,
    pub paper: f64,
    /// The paper's standard error at its sample size (or, for a one-sided
    /// target, the tolerance): a miss of one `scale` costs 1.
    pub scale: f64,
    /// Only a shortfall counts (the peak margin).
    pub at_least: bool,
    /// Our 95% interval.
    pub ci: (f64, f64),
}

impl Term {
    pub fn z(&self) -> f64 {
        let d = self.ours - self.paper;
        if self.at_least && d >= 0.0 {
            0.0
        } else {
            d / self.scale
        }
    }

    /// The paper's figure lies inside our interval (for the peak: we reach it).
    pub fn holds(&self) -> bool {
        if self.at_least {
            self.ours >= self.paper
        } else {
            self.ci.0 <= self.paper && self.paper <= self.ci.1
        }
    }
}

/// The figures of one batch of the six conditions.
#[derive(Debug, Clone, Serialize)]
pub struct BatchFigures {
    pub push: SuccessFigures,
    pub voice: SuccessFigures,
    pub combined: SuccessFigures,
    pub uniform: SuccessFigures,
    pub helpful: SuccessFigures,
    pub adversarial: SuccessFigures,
    pub terms: Vec<Term>,
    pub loss: f64,
}

fn share(f: &SuccessFigures, cues: usize) -> (usize, usize) {
    (f.interactions_histogram[cues - 1], f.successes)
}

fn mean_term(name: &'static str, records: &[TrialRecord], paper: f64) -> Term {
    let xs: Vec<f64> = records
        .iter()
        .filter_map(|r| r.cues_to_success.map(f64::from))
        .collect();
    let (m, lo, hi) = mean_95(&xs).unwrap_or((f64::from(EXP3_MAX_CUES), 0.0, 0.0));
    Term {
        name,
        ours: m,
        paper,
        // n = 40 with a spread of about 0.75 cues (a mean of 1.75 made of
        // ones, twos and a few threes): 0.12.
        scale: 0.12,
        at_least: false,
        ci: (lo, hi),
    }
}

fn rate_term(name: &'static str, n: usize, d: usize, paper: f64, paper_trials: f64) -> Term {
    let ours = if d == 0 { 0.0 } else { n as f64 / d as f64 };
    Term {
        name,
        ours,
        paper,
        scale: (paper * (1.0 - paper) / paper_trials).sqrt(),
        at_least: false,
        ci: wilson_95(n, d),
    }
}

/// `records` in the order of [`CONDITIONS`].
pub fn figures(records: &[Vec<TrialRecord>; 6]) -> BatchFigures {
    let exp1 = |i: usize| success_figures(&records[i], EXP1_MAX_CUES);
    let exp3 = |i: usize| success_figures(&records[i], EXP3_MAX_CUES);
    let (push, voice, combined) = (exp1(0), exp1(1), exp1(2));
    let (uniform, helpful, adversarial) = (exp3(3), exp3(4), exp3(5));
    let mut terms = vec![
        rate_term(
            "exp1 combined: success within 5",
            combined.successes,
            combined.trials,
            0.86,
            100.0,
        ),
        rate_term(
            "exp1 voice: success within 5",
            voice.successes,
            voice.trials,
            0.63,
            100.0,
        ),
    ];
    let (one, of) = share(&push, 1);
    // "Nearly half of its successes in one interaction": 47% of (about) 90.
    terms.push(rate_term(
        "exp1 push: share of successes in one cue",
        one,
        of,
        0.47,
        90.0,
    ));
    let (two, of) = share(&combined, 2);
    let rival = share(&combined, 1).0.max(share(&combined, 3).0);
    let margin = if of == 0 {
        -1.0
    } else {
        (two as f64 - rival as f64) / of as f64
    };
    terms.push(Term {
        name: "exp1 combined: peak at two cues (share at 2 minus the next bar)",
        ours: margin,
        paper: SHARP_PEAK_MARGIN,
        scale: 0.05,
        at_least: true,
        ci: (margin, margin),
    });
    terms.push(mean_term("exp3 uniform: mean cues", &records[3], 1.75));
    terms.push(mean_term("exp3 helpful: mean cues", &records[4], 1.45));
    terms.push(mean_term("exp3 adversarial: mean cues", &records[5], 1.88));
    let loss = terms.iter().map(|t| t.z() * t.z()).sum();
    BatchFigures {
        push,
        voice,
        combined,
        uniform,
        helpful,
        adversarial,
        terms,
        loss,
    }
}
