//! The particle set, stored as one array per field and kept grouped by goal
//! (particles of goal k occupy `group_start[k]..group_start[k+1]`), so the
//! likelihood loops run over contiguous slices with the goal as a constant.

use crate::kernels::{self, Matrices};
use crate::params::FilterParams;
use crate::scene::{GoalPrior, Scene};
use crate::shape::Shape;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;
use std::ops::Range;

/// The particles' own fields: shape and goal.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Fields {
    pub theta1: Vec<f64>,
    pub theta2: Vec<f64>,
    pub r: Vec<f64>,
    pub goal: Vec<u16>,
}

/// A = V diag(−1, −1/r) V⁻¹ of every particle, derived from the shapes and
/// rebuilt only when a step needs it after the shapes changed (a directional
/// step never does).
#[derive(Debug, Clone, Default)]
struct MatrixCache {
    a11: Vec<f32>,
    a12: Vec<f32>,
    a21: Vec<f32>,
    a22: Vec<f32>,
    current: bool,
}

impl Fields {
    fn with_len(n: usize) -> Self {
        Self {
            theta1: vec![0.0; n],
            theta2: vec![0.0; n],
            r: vec![0.0; n],
            goal: vec![0; n],
        }
    }

    fn len(&self) -> usize {
        self.goal.len()
    }

    fn set_shape(&mut self, i: usize, s: Shape) {
        self.theta1[i] = s.theta1;
        self.theta2[i] = s.theta2;
        self.r[i] = s.r;
    }
}

/// Marks a slot of the new set that takes a fresh prior shape (the floor).
const FRESH: usize = usize::MAX;

/// N particles over K goals, plus the scratch buffers the steps reuse so that
/// no step allocates.
#[derive(Debug, Clone)]
pub struct ParticleSet {
    pub(crate) f: Fields,
    spare: Fields,
    matrices: MatrixCache,
    /// Random-walk steps of ϑ₁, ϑ₂ and r, drawn before they are applied.
    steps: [Vec<f64>; 3],
    group_start: Vec<usize>,
    counts: Vec<usize>,
    /// Source index of each particle of the next set, grouped by goal.
    picks: Vec<usize>,
    /// The same, after the floor: `FRESH` where a prior shape goes.
    order: Vec<usize>,
    dropped: Vec<bool>,
    /// Where each goal's picks begin in `picks` (K + 1 entries).
    pick_start: Vec<usize>,
    fresh: Vec<usize>,
}

