//! The particle set, stored as one array per field and kept grouped by goal
//! (particles of goal k occupy `group_start[k]..group_start[k+1]`), so the
//! likelihood loops run over contiguous slices with the goal as a constant.

use crate::kernels::{self, Matrices};
use crate::params::FilterParams;
use crate::scene::{GoalPrior, Scene};
use crate::shape::{separation, wrap_half_turn, Shape};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::ops::Range;

/// Particle fields; the four A entries are derived from the shape and cached.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Fields {
    pub theta1: Vec<f64>,
    pub theta2: Vec<f64>,
    pub r: Vec<f64>,
    pub goal: Vec<u16>,
    pub a11: Vec<f64>,
    pub a12: Vec<f64>,
    pub a21: Vec<f64>,
    pub a22: Vec<f64>,
}

impl Fields {
    fn with_len(n: usize) -> Self {
        Self {
            theta1: vec![0.0; n],
            theta2: vec![0.0; n],
            r: vec![0.0; n],
            goal: vec![0; n],
            a11: vec![0.0; n],
            a12: vec![0.0; n],
            a21: vec![0.0; n],
            a22: vec![0.0; n],
        }
    }

    fn len(&self) -> usize {
        self.goal.len()
    }

    fn set_shape(&mut self, i: usize, s: Shape) {
        self.theta1[i] = s.theta1;
        self.theta2[i] = s.theta2;
        self.r[i] = s.r;
        let [a11, a12, a21, a22] = crate::shape::lds_entries(s.theta1, s.theta2, s.r);
        self.a11[i] = a11;
        self.a12[i] = a12;
        self.a21[i] = a21;
        self.a22[i] = a22;
    }

    fn copy_from(&mut self, dst: usize, src: &Fields, i: usize) {
        self.theta1[dst] = src.theta1[i];
        self.theta2[dst] = src.theta2[i];
        self.r[dst] = src.r[i];
        self.goal[dst] = src.goal[i];
        self.a11[dst] = src.a11[i];
        self.a12[dst] = src.a12[i];
        self.a21[dst] = src.a21[i];
        self.a22[dst] = src.a22[i];
    }

    fn recompute_matrices(&mut self) {
        kernels::lds_matrices(
            &self.theta1,
            &self.theta2,
            &self.r,
            [&mut self.a11, &mut self.a12, &mut self.a21, &mut self.a22],
        );
    }
}

/// N particles over K goals, plus the scratch buffers the steps reuse so that
/// no step allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSet {
    pub(crate) f: Fields,
    spare: Fields,
    group_start: Vec<usize>,
    counts: Vec<usize>,
    picks: Vec<usize>,
    moved: Vec<bool>,
}

impl ParticleSet {
    /// Draw the initial set: goals from the scene's prior, shapes from the shape prior,
    /// then the floor.
    pub(crate) fn from_prior<R: Rng>(scene: &Scene, p: &FilterParams, rng: &mut R) -> Self {
        let n = p.particles;
        let k = scene.len();
        let mut f = Fields::with_len(n);
        match &scene.prior {
            GoalPrior::Plausibility(pi) => {
                for g in f.goal.iter_mut() {
                    *g = sample_categorical(rng, pi) as u16;
                }
            }
            GoalPrior::Fractions(frac) => {
                let mut i = 0;
                for (goal, count) in apportion(frac, n).into_iter().enumerate() {
                    f.goal[i..i + count].fill(goal as u16);
                    i += count;
                }
            }
        }
        for i in 0..n {
            f.set_shape(i, Shape::sample_prior(rng, p));
        }
        let mut set = Self {
            spare: Fields::with_len(n),
            f,
            group_start: vec![0; k + 1],
            counts: vec![0; k],
            picks: vec![0; n],
            moved: vec![false; n],
        };
        set.regroup();
        set.enforce_floor(rng, p);
        set
    }

    pub fn len(&self) -> usize {
        self.f.len()
    }

    pub fn is_empty(&self) -> bool {
        self.f.len() == 0
    }

    pub fn goal_count(&self) -> usize {
        self.counts.len()
    }

    pub fn shape(&self, i: usize) -> Shape {
        Shape {
            theta1: self.f.theta1[i],
            theta2: self.f.theta2[i],
            r: self.f.r[i],
        }
    }

    pub fn goal(&self, i: usize) -> usize {
        self.f.goal[i] as usize
    }

    pub fn matrix_entries(&self, i: usize) -> [f64; 4] {
        [self.f.a11[i], self.f.a12[i], self.f.a21[i], self.f.a22[i]]
    }

    /// The index range holding the particles of `goal`.
    pub fn group(&self, goal: usize) -> Range<usize> {
        self.group_start[goal]..self.group_start[goal + 1]
    }

