//! The particle set, stored as one array per field and kept grouped by goal
//! (particles of goal k occupy `group_start[k]..group_start[k+1]`), so the
//! likelihood loops run over contiguous slices with the goal as a constant.

use crate::kernels::{self, Matrices, PushSample};
use crate::params::FilterParams;
use crate::scene::{GoalPrior, Scene};
use crate::shape::Shape;
use crate::normals::{self, NormalStream};
use rand::Rng;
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
    pub(crate) fn exp_weights(&self, log_w: &[f64], max: f64, weights: &mut [f64], sums: &mut [f64]) {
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
        // One draw of the filter's generator keys every normal of this step;
        // each block of particles has its own streams (see `normals`), drawn
        // a pass at a time into buffers that stay in L1.
        let key: u64 = rng.random();
        let walk = |first_block: usize, [t1, t2, r]: [&mut [f64]; 3]| {
            let mut z = [[0.0; normals::PASS]; 3];
            for (b, range) in blocks(t1.len()).enumerate() {
                let block = 3 * (first_block + b) as u64;
                let mut streams = [(0, sigma_theta), (1, sigma_theta), (2, sigma_r)]
                    .map(|(i, sigma)| NormalStream::new(normals::block_seed(key, block + i), sigma));
                let mut start = range.start;
                while start < range.end {
                    let end = (start + normals::PASS).min(range.end);
                    let len = end - start;
                    for (stream, z) in streams.iter_mut().zip(z.iter_mut()) {
                        stream.fill(&mut z[..len]);
                    }
                    let [z1, z2, zr] = &mut z;
                    // |z| ≤ 5.8: only a huge σ_ϑ can step π or more; fold such
                    // steps to (−π, π), so one wrap in the walk suffices.
                    if sigma_theta * 5.8 >= PI {
                        kernels::fold_steps(&mut z1[..len]);
                        kernels::fold_steps(&mut z2[..len]);
                    }
                    kernels::random_walk_shapes(
                        [&mut t1[start..end], &mut t2[start..end], &mut r[start..end]],
                        [&z1[..len], &z2[..len], &zr[..len]],
                        p.r_min,
                        p.min_sep,
                    );
                    start = end;
                }
            }
        };
        let (t1, t2, r) = (&mut self.f.theta1, &mut self.f.theta2, &mut self.f.r);
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(t1.len(), self.threads);
            (
                t1.par_chunks_mut(chunk),
                t2.par_chunks_mut(chunk),
                r.par_chunks_mut(chunk),
            )
                .into_par_iter()
                .enumerate()
                .for_each(|(i, (t1, t2, r))| walk(i * chunk / WALK_BLOCK, [t1, t2, r]));
            self.matrices.current = false;
            return;
        }
        walk(0, [t1, t2, r]);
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
        // Target m sits at (u + m)·total/n; particle j takes the targets in
        // (cum_{j−1}, cum_j], so the targets up to it number
        // C_j = ⌊cum_j·n/total − u⌋ + 1 (clamped to 0..=n), and its copies
        // fill picks[C_{j−1}..C_j]. Branch-free: four slots are written
        // whatever the count (the next particle overwrites the excess; picks
        // has four spare slots at the end), a loop only beyond four.
        let n = self.len();
        let k = self.counts.len();
        let scale = n as f64 / total;
        let u: f64 = rng.random();
        const BLOCK: usize = 256;
        let top = n as f64;
        let (mut cum, mut prev) = (0.0, 0usize);
        let (mut sums, mut counts) = ([0.0f64; BLOCK], [0u32; BLOCK]);
        let picks = &mut self.picks;
        for g in 0..k {
            let range = self.group_start[g]..self.group_start[g + 1];
            let mut start = range.start;
            while start < range.end {
                let end = (start + BLOCK).min(range.end);
                let len = end - start;
                // The running sum...
                cum = running_sum(cum, &weights[start..end], &mut sums[..len]);
                // ...C_j for the block, eight lanes at a time...
                targets_up_to(&sums[..len], scale, u, top, &mut counts[..len]);
                // ...and each particle's copies.
                for (j, &c) in (start..end).zip(&counts[..len]) {
                    let c = c as usize;
                    picks[prev..prev + PICK_PAD].fill(j);
                    if c > prev + PICK_PAD {
                        picks[prev + PICK_PAD..c].fill(j);
                    }
                    prev = prev.max(c);
                }
                start = end;
            }
            self.pick_start[g + 1] = prev;
        }
        // Rounding can leave the last targets past cum_{n−1}: the last particle's.
        if prev < n {
            picks[prev..n].fill(n - 1);
            let last = self.f.goal[n - 1] as usize;
            self.pick_start[last + 1..].fill(n);
        }
        self.pick_start[0] = 0;
        for g in 0..k {
            self.counts[g] = self.pick_start[g + 1] - self.pick_start[g];
        }
        // Picks from goal-grouped particles are grouped by goal too.
        self.rebuild_counted(rng, p);
    }

    /// Build the next set from `picks` (grouped by goal), keeping the floor:
    /// every goal with fewer than m picks takes picks, chosen at random, from
    /// whichever goal holds the most, and gives them fresh prior shapes. The
    /// new set is written grouped by goal in one pass.
    fn rebuild<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
        let k = self.counts.len();
        let n = self.len();
        self.counts.fill(0);
        for &i in &self.picks[..n] {
            self.counts[self.f.goal[i] as usize] += 1;
        }
        let mut start = 0;
        for g in 0..k {
            self.pick_start[g] = start;
            start += self.counts[g];
        }
        self.pick_start[k] = start;
        self.rebuild_counted(rng, p);
    }

    /// `rebuild` with `counts` and `pick_start` already taken from `picks`.
    fn rebuild_counted<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
        let k = self.counts.len();
        self.fresh.fill(0);
        // Positions in `picks` given up by donors, at most m per needy goal.
        let mut drops = 0;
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
                    if !self.drops[..drops].contains(&pos) {
                        break pos;
                    }
                };
                self.drops[drops] = pos;
                drops += 1;
                self.counts[donor] -= 1;
                self.counts[needy] += 1;
                self.fresh[needy] += 1;
            }
        }
        let drops = &mut self.drops[..drops];
        drops.sort_unstable();

        // Each goal's picks, less the dropped ones, as runs of consecutive
        // picks, then its fresh particles from the shape prior.
        let mut out = 0;
        let mut runs = 0;
        let mut next_drop = drops.iter().copied().peekable();
        for g in 0..k {
            self.group_start[g] = out;
            let end = self.pick_start[g + 1];
            let mut pos = self.pick_start[g];
            while pos < end {
                let run_end = next_drop.next_if(|&d| d < end).unwrap_or(end);
                if run_end > pos {
                    self.runs[runs] = PickRun { out, picks: pos..run_end };
                    runs += 1;
                    out += run_end - pos;
                }
                pos = run_end + 1;
            }
            out += self.fresh[g];
        }
        self.group_start[k] = out;
        debug_assert_eq!(out, self.len());
        let runs = &self.runs[..runs];
        let (src, dst, picks) = (&self.f, &mut self.spare, &self.picks);
        let part = |start: usize, [t1, t2, r]: [&mut [f64]; 3]| {
            let end = start + t1.len();
            for run in runs {
                let (a, b) = (run.out.max(start), (run.out + run.picks.len()).min(end));
                if a < b {
                    let from = run.picks.start + (a - run.out);
                    let slots = a - start..b - start;
                    gather(
                        [&mut t1[slots.clone()], &mut t2[slots.clone()], &mut r[slots]],
                        [&src.theta1, &src.theta2, &src.r],
                        &picks[from..from + (b - a)],
                    );
                }
            }
        };
        let (t1, t2, r) = (&mut dst.theta1, &mut dst.theta2, &mut dst.r);
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            use rayon::prelude::*;
            let chunk = part_len(t1.len(), self.threads);
            (t1.par_chunks_mut(chunk), t2.par_chunks_mut(chunk), r.par_chunks_mut(chunk))
                .into_par_iter()
                .enumerate()
                .for_each(|(i, (t1, t2, r))| part(i * chunk, [t1, t2, r]));
        } else {
            part(0, [t1, t2, r]);
        }
        #[cfg(not(feature = "parallel"))]
        part(0, [t1, t2, r]);
        for g in 0..k {
            let fresh = self.group_start[g + 1] - self.fresh[g]..self.group_start[g + 1];
            for i in fresh {
                dst.set_shape(i, Shape::sample_prior(rng, p));
            }
            dst.goal[self.group_start[g]..self.group_start[g + 1]].fill(g as u16);
        }
        std::mem::swap(&mut self.f, &mut self.spare);
        self.matrices.current = false;
    }
}

