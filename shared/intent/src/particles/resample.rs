//! Systematic resampling and the floor of m particles per goal.
//!
//! A step's weights arrive as running sums, each segment (a goal's particles
//! within one block, see `Segment`) summed from zero, so every segment knows
//! where its targets begin before any is copied: the pass that turns the
//! sums into counts also writes the copies, one segment at a time, in
//! parallel when the step is split over threads, with the same bits.

use super::{split_parts, ParticleSet, Segment};
use crate::params::FilterParams;
use rand::Rng;
use std::ops::Range;

/// Spare slots at the end of `picks` for the initial gather's writes.
pub(super) const PICK_PAD: usize = 4;

/// Particles per chunk of the copy pass (its targets stay in L1).
const CHUNK: usize = 256;

impl ParticleSet {
    /// Systematic resampling by the weights whose running sums are in
    /// `prefix` (each segment's from zero: `exp_weights`), then the floor.
    pub(crate) fn resample<R: Rng>(&mut self, rng: &mut R, prefix: &[f64], p: &FilterParams) {
        // Target m sits at (u + m)·total/n; particle j takes the targets in
        // (cum_{j−1}, cum_j], so the targets up to it number
        // C_j = ⌊cum_j·n/total − u⌋ + 1 (clamped to 0..=n), and its copies
        // are picks C_{j−1}..C_j of the next set. cum_j is its segment's
        // base (the totals of the segments before) plus its running sum.
        let n = self.len();
        let k = self.counts.len();
        let u: f64 = rng.random();
        let mut base = 0.0;
        for seg in self.segments.iter_mut() {
            seg.base = base;
            base += prefix[seg.particles.end - 1];
        }
        let scale = n as f64 / base;
        let top = n as f64;
        let mut prev = 0;
        for seg in self.segments.iter_mut() {
            let c = targets_at(seg.base + prefix[seg.particles.end - 1], scale, u, top);
            seg.picks = prev..c.max(prev);
            prev = seg.picks.end;
        }
        // Rounding can leave the last targets past cum_{n−1}: the last particle's.
        if let Some(last) = self.segments.last_mut() {
            last.picks.end = n;
        }
        self.pick_start.fill(0);
        for seg in &self.segments {
            self.pick_start[seg.goal + 1] = seg.picks.end;
        }
        for g in 0..k {
            // A goal without particles has no picks.
            self.pick_start[g + 1] = self.pick_start[g + 1].max(self.pick_start[g]);
            self.counts[g] = self.pick_start[g + 1] - self.pick_start[g];
        }
        let drops = self.choose_drops(rng, p);
        self.place_groups();
        let drops = &self.drops[..drops];

        // The copies, a part of whole segments per thread. Pick q lands in
        // slot q − (drops before q) + (fresh slots of the goals before its own).
        let mut fresh_before = [0usize; crate::scene::MAX_GOALS];
        for g in 1..k {
            fresh_before[g] = fresh_before[g - 1] + self.fresh[g - 1];
        }
        let slot_of =
            |q: usize, goal: usize| q - drops.partition_point(|&d| d < q) + fresh_before[goal];
        let (src, dst, segments) = (&self.f, &mut self.spare, &self.segments);
        let targets = Targets {
            prefix,
            scale,
            u,
            drops,
        };
        let copy = |segs: &[Segment], first_slot: usize, [t1, t2, r]: [&mut [f32]; 3]| {
            for seg in segs {
                let shift = slot_of(seg.picks.start, seg.goal) as isize
                    - seg.picks.start as isize
                    - first_slot as isize;
                copy_segment(
                    seg,
                    &targets,
                    [&src.theta1, &src.theta2, &src.r],
                    [&mut *t1, &mut *t2, &mut *r],
                    shift,
                );
            }
        };
        let shapes = [&mut dst.theta1[..], &mut dst.theta2[..], &mut dst.r[..]];
        split_parts(
            self.threads,
            segments,
            |seg| slot_of(seg.picks.start, seg.goal),
            shapes,
            &copy,
        );
        self.finish_rebuild(rng, p);
    }