    pub(crate) fn matrices(&self, range: Range<usize>) -> Matrices<'_> {
        Matrices {
            a11: &self.f.a11[range.clone()],
            a12: &self.f.a12[range.clone()],
            a21: &self.f.a21[range.clone()],
            a22: &self.f.a22[range],
        }
    }

    /// The process model: a random walk of ϑ₁, ϑ₂ (mod π) and r (clamped) with the
    /// given step sizes; a move that would break the minimum separation is refused.
    pub(crate) fn diffuse<R: Rng>(
        &mut self,
        rng: &mut R,
        sigma_theta: f64,
        sigma_r: f64,
        p: &FilterParams,
    ) {
        if sigma_theta == 0.0 && sigma_r == 0.0 {
            return;
        }
        let f = &mut self.f;
        for i in 0..f.goal.len() {
            let z1: f64 = StandardNormal.sample(rng);
            let z2: f64 = StandardNormal.sample(rng);
            let z3: f64 = StandardNormal.sample(rng);
            let t1 = wrap_half_turn(f.theta1[i] + sigma_theta * z1);
            let t2 = wrap_half_turn(f.theta2[i] + sigma_theta * z2);
            let r = (f.r[i] + sigma_r * z3).clamp(p.r_min, 1.0);
            if separation(t1, t2) >= p.min_sep {
                f.theta1[i] = t1;
                f.theta2[i] = t2;
                f.r[i] = r;
            }
        }
        f.recompute_matrices();
    }

    /// Systematic resampling by `weights` (unnormalised, summing to `total`),
    /// then the floor of m particles per goal.
    pub(crate) fn resample<R: Rng>(
        &mut self,
        rng: &mut R,
        weights: &[f64],
        total: f64,
        p: &FilterParams,
    ) {
        let n = self.len();
        let step = total / n as f64;
        let mut target = rng.random::<f64>() * step;
        let mut j = 0;
        let mut cumulative = weights[0];
        for i in 0..n {
            while cumulative < target && j + 1 < n {
                j += 1;
                cumulative += weights[j];
            }
            self.picks[i] = j;
            target += step;
        }
        for i in 0..n {
            self.spare.copy_from(i, &self.f, self.picks[i]);
        }
        std::mem::swap(&mut self.f, &mut self.spare);
        // Sorted picks from goal-grouped particles stay grouped.
        self.count_groups();
        self.enforce_floor(rng, p);
    }

    /// Give every goal with fewer than m particles enough particles, taken at
    /// random from whichever goal holds the most, with fresh prior shapes.
    fn enforce_floor<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
        let m = p.floor_m;
        if self.counts.iter().all(|&c| c >= m) {
            return;
        }
        self.moved.fill(false);
        let mut any = false;
        for needy in 0..self.counts.len() {
            while self.counts[needy] < m {
                let donor = (0..self.counts.len())
                    .max_by(|&a, &b| self.counts[a].cmp(&self.counts[b]).then(b.cmp(&a)))
                    .expect("at least one goal");
                if self.counts[donor] <= m {
                    // N < K·m is refused when the filter is built, so this cannot starve.
                    break;
                }
                let range = self.group(donor);
                let i = loop {
                    let i = rng.random_range(range.clone());
                    if !self.moved[i] {
                        break i;
                    }
                };
                self.moved[i] = true;
                self.f.goal[i] = needy as u16;
                self.f.set_shape(i, Shape::sample_prior(rng, p));
                self.counts[donor] -= 1;
                self.counts[needy] += 1;
                any = true;
            }
        }
        if any {
            self.regroup();
        }
    }

    fn count_groups(&mut self) {
        self.counts.fill(0);
        for &g in &self.f.goal {
            self.counts[g as usize] += 1;
        }
        let mut start = 0;
        for (k, &c) in self.counts.iter().enumerate() {
            self.group_start[k] = start;
            start += c;
        }
        self.group_start[self.counts.len()] = start;
    }

    /// Stable counting sort by goal.
    fn regroup(&mut self) {
        self.count_groups();
        let k = self.counts.len();
        let mut next: [usize; crate::scene::MAX_GOALS] = [0; crate::scene::MAX_GOALS];
        next[..k].copy_from_slice(&self.group_start[..k]);
        for i in 0..self.len() {
            let g = self.f.goal[i] as usize;
            self.spare.copy_from(next[g], &self.f, i);
            next[g] += 1;
        }
        std::mem::swap(&mut self.f, &mut self.spare);
    }

    pub fn counts(&self) -> &[usize] {
        &self.counts
    }
}

fn sample_categorical<R: Rng>(rng: &mut R, p: &[f64]) -> usize {
    let u: f64 = rng.random();
    let mut c = 0.0;
    for (i, &pi) in p.iter().enumerate() {
        c += pi;
        if u < c {
            return i;
        }
    }
    // Rounding left u above the last cumulative sum: the last goal with mass.
    p.iter().rposition(|&pi| pi > 0.0).unwrap_or(0)
}

/// Split n into integer counts proportional to `fractions` (largest remainder).
fn apportion(fractions: &[f64], n: usize) -> Vec<usize> {
    let exact: Vec<f64> = fractions.iter().map(|f| f * n as f64).collect();
    let mut counts: Vec<usize> = exact.iter().map(|e| e.floor() as usize).collect();
    let mut left = n - counts.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..fractions.len()).collect();
    order.sort_by(|&a, &b| {
        let ra = exact[a] - exact[a].floor();
        let rb = exact[b] - exact[b].floor();
        rb.total_cmp(&ra).then(a.cmp(&b))
    });
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        counts[i] += 1;
        left -= 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn apportion_sums_to_n_and_follows_fractions() {
        assert_eq!(apportion(&[0.4, 0.3, 0.3], 10), vec![4, 3, 3]);
        assert_eq!(apportion(&[1.0 / 3.0; 3], 10).iter().sum::<usize>(), 10);
        assert_eq!(
            apportion(&[0.4, 0.2, 0.2, 0.2], 2000),
            vec![800, 400, 400, 400]
        );
    }
}
