//! The figures the paper reports, computed from trial records.

use hint_intent::Shape;
use hint_sim::{Circle, TrialRecord};
use nalgebra::Vector2;
use serde::Serialize;

/// Experiment 1-style figures of one condition.
#[derive(Debug, Clone, Serialize)]
pub struct SuccessFigures {
    pub trials: usize,
    pub successes: usize,
    pub success_rate: f64,
    /// Successes by the number of cues they took: [1, 2, ..., max].
    pub interactions_histogram: Vec<usize>,
    /// Mean cues among the successes.
    pub mean_interactions: Option<f64>,
}

pub fn success_figures(records: &[TrialRecord], max_cues: u32) -> SuccessFigures {
    let mut hist = vec![0usize; max_cues as usize];
    for n in records.iter().filter_map(|r| r.cues_to_success) {
        hist[n as usize - 1] += 1;
    }
    let successes: usize = hist.iter().sum();
    let total: usize = hist.iter().enumerate().map(|(i, c)| (i + 1) * c).sum();
    SuccessFigures {
        trials: records.len(),
        successes,
        success_rate: ratio(successes, records.len()),
        interactions_histogram: hist,
        mean_interactions: (successes > 0).then(|| total as f64 / successes as f64),
    }
}

/// 95% Wilson score interval of a proportion of `n` in `d` (sound at 0 and d,
/// unlike the normal approximation).
pub fn wilson_95(n: usize, d: usize) -> (f64, f64) {
    if d == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_964;
    let (p, d) = (n as f64 / d as f64, d as f64);
    let centre = (p + z * z / (2.0 * d)) / (1.0 + z * z / d);
    let half = z / (1.0 + z * z / d) * (p * (1.0 - p) / d + z * z / (4.0 * d * d)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Mean and its 95% interval (normal approximation, sample standard deviation).
pub fn mean_95(xs: &[f64]) -> Option<(f64, f64, f64)> {
    let n = xs.len();
    if n == 0 {
        return None;
    }
    let m = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return Some((m, m, m));
    }
    let var = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
    let half = 1.959_964 * (var / n as f64).sqrt();
    Some((m, m - half, m + half))
}

/// Success rate by target goal: (successes, trials) per goal index.
pub fn success_by_target(records: &[TrialRecord], goals: usize) -> Vec<(usize, usize)> {
    let mut by = vec![(0usize, 0usize); goals];
    for r in records {
        if let Some(b) = by.get_mut(r.target) {
            b.1 += 1;
            b.0 += r.success as usize;
        }
    }
    by
}

pub fn ratio(n: usize, d: usize) -> f64 {
    if d == 0 {
        0.0
    } else {
        n as f64 / d as f64
    }
}

/// The path the committed LDS would fly from `from`, in steps of `ds` metres.
pub fn lds_path(
    shape: &Shape,
    goal: Vector2<f64>,
    from: Vector2<f64>,
    ds: f64,
) -> Vec<Vector2<f64>> {
    let a = shape.matrix();
    let mut x = from;
    let mut path = vec![x];
    for _ in 0..20_000 {
        let v = a * (x - goal);
        if (x - goal).norm() < 2.0 * ds || v.norm() < 1e-12 {
            break;
        }
        x += v.normalize() * ds;
        path.push(x);
    }
    path
}

/// Total turning of a path, radians, and its length, metres.
pub fn turning_and_length(path: &[Vector2<f64>]) -> (f64, f64) {
    let mut turning = 0.0;
    let mut length = 0.0;
    for w in path.windows(3) {
        let (d1, d2) = (w[1] - w[0], w[2] - w[1]);
        let cross = d1.x * d2.y - d1.y * d2.x;
        turning += cross.atan2(d1.dot(&d2)).abs();
    }
    for w in path.windows(2) {
        length += (w[1] - w[0]).norm();
    }
    (turning, length)
}

/// Closest approach of a path to any obstacle's edge, metres (negative inside).
pub fn clearance(path: &[Vector2<f64>], obstacles: &[Circle]) -> f64 {
    path.iter()
        .flat_map(|p| {
            obstacles
                .iter()
                .map(move |o| (p - o.center).norm() - o.radius)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The inferred LDS of an Experiment 2 trial: its shape, where it took over,
/// and the curve it describes from there to the target.
#[derive(Debug, Clone, Serialize)]
pub struct InferredLds {
    pub trial: usize,
    pub turning_deg: f64,
    pub length_m: f64,
    /// Mean curvature: turning per metre, 1/m.
    pub curvature_per_m: f64,
    /// Closest approach of the LDS curve to the obstacle's edge, m.
    pub clearance_m: f64,
}

pub fn inferred_lds(
    i: usize,
    r: &TrialRecord,
    goal: Vector2<f64>,
    obstacles: &[Circle],
) -> Option<InferredLds> {
    let n = r.cues_to_success? as usize;
    let cue = &r.cues[n - 1];
    let pose = cue.pose_at_commit?;
    let shape = cue.committed_shape?.shape();
    let path = lds_path(&shape, goal, Vector2::new(pose[0], pose[1]), 0.01);
    let (turning, length) = turning_and_length(&path);
    Some(InferredLds {
        trial: i,
        turning_deg: turning.to_degrees(),
        length_m: length,
        curvature_per_m: if length > 0.0 { turning / length } else { 0.0 },
        clearance_m: clearance(&path, obstacles),
    })
}

pub fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

pub fn median(mut xs: Vec<f64>) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    let m = xs.len() / 2;
    Some(if xs.len() % 2 == 1 {
        xs[m]
    } else {
        0.5 * (xs[m - 1] + xs[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn wilson_interval_holds_the_rate_and_stays_in_range() {
        let (lo, hi) = wilson_95(86, 100);
        assert!(lo < 0.86 && hi > 0.86, "{lo} {hi}");
        assert!(
            (lo - 0.779).abs() < 0.002 && (hi - 0.915).abs() < 0.002,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_95(0, 40);
        assert_eq!(lo, 0.0);
        assert!(hi > 0.05 && hi < 0.1, "{hi}");
        let (m, lo, hi) = mean_95(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!(m, 2.0);
        assert!(
            (hi - m - 1.959_964 / 3f64.sqrt()).abs() < 1e-9 && (m - lo - (hi - m)).abs() < 1e-12
        );
    }

    #[test]
    fn an_isotropic_lds_flies_straight_and_a_skewed_one_curves() {
        let iso = Shape {
            theta1: 0.0,
            theta2: FRAC_PI_2,
            r: 1.0,
        };
        let goal = Vector2::new(3.0, 0.0);
        let path = lds_path(&iso, goal, Vector2::new(0.0, 1.0), 0.01);
        let (turn, len) = turning_and_length(&path);
        assert!(turn < 1e-6, "{turn}");
        assert!((len - 10f64.sqrt()).abs() < 0.03, "{len}");
        // Fast along y (r small on the y axis): the path first drops to y = 0, then runs along x.
        let skew = Shape {
            theta1: 0.0,
            theta2: FRAC_PI_2,
            r: 0.1,
        };
        let path = lds_path(&skew, goal, Vector2::new(0.0, 1.0), 0.01);
        let (turn, _) = turning_and_length(&path);
        assert!(turn.to_degrees() > 30.0, "{}", turn.to_degrees());
    }
}
