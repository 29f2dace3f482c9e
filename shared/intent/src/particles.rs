//! The particle set, stored as one array per field and kept grouped by goal
//! (particles of goal k occupy `group_start[k]..group_start[k+1]`), so the
//! likelihood loops run over contiguous slices with the goal as a constant.

use crate::kernels::{self, Matrices, PushSample};
use crate::params::FilterParams;
use crate::scene::{GoalPrior, Scene};
use crate::shape::Shape;
use rand::Rng;
use std::f64::consts::PI;
use std::ops::Range;

mod resample;
mod walk;

use resample::{PickRun, PICK_PAD};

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

/// N particles over K goals, plus the scratch buffers the steps reuse so that
/// no step allocates.
#[derive(Debug, Clone)]
pub struct ParticleSet {
    pub(crate) f: Fields,
    spare: Fields,
    matrices: MatrixCache,
    group_start: Vec<usize>,
    counts: Vec<usize>,
    /// Source index of each particle of the next set, grouped by goal.
    picks: Vec<usize>,
    /// Positions in `picks` the floor gives to needy goals (K·m slots).
    drops: Vec<usize>,
    /// The runs of picks the next set is copied from (K·(m + 1) slots: each
    /// drop splits a run).
    runs: Vec<PickRun>,
    /// Where each goal's picks begin in `picks` (K + 1 entries).
    pick_start: Vec<usize>,
    fresh: Vec<usize>,
    /// Threads a step's particle loops are split over (1: this thread only).
    threads: usize,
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
        let mut set = Self::assemble(f, k, p.floor_m);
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
            p.floor_m,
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
    fn assemble(f: Fields, k: usize, floor_m: usize) -> Self {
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
            group_start: vec![0; k + 1],
            counts: vec![0; k],
            picks: vec![0; n + PICK_PAD],
            drops: vec![0; k * floor_m],
            runs: vec![PickRun::default(); k * (floor_m + 1)],
            pick_start: vec![0; k + 1],
            fresh: vec![0; k],
            threads: 1,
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

    /// Split the particle loops over `threads` (only with the `parallel`
    /// feature; the result is the same bits for any count).
    pub(crate) fn set_threads(&mut self, threads: usize) {
        self.threads = threads.max(1);
    }

    /// Bring the cached A matrices up to date with the shapes.
    pub(crate) fn update_matrices(&mut self) {
        let m = &mut self.matrices;
        if m.current {
            return;
        }
        let (t1, t2, r) = (&self.f.theta1, &self.f.theta2, &self.f.r);
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(t1.len(), self.threads);
            (
                t1.par_chunks(chunk),
                t2.par_chunks(chunk),
                r.par_chunks(chunk),
                m.a11.par_chunks_mut(chunk),
                m.a12.par_chunks_mut(chunk),
                m.a21.par_chunks_mut(chunk),
                m.a22.par_chunks_mut(chunk),
            )
                .into_par_iter()
                .for_each(|(t1, t2, r, a11, a12, a21, a22)| {
                    kernels::lds_matrices(t1, t2, r, [a11, a12, a21, a22])
                });
            m.current = true;
            return;
        }
        kernels::lds_matrices(t1, t2, r, [&mut m.a11, &mut m.a12, &mut m.a21, &mut m.a22]);
        m.current = true;
    }

