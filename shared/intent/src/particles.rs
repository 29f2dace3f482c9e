//! The particle set, stored as one array per field and kept grouped by goal
//! (particles of goal k occupy `group_start[k]..group_start[k+1]`), so the
//! likelihood loops run over contiguous slices with the goal as a constant.

use crate::kernels::{self, PushSample};
use crate::params::FilterParams;
use crate::scene::{GoalPrior, Scene};
use crate::shape::Shape;
use rand::Rng;
use std::f64::consts::PI;
use std::ops::Range;

mod resample;
mod walk;

use resample::PICK_PAD;

/// The particles' own fields: shape and goal. The shapes are stored in f32:
/// half the bytes every pass moves, eight lanes per AVX2 instruction, and
/// the push loop's working precision anyway; every stored value, widened to
/// f64, keeps the shape's invariants (ϑ in [0, π), r in [r_min, 1], the
/// separation), so `shape(i)` is a valid `Shape` (`narrow_shape`).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Fields {
    pub theta1: Vec<f32>,
    pub theta2: Vec<f32>,
    pub r: Vec<f32>,
    pub goal: Vec<u16>,
}

/// The largest f32 below π: eigenvector angles are stored in [0, PI_BELOW].
pub(crate) const PI_BELOW: f32 = 3.141_592_5;

/// A shape narrowed to f32 within its invariants: the angles below π, r at
/// least r_min; None when the narrowed angles fall closer than min_sep.
pub(crate) fn narrow_shape(s: Shape, p: &FilterParams) -> Option<[f32; 3]> {
    let angle = |x: f64| {
        let y = x as f32;
        if y as f64 >= PI {
            PI_BELOW
        } else {
            y
        }
    };
    let (t1, t2) = (angle(s.theta1), angle(s.theta2));
    let r = (s.r as f32).max(r_min_f32(p)).min(1.0);
    (crate::shape::separation(t1 as f64, t2 as f64) >= p.min_sep).then_some([t1, t2, r])
}

/// The smallest f32 at or above r_min.
pub(crate) fn r_min_f32(p: &FilterParams) -> f32 {
    let r = p.r_min as f32;
    if (r as f64) < p.r_min {
        r.next_up()
    } else {
        r
    }
}

/// A draw from the shape prior, narrowed (drawn again in the rare case the
/// narrowing breaks the separation).
pub(crate) fn sample_prior_narrow<R: Rng>(rng: &mut R, p: &FilterParams) -> [f32; 3] {
    loop {
        if let Some(s) = narrow_shape(Shape::sample_prior(rng, p), p) {
            return s;
        }
    }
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

    fn set_shape(&mut self, i: usize, [t1, t2, r]: [f32; 3]) {
        self.theta1[i] = t1;
        self.theta2[i] = t2;
        self.r[i] = r;
    }
}

