//! Systematic resampling and the floor of m particles per goal.

use super::{for_shape_parts, ParticleSet};
use crate::params::FilterParams;
use crate::shape::Shape;
use rand::Rng;
use std::ops::Range;

/// Spare slots at the end of `picks` for resampling's unconditional writes.
pub(super) const PICK_PAD: usize = 4;

impl ParticleSet {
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
        // fill picks[C_{j−1}..C_j].
        let n = self.len();
        let k = self.counts.len();
        let targets = Targets {
            scale: n as f64 / total,
            u: rng.random(),
            top: n as f64,
        };
        let groups = &self.group_start[..=k];
        let (picks, pick_start) = (&mut self.picks[..], &mut self.pick_start[..=k]);
        let whole = Part {
            particles: 0..n,
            cum: 0.0,
            prev: 0,
        };
        let prev = match split_point(groups, self.threads) {
            Some(h) => {
                // The second part starts from the running sum and the count
                // the first will end with: the same block sums in the same
                // order (additions only, no stores), so every bit is the one
                // a single thread gets.
                let mut cum = 0.0;
                for g in 0..k {
                    for block in blocks(groups[g]..groups[g + 1], 0..h) {
                        cum = block_total(cum, &weights[block]);
                    }
                }
                let at = targets.up_to(cum) as usize;
                // Group ends up to h are the first part's to write, the rest
                // the second's.
                let first_b = groups.partition_point(|&s| s <= h);
                let (picks_a, picks_b) = picks.split_at_mut(at);
                let (starts_a, starts_b) = pick_start.split_at_mut(first_b);
                let a = Part {
                    particles: 0..h,
                    ..whole.clone()
                };
                let b = Part {
                    particles: h..n,
                    cum,
                    prev: at,
                };
                let (_, end) = join(
                    || a.fill(groups, weights, &targets, (picks_a, 0), (starts_a, 0)),
                    || {
                        b.fill(
                            groups,
                            weights,
                            &targets,
                            (picks_b, at),
                            (starts_b, first_b),
                        )
                    },
                );
                end
            }
            None => whole.fill(groups, weights, &targets, (picks, 0), (pick_start, 0)),
        };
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
    pub(super) fn rebuild<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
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
                    self.runs[runs] = PickRun {
                        out,
                        picks: pos..run_end,
                    };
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
                        [
                            &mut t1[slots.clone()],
                            &mut t2[slots.clone()],
                            &mut r[slots],
                        ],
                        [&src.theta1, &src.theta2, &src.r],
                        &picks[from..from + (b - a)],
                    );
                }
            }
        };
        let shapes = [&mut dst.theta1[..], &mut dst.theta2[..], &mut dst.r[..]];
        for_shape_parts(self.threads, shapes, part);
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

/// Particles per block of the running sum: blocks start at each goal's
/// first particle and every BLOCK after it, whatever the thread count.
const BLOCK: usize = 256;

/// Fewer particles than this are resampled on one thread: below it the
/// hand-over costs more than the second thread saves.
#[cfg(feature = "parallel")]
const SPLIT_MIN: usize = 16_384;

/// Where a second thread takes over the running sums: the block boundary at
/// or before the middle; none on one thread or for a small set.
fn split_point(groups: &[usize], threads: usize) -> Option<usize> {
    #[cfg(feature = "parallel")]
    {
        let n = *groups.last().expect("group bounds");
        if threads > 1 && n >= SPLIT_MIN {
            let half = n / 2;
            // groups[g] <= half < groups[g + 1]: the goal holding the middle.
            let g = groups.partition_point(|&s| s <= half) - 1;
            let h = groups[g] + (half - groups[g]) / BLOCK * BLOCK;
            return (h > 0).then_some(h);
        }
    }
    let _ = (groups, threads);
    None
}

#[cfg(feature = "parallel")]
use rayon::join;

#[cfg(not(feature = "parallel"))]
fn join<A: FnOnce() -> RA, B: FnOnce() -> RB, RA, RB>(a: A, b: B) -> (RA, RB) {
    (a(), b())
}

/// The blocks of `group` that lie in `part` (which starts at a block
/// boundary of the group, or before it).
fn blocks(group: Range<usize>, part: Range<usize>) -> impl Iterator<Item = Range<usize>> {
    let end = group.end.min(part.end);
    (group.start.max(part.start)..end)
        .step_by(BLOCK)
        .map(move |s| s..(s + BLOCK).min(end))
}