    /// A push increment's log-likelihood of every particle into `log_w`
    /// (`scale` times the sum of its cosines; `goals` holds each goal's
    /// position); returns the largest. Call `update_matrices` first.
    pub(crate) fn push_log_likelihood(
        &self,
        goals: &[[f64; 2]],
        samples: &[PushSample],
        scale: f64,
        log_w: &mut [f64],
    ) -> f64 {
        // The goal runs that fall in particles start..start + log_w.len().
        let part = |start: usize, log_w: &mut [f64]| {
            let mut top = f64::NEG_INFINITY;
            let end = start + log_w.len();
            for (g, &goal) in goals.iter().enumerate() {
                let range = self.group(g);
                let (a, b) = (range.start.max(start), range.end.min(end));
                if a < b {
                    let l = kernels::push_log_likelihood(
                        &self.matrices(a..b),
                        goal,
                        samples,
                        scale,
                        &mut log_w[a - start..b - start],
                    );
                    top = top.max(l);
                }
            }
            top
        };
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(log_w.len(), self.threads);
            return log_w
                .par_chunks_mut(chunk)
                .enumerate()
                .map(|(i, w)| part(i * chunk, w))
                .reduce(|| f64::NEG_INFINITY, f64::max);
        }
        part(0, log_w)
    }

    /// weights = exp(log_w − max) and each goal's sum of them into `sums`.
    /// Split over threads, the sums are still taken on this one, in the same
    /// order, so they are the same bits.
    pub(crate) fn exp_weights(
        &self,
        log_w: &[f64],
        max: f64,
        weights: &mut [f64],
        sums: &mut [f64],
    ) {
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(log_w.len(), self.threads);
            log_w
                .par_chunks(chunk)
                .zip(weights.par_chunks_mut(chunk))
                .for_each(|(l, w)| {
                    kernels::exp_shifted_sum(l, max, w);
                });
            for (g, sum) in sums.iter_mut().enumerate() {
                *sum = kernels::sum(&weights[self.group(g)]);
            }
            return;
        }
        for (g, sum) in sums.iter_mut().enumerate() {
            let range = self.group(g);
            *sum = kernels::exp_shifted_sum(&log_w[range.clone()], max, &mut weights[range]);
        }
    }

    /// The largest log-weight (the same value on any number of threads: a
    /// maximum does not depend on the order).
    pub(crate) fn max_log_weight(&self, log_w: &[f64]) -> f64 {
        self.reduce_parts(0..log_w.len(), |r| kernels::max(&log_w[r]), f64::max)
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The first particle of `range` with the largest log-weight (its
    /// start if the range is empty): the maximum by lanes, then a search for
    /// its first occurrence, each split over the threads.
    pub(crate) fn first_argmax(&self, log_w: &[f64], range: Range<usize>) -> usize {
        let top = self
            .reduce_parts(range.clone(), |r| kernels::max(&log_w[r]), f64::max)
            .unwrap_or(f64::NEG_INFINITY);
        let first = |r: Range<usize>| {
            let start = r.start;
            log_w[r].iter().position(|&x| x == top).map(|i| start + i)
        };
        self.reduce_parts(range.clone(), first, |a, b| a.or(b))
            .flatten()
            .unwrap_or(range.start)
    }

    /// `part` of each of `threads` runs of `range` (of whole walk blocks),
    /// the results combined in the runs' order; None for an empty range.
    fn reduce_parts<T: Send>(
        &self,
        range: Range<usize>,
        part: impl Fn(Range<usize>) -> T + Sync + Send,
        combine: impl Fn(T, T) -> T + Sync + Send,
    ) -> Option<T> {
        if range.is_empty() {
            return None;
        }
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(range.len(), self.threads);
            let start = range.start;
            return (0..range.len().div_ceil(chunk))
                .into_par_iter()
                .map(|i| part(start + i * chunk..(start + (i + 1) * chunk).min(range.end)))
                .reduce_with(combine);
        }
        let _ = &combine;
        Some(part(range))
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
}

/// Particles per stream of random-walk draws: the unit of work a thread takes.
const WALK_BLOCK: usize = 4096;

/// `part(start, shapes)` over the three shape arrays (ϑ₁, ϑ₂, r) cut into
/// `threads` runs of whole walk blocks, each run starting at particle
/// `start`; one run on this thread when `threads` is 1 or without the
/// `parallel` feature.
fn for_shape_parts<F>(threads: usize, shapes: [&mut [f64]; 3], part: F)
where
    F: Fn(usize, [&mut [f64]; 3]) + Sync,
{
    #[cfg(feature = "parallel")]
    if threads > 1 {
        use rayon::prelude::*;
        let [t1, t2, r] = shapes;
        let chunk = part_len(t1.len(), threads);
        (
            t1.par_chunks_mut(chunk),
            t2.par_chunks_mut(chunk),
            r.par_chunks_mut(chunk),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (t1, t2, r))| part(i * chunk, [t1, t2, r]));
        return;
    }
    let _ = threads;
    part(0, shapes);
}

/// Particles per thread: n split evenly, in whole walk blocks, so the draws
/// do not depend on the thread count.
#[cfg(feature = "parallel")]
fn part_len(n: usize, threads: usize) -> usize {
    n.div_ceil(threads).div_ceil(WALK_BLOCK).max(1) * WALK_BLOCK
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