/// N particles over K goals, plus the scratch buffers the steps reuse so that
/// no step allocates.
#[derive(Debug, Clone)]
pub struct ParticleSet {
    pub(crate) f: Fields,
    spare: Fields,
    group_start: Vec<usize>,
    counts: Vec<usize>,
    /// Source index of each particle of the next set, grouped by goal.
    picks: Vec<usize>,
    /// Positions among the picks the floor gives to needy goals (K·m slots).
    drops: Vec<usize>,
    /// Where each goal's picks begin among the next set's picks (K + 1 entries).
    pick_start: Vec<usize>,
    /// The goal groups cut at every `WALK_BLOCK` boundary: the units the
    /// weights' running sums and the resampling copies are split into.
    segments: Vec<Segment>,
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
            f.set_shape(i, sample_prior_narrow(rng, p));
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
        let mut f = Fields::with_len(n);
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
            // Stored by this build, a shape narrows to itself.
            match narrow_shape(s, p).filter(|_| in_range) {
                Some(narrow) => f.set_shape(i, narrow),
                None => {
                    return Err(format!(
                        "particle {i} is out of range: {s:?}, goal {}",
                        goal[i]
                    ))
                }
            }
        }
        f.goal = goal;
        let mut set = Self::assemble(f, k, p.floor_m);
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
            group_start: vec![0; k + 1],
            counts: vec![0; k],
            picks: vec![0; n + PICK_PAD],
            drops: vec![0; k * floor_m],
            pick_start: vec![0; k + 1],
            segments: Vec::with_capacity(k + n / WALK_BLOCK + 1),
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
    pub(crate) fn fields(&self) -> (&[f32], &[f32], &[f32], &[u16]) {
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
            theta1: self.f.theta1[i] as f64,
            theta2: self.f.theta2[i] as f64,
            r: self.f.r[i] as f64,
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

    /// A push increment's weights: each particle's log-likelihood into
    /// `log_w` (`scale` times the sum of its cosines; `goals` holds each
    /// goal's position), the weights as running sums into `prefix` and each
    /// goal's total into `sums` (as `exp_weights`), in one pass over the
    /// particles. The weights are exp(log_w − bound), bound = scale × the
    /// samples with a direction (no cosine exceeds 1): the same up to a
    /// factor as exp(log_w − max) without a pass for the maximum, and none
    /// below e^−80 while 2·bound ≤ 80 (κ_p = 10, N_τ = 50: 4.8 for 12
    /// samples); beyond that, the maximum's way in f64.
    pub(crate) fn push_weights(
        &self,
        goals: &[[f64; 2]],
        samples: &[PushSample],
        scale: f64,
        [log_w, prefix]: [&mut [f64]; 2],
        sums: &mut [f64],
    ) {
        let directed = samples.iter().filter(|s| s.inv_speed != 0.0).count();
        let bound = scale * directed as f64;
        // The f32 weights of `kernels::push_weights` need log_w − bound ≥ −87.
        let shift = (2.0 * bound <= 80.0).then_some(bound);
        let (t1, t2, r) = (&self.f.theta1, &self.f.theta2, &self.f.r);
        self.for_segment_parts([&mut *log_w, &mut *prefix], |seg, [l, w]| {
            let p = seg.particles.clone();
            kernels::push_weights(
                [&t1[p.clone()], &t2[p.clone()], &r[p]],
                goals[seg.goal],
                samples,
                scale,
                shift,
                l,
                w,
            )
        });
        if shift.is_some() {
            self.goal_totals(prefix, sums);
        } else {
            self.exp_weights(log_w, kernels::max(log_w), prefix, sums);
        }
    }

    /// The weights exp(log_w − max) as running sums, each segment's from
    /// zero, into `prefix`, and each goal's total into `sums` (the segments'
    /// totals added in order, so any thread count gives the same bits).
    pub(crate) fn exp_weights(
        &self,
        log_w: &[f64],
        max: f64,
        prefix: &mut [f64],
        sums: &mut [f64],
    ) {
        self.for_segment_parts([&mut *prefix], |seg, [out]| {
            kernels::exp_prefix(&log_w[seg.particles.clone()], max, out)
        });
        self.goal_totals(prefix, sums);
    }

    /// `exp_weights` for weights that are one value per goal (`goal_w`).
    pub(crate) fn goal_weights(&self, goal_w: &[f64], prefix: &mut [f64], sums: &mut [f64]) {
        self.for_segment_parts([&mut *prefix], |seg, [out]| {
            let w = goal_w[seg.goal];
            for (i, o) in out.iter_mut().enumerate() {
                *o = w * (i + 1) as f64;
            }
        });
        self.goal_totals(prefix, sums);
    }

    fn goal_totals(&self, prefix: &[f64], sums: &mut [f64]) {
        sums.fill(0.0);
        for seg in &self.segments {
            sums[seg.goal] += prefix[seg.particles.end - 1];
        }
    }

    /// `part(segment, each of outs[segment])` for every segment, split over
    /// threads in whole walk blocks.
    fn for_segment_parts<const M: usize, F>(&self, outs: [&mut [f64]; M], part: F)
    where
        F: Fn(&Segment, [&mut [f64]; M]) + Sync,
    {
        let run = |start: usize, outs: [&mut [f64]; M]| {
            let end = start + outs.first().map_or(0, |o| o.len());
            let first = self.segments.partition_point(|s| s.particles.start < start);
            let mut outs = outs;
            for seg in self.segments[first..]
                .iter()
                .take_while(|s| s.particles.start < end)
            {
                let r = seg.particles.start - start..seg.particles.end - start;
                let slices = outs.each_mut().map(|o| &mut o[r.clone()]);
                part(seg, slices);
            }
        };
        #[cfg(feature = "parallel")]
        if self.threads > 1 {
            let chunk = part_len(self.len(), self.threads);
            split_outputs(0, self.len().div_ceil(chunk), chunk, outs, &run);
            return;
        }
        run(0, outs);
    }

    /// The goal groups cut at the walk blocks' boundaries.
    fn cut_segments(&mut self) {
        self.segments.clear();
        for g in 0..self.counts.len() {
            let (mut start, end) = (self.group_start[g], self.group_start[g + 1]);
            while start < end {
                let stop = ((start / WALK_BLOCK + 1) * WALK_BLOCK).min(end);
                self.segments.push(Segment {
                    particles: start..stop,
                    goal: g,
                    base: 0.0,
                    picks: 0..0,
                });
                start = stop;
            }
        }
    }
}