/// C_j from cum_j: the targets up to a running sum.
struct Targets {
    scale: f64,
    u: f64,
    top: f64,
}

impl Targets {
    fn counts(&self, sums: &[f64], out: &mut [u32]) {
        targets_up_to(sums, self.scale, self.u, self.top, out)
    }

    fn up_to(&self, cum: f64) -> u32 {
        let mut c = [0];
        targets_up_to_generic(&[cum], self.scale, self.u, self.top, &mut c);
        c[0]
    }
}

/// A run of particles to resample, from a block boundary, with the running
/// sum and the count of targets before its first particle.
#[derive(Clone)]
struct Part {
    particles: Range<usize>,
    cum: f64,
    prev: usize,
}

impl Part {
    /// Each particle's copies into `picks` (a slice holding slots `at..`),
    /// and pick_start[g + 1] for each goal g whose end `starts` holds (a
    /// slice of pick_start from index `first`). Returns the count of
    /// targets after the last particle.
    fn fill(
        self,
        groups: &[usize],
        weights: &[f64],
        targets: &Targets,
        (picks, at): (&mut [usize], usize),
        (starts, first): (&mut [usize], usize),
    ) -> usize {
        let (mut cum, mut prev) = (self.cum, self.prev);
        let (mut sums, mut counts) = ([0.0f64; BLOCK], [0u32; BLOCK]);
        // Branch-free while there is room: four slots are written whatever
        // the count (the next particle overwrites the excess; picks has four
        // spare slots at the end), a loop only beyond four. At the end of a
        // first part's slice, only the particle's own slots.
        let room = at + picks.len();
        for g in 0..groups.len() - 1 {
            for block in blocks(groups[g]..groups[g + 1], self.particles.clone()) {
                let len = block.len();
                // The running sum...
                cum = running_sum(cum, &weights[block.clone()], &mut sums[..len]);
                // ...C_j for the block, eight lanes at a time...
                targets.counts(&sums[..len], &mut counts[..len]);
                // ...and each particle's copies.
                for (j, &c) in block.zip(&counts[..len]) {
                    let c = c as usize;
                    if prev + PICK_PAD <= room {
                        picks[prev - at..prev - at + PICK_PAD].fill(j);
                        if c > prev + PICK_PAD {
                            picks[prev + PICK_PAD - at..c - at].fill(j);
                        }
                    } else if c.min(room) > prev {
                        // (Capped: the counts only rise, unless a weight
                        // was not a number.)
                        picks[prev - at..c.min(room) - at].fill(j);
                    }
                    prev = prev.max(c);
                }
            }
            if let Some(start) = (g + 1).checked_sub(first).and_then(|i| starts.get_mut(i)) {
                *start = prev;
            }
        }
        prev
    }
}

/// The last running sum `running_sum` returns for the block, without the
/// sums: the same additions in the same order.
fn block_total(base: f64, w: &[f64]) -> f64 {
    let n = w.len();
    let q = n / 4;
    let mut acc = [0.0f64; 4];
    for i in 0..q {
        for (k, a) in acc.iter_mut().enumerate() {
            *a += w[k * q + i];
        }
    }
    for &x in &w[4 * q..] {
        acc[3] += x;
    }
    acc.iter().fold(base, |offset, &total| offset + total)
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
        let x = if x > top {
            top
        } else if x > 0.0 {
            x
        } else {
            0.0
        };
        // SAFETY: x is in [0, top] (a NaN fails both tests and is 0) and
        // top = n fits an i32, so the unchecked truncation is exact; unlike
        // `as`, it needs no saturation and vectorises.
        *o = unsafe { x.to_int_unchecked::<i32>() } as u32;
    }
}

/// A run of consecutive picks copied to the next set from slot `out` on.
#[derive(Debug, Clone, Default)]
pub(super) struct PickRun {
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
                assert!(
                    (sums[i] - serial).abs() < 1e-12,
                    "n {n}, i {i}: {} vs {serial}",
                    sums[i]
                );
            }
            assert!(
                (last - serial).abs() < 1e-12,
                "n {n}: total {last} vs {serial}"
            );
        }
    }
}