    /// Build the next set from `picks` (grouped by goal), keeping the floor:
    /// every goal with fewer than m picks takes picks, chosen at random, from
    /// whichever goal holds the most, and gives them fresh prior shapes. The
    /// new set is written grouped by goal in one pass. (The initial set's
    /// path; a step's resampling copies without `picks`.)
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
        let drops = self.choose_drops(rng, p);
        self.place_groups();
        let drops = &self.drops[..drops];
        // Each goal's picks, less the dropped ones, then its fresh particles.
        let mut out = 0;
        let mut next_drop = drops.iter().copied().peekable();
        let (src, dst) = (&self.f, &mut self.spare);
        for g in 0..k {
            for pos in self.pick_start[g]..self.pick_start[g + 1] {
                if next_drop.next_if(|&d| d == pos).is_some() {
                    continue;
                }
                let i = self.picks[pos];
                dst.theta1[out] = src.theta1[i];
                dst.theta2[out] = src.theta2[i];
                dst.r[out] = src.r[i];
                out += 1;
            }
            out += self.fresh[g];
        }
        debug_assert_eq!(out, n);
        self.finish_rebuild(rng, p);
    }

    /// The floor's donations: positions in the picks (`pick_start`, `counts`
    /// per goal) given up to goals with fewer than m, sorted, in
    /// `drops[..returned]`; `counts` and `fresh` become the next set's.
    fn choose_drops<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) -> usize {
        let k = self.counts.len();
        self.fresh.fill(0);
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
        self.drops[..drops].sort_unstable();
        drops
    }

    /// The next set's groups from `counts`.
    fn place_groups(&mut self) {
        let k = self.counts.len();
        let mut start = 0;
        for g in 0..k {
            self.group_start[g] = start;
            start += self.counts[g];
        }
        self.group_start[k] = start;
        debug_assert_eq!(start, self.len());
    }

    /// The fresh particles from the shape prior, the goals, and the new set
    /// in place.
    fn finish_rebuild<R: Rng>(&mut self, rng: &mut R, p: &FilterParams) {
        let k = self.counts.len();
        let dst = &mut self.spare;
        for g in 0..k {
            let fresh = self.group_start[g + 1] - self.fresh[g]..self.group_start[g + 1];
            for i in fresh {
                dst.set_shape(i, super::sample_prior_narrow(rng, p));
            }
            dst.goal[self.group_start[g]..self.group_start[g + 1]].fill(g as u16);
        }
        std::mem::swap(&mut self.f, &mut self.spare);
        self.cut_segments();
    }
}

/// C = ⌊cum·scale − u⌋ + 1 clamped to [0, top] (truncation of the clamped
/// value is ⌊·⌋: no libm floor call).
#[inline(always)]
fn targets_at(cum: f64, scale: f64, u: f64, top: f64) -> usize {
    let x = cum * scale - u + 1.0;
    let x = if x > top {
        top
    } else if x > 0.0 {
        x
    } else {
        0.0
    };
    x as i32 as usize
}

/// What every segment's copies share: the weights' running sums, the
/// targets' scale (N/total) and offset u, and the dropped picks.
struct Targets<'a> {
    prefix: &'a [f64],
    scale: f64,
    u: f64,
    drops: &'a [usize],
}

/// One segment's copies: particle j of the segment takes picks
/// C_{j−1}..C_j, pick q going to slot q + shift (less one per dropped pick
/// passed) of `dst`.
fn copy_segment(seg: &Segment, t: &Targets, src: [&[f32]; 3], dst: [&mut [f32]; 3], shift: isize) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { copy_segment_avx2(seg, t, src, dst, shift) };
        }
    }
    copy_segment_generic(seg, t, src, dst, shift)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn copy_segment_avx2(
    seg: &Segment,
    t: &Targets,
    src: [&[f32]; 3],
    dst: [&mut [f32]; 3],
    shift: isize,
) {
    copy_segment_generic(seg, t, src, dst, shift)
}