/// sums[i] = base + w[0] + … + w[i]; returns the last (base if empty). Four
/// quarters of the block are summed side by side (four dependency chains
/// instead of one), then each is offset by the quarters before it.
fn running_sum(base: f64, w: &[f64], sums: &mut [f64]) -> f64 {
    let n = w.len();
    let q = n / 4;
    let mut acc = [0.0f64; 4];
    for i in 0..q {
        for (k, a) in acc.iter_mut().enumerate() {
            *a += w[k * q + i];
            sums[k * q + i] = *a;
        }
    }
    // The tail beyond four whole quarters continues the last one.
    for i in 4 * q..n {
        acc[3] += w[i];
        sums[i] = acc[3];
    }
    let mut offset = base;
    for (k, &total) in acc.iter().enumerate() {
        let end = if k == 3 { n } else { (k + 1) * q };
        for s in &mut sums[k * q..end] {
            *s += offset;
        }
        offset += total;
    }
    offset
}

/// C_j = ⌊cum_j·scale − u⌋ + 1 clamped to [0, top], for each running sum.
fn targets_up_to(sums: &[f64], scale: f64, u: f64, top: f64, out: &mut [u32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { targets_up_to_avx2(sums, scale, u, top, out) };
        }
    }
    targets_up_to_generic(sums, scale, u, top, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn targets_up_to_avx2(sums: &[f64], scale: f64, u: f64, top: f64, out: &mut [u32]) {
    targets_up_to_generic(sums, scale, u, top, out)
}

#[inline(always)]
fn targets_up_to_generic(sums: &[f64], scale: f64, u: f64, top: f64, out: &mut [u32]) {
    for (o, &cum) in out.iter_mut().zip(sums) {
        // Truncation of the clamped value is ⌊·⌋ (no libm floor call).
        let x = cum * scale - u + 1.0;
        let x = if x > top { top } else if x > 0.0 { x } else { 0.0 };
        *o = x as i32 as u32;
    }
}

/// A run of consecutive picks copied to the next set from slot `out` on.
#[derive(Debug, Clone, Default)]
struct PickRun {
    out: usize,
    picks: Range<usize>,
}

/// dst[f][i] = src[f][picks[i]] for the three shape fields, in one pass.
fn gather([d1, d2, d3]: [&mut [f64]; 3], [s1, s2, s3]: [&[f64]; 3], picks: &[usize]) {
    let n = picks.len();
    let (d1, d2, d3) = (&mut d1[..n], &mut d2[..n], &mut d3[..n]);
    for (m, &i) in picks.iter().enumerate() {
        d1[m] = s1[i];
        d2[m] = s2[i];
        d3[m] = s3[i];
    }
}

/// Particles per stream of random-walk draws: the unit of work a thread takes.
const WALK_BLOCK: usize = 4096;

/// The blocks of `WALK_BLOCK` particles covering 0..n.
fn blocks(n: usize) -> impl Iterator<Item = Range<usize>> {
    (0..n.div_ceil(WALK_BLOCK)).map(move |b| b * WALK_BLOCK..((b + 1) * WALK_BLOCK).min(n))
}

/// Particles per thread: n split evenly, in whole walk blocks, so the draws
/// do not depend on the thread count.
#[cfg(feature = "parallel")]
fn part_len(n: usize, threads: usize) -> usize {
    n.div_ceil(threads).div_ceil(WALK_BLOCK).max(1) * WALK_BLOCK
}

/// Spare slots at the end of `picks` for resampling's unconditional writes.
const PICK_PAD: usize = 4;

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
    fn running_sums_by_quarters_match_the_serial_sum() {
        for n in (0..20).chain([255, 256, 257]) {
            let w: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 + 0.5) / 7.0).collect();
            let mut sums = vec![0.0; n];
            let last = running_sum(2.5, &w, &mut sums);
            let mut serial = 2.5;
            for i in 0..n {
                serial += w[i];
                assert!((sums[i] - serial).abs() < 1e-12, "n {n}, i {i}: {} vs {serial}", sums[i]);
            }
            assert!((last - serial).abs() < 1e-12, "n {n}: total {last} vs {serial}");
        }
    }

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