/// Particles per stream of random-walk draws: the unit of work a thread takes.
const WALK_BLOCK: usize = 4096;

/// The particles of one goal within one walk block.
#[derive(Debug, Clone)]
struct Segment {
    particles: Range<usize>,
    goal: usize,
    /// The weights of the segments before this one (resampling).
    base: f64,
    /// The next set's picks this segment's particles take (resampling).
    picks: Range<usize>,
}

/// `part(segments, first_slot, shapes[first_slot..])` over the segments cut
/// into `threads` parts of whole walk blocks, each part's slice of the three
/// shape arrays starting at `first_slot(its first segment)` (the first part
/// at 0); one part on this thread when `threads` is 1 or without the
/// `parallel` feature.
fn split_parts<S, F>(
    threads: usize,
    segments: &[Segment],
    first_slot: S,
    shapes: [&mut [f32]; 3],
    part: &F,
) where
    S: Fn(&Segment) -> usize + Sync,
    F: Fn(&[Segment], usize, [&mut [f32]; 3]) + Sync,
{
    #[cfg(feature = "parallel")]
    if threads > 1 && !segments.is_empty() {
        let n = segments.last().map_or(0, |s| s.particles.end);
        let chunk = part_len(n, threads);
        let parts = n.div_ceil(chunk);
        split_recursive(0, parts, chunk, segments, 0, &first_slot, shapes, part);
        return;
    }
    let _ = (threads, &first_slot);
    part(segments, 0, shapes);
}

/// Parts `lo..hi` (of `chunk` particles each) of `split_parts`, halved and
/// run side by side by rayon.
#[cfg(feature = "parallel")]
#[allow(clippy::too_many_arguments)]
fn split_recursive<S, F>(
    lo: usize,
    hi: usize,
    chunk: usize,
    segments: &[Segment],
    slot: usize,
    first_slot: &S,
    shapes: [&mut [f32]; 3],
    part: &F,
) where
    S: Fn(&Segment) -> usize + Sync,
    F: Fn(&[Segment], usize, [&mut [f32]; 3]) + Sync,
{
    if hi - lo <= 1 {
        part(segments, slot, shapes);
        return;
    }
    let mid = (lo + hi) / 2;
    let at = segments.partition_point(|s| s.particles.start < mid * chunk);
    if at == segments.len() {
        part(segments, slot, shapes);
        return;
    }
    let mid_slot = first_slot(&segments[at]);
    let [t1, t2, r] = shapes;
    let (t1a, t1b) = t1.split_at_mut(mid_slot - slot);
    let (t2a, t2b) = t2.split_at_mut(mid_slot - slot);
    let (ra, rb) = r.split_at_mut(mid_slot - slot);
    let (left, right) = segments.split_at(at);
    rayon::join(
        || split_recursive(lo, mid, chunk, left, slot, first_slot, [t1a, t2a, ra], part),
        || {
            split_recursive(
                mid,
                hi,
                chunk,
                right,
                mid_slot,
                first_slot,
                [t1b, t2b, rb],
                part,
            )
        },
    );
}

/// `part(start, shapes)` over the three shape arrays (ϑ₁, ϑ₂, r) cut into
/// `threads` runs of whole walk blocks, each run starting at particle
/// `start`; one run on this thread when `threads` is 1 or without the
/// `parallel` feature.
fn for_shape_parts<F>(threads: usize, shapes: [&mut [f32]; 3], part: F)
where
    F: Fn(usize, [&mut [f32]; 3]) + Sync,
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

/// `run(first particle, outs[part])` for parts `lo..hi` of `chunk`
/// particles, halved and run side by side by rayon.
#[cfg(feature = "parallel")]
fn split_outputs<const M: usize, F>(
    lo: usize,
    hi: usize,
    chunk: usize,
    outs: [&mut [f64]; M],
    run: &F,
) where
    F: Fn(usize, [&mut [f64]; M]) + Sync,
{
    if hi - lo <= 1 {
        run(lo * chunk, outs);
        return;
    }
    let mid = (lo + hi) / 2;
    let mut outs = outs;
    let mut right: [&mut [f64]; M] = std::array::from_fn(|_| &mut [][..]);
    let left: [&mut [f64]; M] = std::array::from_fn(|i| {
        let o = std::mem::take(&mut outs[i]);
        let (a, b) = o.split_at_mut((mid - lo) * chunk);
        right[i] = b;
        a
    });
    rayon::join(
        || split_outputs(lo, mid, chunk, left, run),
        || split_outputs(mid, hi, chunk, right, run),
    );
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