/// Equal particles, in the same order; scratch buffers are not compared.
impl PartialEq for ParticleSet {
    fn eq(&self, o: &Self) -> bool {
        self.f == o.f && self.group_start == o.group_start
    }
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
        let mut set = Self::assemble(f, k);
        set.rebuild(rng, p);
        set
    }

    /// Rebuild a set from stored particles (a checkpoint taken after resampling).
    pub(crate) fn restore<R: Rng>(
        rng: &mut R,
        k: usize,
        theta1: Vec<f64>,
        theta2: Vec<f64>,
        r: Vec<f64>,
        goal: Vec<u16>,
        p: &FilterParams,
    ) -> Result<Self, String> {
        let n = goal.len();
        if theta1.len() != n || theta2.len() != n || r.len() != n || n != p.particles {
            return Err(format!("{n} particles stored, {} configured", p.particles));
        }
        for i in 0..n {
            let s = Shape {
                theta1: theta1[i],
                theta2: theta2[i],
                r: r[i],
            };
            let in_range = (0.0..PI).contains(&s.theta1)
                && (0.0..PI).contains(&s.theta2)
                && (p.r_min..=1.0).contains(&s.r)
                && s.separation() >= p.min_sep
                && (goal[i] as usize) < k;
            if !in_range {
                return Err(format!(
                    "particle {i} is out of range: {s:?}, goal {}",
                    goal[i]
                ));
            }
        }
        let mut set = Self::assemble(
            Fields {
                theta1,
                theta2,
                r,
                goal,
            },
            k,
        );
        let mut counts = vec![0usize; k];
        for &g in &set.f.goal {
            counts[g as usize] += 1;
        }
        if counts.iter().any(|&c| c < p.floor_m) {
            return Err(format!("stored particles break the floor: {counts:?}"));
        }
        // The floor holds, so rebuilding draws nothing from the generator.
        set.rebuild(rng, p);
        Ok(set)
    }

    /// Allocate the scratch buffers and order the particles by goal (a stable
    /// counting sort, so an already grouped set keeps its order).
    fn assemble(f: Fields, k: usize) -> Self {
        let n = f.len();
        let mut set = Self {
            spare: Fields::with_len(n),
            f,
            matrices: MatrixCache {
                a11: vec![0.0; n],
                a12: vec![0.0; n],
                a21: vec![0.0; n],
                a22: vec![0.0; n],
                current: false,
            },
            steps: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            group_start: vec![0; k + 1],
            counts: vec![0; k],
            picks: vec![0; n],
            order: vec![0; n],
            dropped: vec![false; n],
            pick_start: vec![0; k + 1],
            fresh: vec![0; k],
        };
        let mut next = [0usize; crate::scene::MAX_GOALS];
        for &g in &set.f.goal {
            next[g as usize] += 1;
        }
        let mut start = 0;
        for c in next.iter_mut().take(k) {
            let count = *c;
            *c = start;
            start += count;
        }
        for i in 0..n {
            let g = set.f.goal[i] as usize;
            set.picks[next[g]] = i;
            next[g] += 1;
        }
        set
    }

    /// The stored fields, in order: ϑ₁, ϑ₂, r, goal.
    pub(crate) fn fields(&self) -> (&[f64], &[f64], &[f64], &[u16]) {
        (&self.f.theta1, &self.f.theta2, &self.f.r, &self.f.goal)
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

    /// The index range holding the particles of `goal`.
    pub fn group(&self, goal: usize) -> Range<usize> {
        self.group_start[goal]..self.group_start[goal + 1]
    }

    /// Particles per goal.
    pub fn counts(&self) -> &[usize] {
        &self.counts
    }

    /// Bring the cached A matrices up to date with the shapes.
    pub(crate) fn update_matrices(&mut self) {
        let m = &mut self.matrices;
        if !m.current {
            kernels::lds_matrices(
                &self.f.theta1,
                &self.f.theta2,
                &self.f.r,
                [&mut m.a11, &mut m.a12, &mut m.a21, &mut m.a22],
            );
            m.current = true;
        }
    }

    /// The A matrices of a run of particles; call `update_matrices` first.
    pub(crate) fn matrices(&self, range: Range<usize>) -> Matrices<'_> {
        let m = &self.matrices;
        assert!(
            m.current,
            "update_matrices must run after the shapes change"
        );
        Matrices {
            a11: &m.a11[range.clone()],
            a12: &m.a12[range.clone()],
            a21: &m.a21[range.clone()],
            a22: &m.a22[range],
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
        let [d1, d2, dr] = &mut self.steps;
        for ((d1, d2), dr) in d1.iter_mut().zip(d2.iter_mut()).zip(dr.iter_mut()) {
            let z1: f64 = StandardNormal.sample(rng);
            let z2: f64 = StandardNormal.sample(rng);
            let z3: f64 = StandardNormal.sample(rng);
            // Steps of π or more (only with huge σ_ϑ) fold to (−π, π), so one
            // wrap in the kernel suffices; a whole half-turn is no move at all.
            *d1 = fold_step(sigma_theta * z1);
            *d2 = fold_step(sigma_theta * z2);
            *dr = sigma_r * z3;
        }
        kernels::random_walk_shapes(
            [&mut self.f.theta1, &mut self.f.theta2, &mut self.f.r],
            [d1, d2, dr],
            p.r_min,
            p.min_sep,
        );
        self.matrices.current = false;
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
        for pick in self.picks.iter_mut() {
            while cumulative < target && j + 1 < n {
                j += 1;
                cumulative += weights[j];
            }
            *pick = j;
            target += step;
        }
        // Sorted picks from goal-grouped particles are grouped by goal too.
        self.rebuild(rng, p);
    }

    /// Build the next set from `picks` (grouped by goal), keeping the floor:
    /// every goal with fewer than m picks takes picks, chosen at random, from
    /// whichever goal holds the most, and gives them fresh prior shapes. The
    /// new set is written grouped by goal in one pass.
    fn rebuild<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
        let k = self.counts.len();
        self.counts.fill(0);
        for &i in &self.picks {
            self.counts[self.f.goal[i] as usize] += 1;
        }
        let mut start = 0;
        for g in 0..k {
            self.pick_start[g] = start;
            start += self.counts[g];
        }
        self.pick_start[k] = start;

        self.fresh.fill(0);
        let floor_bites = self.counts.iter().any(|&c| c < p.floor_m);
        if floor_bites {
            self.dropped.fill(false);
            for needy in 0..k {
                while self.counts[needy] < p.floor_m {
                    let donor = (0..k)
                        .max_by(|&a, &b| self.counts[a].cmp(&self.counts[b]).then(b.cmp(&a)))
                        .expect("at least one goal");
                    if self.counts[donor] <= p.floor_m {
                        // N >= K·m is checked when the filter is built; this cannot starve.
                        break;
                    }
                    let range = self.pick_start[donor]..self.pick_start[donor + 1];
                    let pos = loop {
                        let pos = rng.random_range(range.clone());
                        if !self.dropped[pos] {
                            break pos;
                        }
                    };
                    self.dropped[pos] = true;
                    self.counts[donor] -= 1;
                    self.counts[needy] += 1;
                    self.fresh[needy] += 1;
                }
            }
        }

        let mut out = 0;
        for g in 0..k {
            self.group_start[g] = out;
            for pos in self.pick_start[g]..self.pick_start[g + 1] {
                if !(floor_bites && self.dropped[pos]) {
                    self.order[out] = self.picks[pos];
                    out += 1;
                }
            }
            self.order[out..out + self.fresh[g]].fill(FRESH);
            out += self.fresh[g];
        }
        self.group_start[k] = out;
        debug_assert_eq!(out, self.len());

        let (src, dst, order) = (&self.f, &mut self.spare, &self.order);
        gather(&mut dst.theta1, &src.theta1, order);
        gather(&mut dst.theta2, &src.theta2, order);
        gather(&mut dst.r, &src.r, order);
        for g in 0..k {
            dst.goal[self.group_start[g]..self.group_start[g + 1]].fill(g as u16);
        }
        if floor_bites {
            for i in 0..order.len() {
                if order[i] == FRESH {
                    dst.set_shape(i, Shape::sample_prior(rng, p));
                }
            }
        }
        std::mem::swap(&mut self.f, &mut self.spare);
        self.matrices.current = false;
    }
}

/// δ itself when |δ| < π (always, for sane σ_ϑ), else δ mod π.
#[inline(always)]
fn fold_step(delta: f64) -> f64 {
    if delta.abs() < PI {
        delta
    } else {
        delta % PI
    }
}

/// dst[i] = src[order[i]], leaving `FRESH` slots for the caller to fill.
fn gather<T: Copy>(dst: &mut [T], src: &[T], order: &[usize]) {
    for (d, &i) in dst.iter_mut().zip(order) {
        if i != FRESH {
            *d = src[i];
        }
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