#[inline(always)]
fn copy_segment_generic(
    seg: &Segment,
    t: &Targets,
    [s1, s2, s3]: [&[f32]; 3],
    [d1, d2, d3]: [&mut [f32]; 3],
    shift: isize,
) {
    let (prefix, scale, u, drops) = (&t.prefix[seg.particles.clone()], t.scale, t.u, t.drops);
    let Range { start: lo, end: hi } = seg.picks.clone();
    let mut next_drop = drops.partition_point(|&d| d < lo);
    let mut drop_at = drops.get(next_drop).copied().unwrap_or(usize::MAX);
    let len = d1.len();
    let mut counts = [0u32; CHUNK];
    let mut prev = lo;
    // The slot pick `prev` goes to.
    let mut slot = (lo as isize + shift) as usize;
    let mut start = 0;
    while start < prefix.len() {
        let end = (start + CHUNK).min(prefix.len());
        let counts = &mut counts[..end - start];
        chunk_targets(&prefix[start..end], seg.base, scale, u, [lo, hi], counts);
        if end == prefix.len() {
            // The segment's last particle takes every pick up to its end.
            counts[end - start - 1] = hi as u32;
        }
        let first = seg.particles.start + start;
        for (j, &c) in (first..).zip(counts.iter()) {
            let c = c as usize;
            let (v1, v2, v3) = (s1[j], s2[j], s3[j]);
            if c - prev <= 4 && c <= drop_at && slot + 4 <= len {
                // Four copies whatever the count (none included): the next
                // particle, or a fresh one, overwrites the excess.
                d1[slot..slot + 4].fill(v1);
                d2[slot..slot + 4].fill(v2);
                d3[slot..slot + 4].fill(v3);
                slot += c - prev;
            } else {
                for q in prev..c {
                    if q == drop_at {
                        // This pick went to a goal below the floor.
                        next_drop += 1;
                        drop_at = drops.get(next_drop).copied().unwrap_or(usize::MAX);
                        continue;
                    }
                    d1[slot] = v1;
                    d2[slot] = v2;
                    d3[slot] = v3;
                    slot += 1;
                }
            }
            prev = c;
        }
        start = end;
    }
}

/// C_j = ⌊(base + sum_j)·scale − u⌋ + 1 clamped to the segment's picks
/// `lo..=hi`, for a chunk of running sums (four lanes at a time).
#[inline(always)]
fn chunk_targets(
    sums: &[f64],
    base: f64,
    scale: f64,
    u: f64,
    [lo, hi]: [usize; 2],
    out: &mut [u32],
) {
    let (lo, hi) = (lo as f64, hi as f64);
    for (o, &sum) in out.iter_mut().zip(sums) {
        let x = (base + sum) * scale - u + 1.0;
        let x = if x > hi {
            hi
        } else if x > lo {
            x
        } else {
            lo
        };
        // SAFETY: x is in [lo, hi] ⊂ [0, n], and n < 2³¹ particles; truncation is ⌊·⌋.
        *o = unsafe { x.to_int_unchecked::<i32>() } as u32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_count_the_picks_at_or_below_a_running_sum() {
        // Four equal weights, u = 0.5: targets at 0.5, 1.5, 2.5, 3.5.
        let c: Vec<usize> = (1..=4)
            .map(|j| targets_at(j as f64, 1.0, 0.5, 4.0))
            .collect();
        assert_eq!(c, [1, 2, 3, 4]);
        assert_eq!(targets_at(0.0, 1.0, 0.5, 4.0), 0);
        assert_eq!(targets_at(9.0, 1.0, 0.5, 4.0), 4);
    }
}
