//! The per-particle loops, written branch-free over plain slices so they
//! vectorize, and compiled twice: for the baseline target and, where the CPU
//! has it, for AVX2. No fused multiply-add is used, so both give the same bits.

use crate::fastmath::{exp_f32_unit_range, exp_nonpositive};

/// Speeds below this (m/s) give no direction: the sample contributes 0.
pub const MIN_SPEED: f64 = 1e-6;

/// Largest position or velocity component accepted as evidence (m, m/s): far
/// beyond any lab, and it keeps the push kernel's squared speeds in f32 range.
pub const MAX_COMPONENT: f64 = 1e6;

/// Pick the widest instruction set this CPU has, once per call (the check is cached by std).
macro_rules! dispatch {
    ($generic:ident, $avx2:ident ( $($arg:expr),* )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { $avx2($($arg),*) };
            }
        }
        $generic($($arg),*)
    }};
}

/// One push sample, prepared once per increment.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PushSample {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    /// 1/|v|; the sample is skipped when |v| < MIN_SPEED.
    pub inv_speed: f64,
}

/// A push increment's weights over a run of particles that all share goal
/// `goal`: log_w[n] = scale · Σₜ cos(ẋₜ, Aₙ(xₜ − g)) and, when `shift` is
/// given, the running sums of exp(min(log_w − shift, 0)) from zero into
/// `prefix` (`prefix_in_place`), in one pass: A is built from the shapes and
/// used a chunk at a time while it is in L1, never stored.
///
/// The cosines are computed in f32, eight lanes per AVX2 instruction instead
/// of four: three times faster on the Zen-class CPUs HINT runs on, where f64
/// square roots and divisions are slow. (A reciprocal square root by
/// Newton's method, multiplications only, for one sample in three so that
/// the divider and the multipliers work at once, measured 1.2× slower per
/// sample here: the loop is bound by its instruction count, not the
/// divider.) Each
/// cosine is good to ~1e-6 (a few 1e-6 for the stiffest shapes, r = r_min
/// with eigenvectors at min_sep), so an increment's log-likelihood ((κ_p/N_τ)·Σ
/// cos, ~0.2 for 12 samples) is good to ~1e-6 — far below anything a push
/// can tell apart. The sums over samples and everything downstream stay
/// f64; ς uses the exact f64 path. IEEE f32 arithmetic, square root and
/// division are correctly rounded and no fused multiply-add is used, so every
/// CPU gives the same bits.
pub fn push_weights(
    shapes: [&[f32]; 3],
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    shift: Option<f64>,
    log_w: &mut [f64],
    prefix: &mut [f64],
) {
    dispatch!(
        push_weights_generic,
        push_weights_avx2(shapes, goal, samples, scale, shift, log_w, prefix)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn push_weights_avx2(
    shapes: [&[f32]; 3],
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    shift: Option<f64>,
    log_w: &mut [f64],
    prefix: &mut [f64],
) {
    push_weights_generic(shapes, goal, samples, scale, shift, log_w, prefix)
}

/// A push sample relative to one goal, in the push loop's f32: x − g and
/// the observed direction as a unit vector.
#[derive(Debug, Clone, Copy, Default)]
struct GoalSample {
    dx: f32,
    dy: f32,
    ux: f32,
    uy: f32,
}

/// Samples a pass of the push loop takes at once.
const SAMPLE_BATCH: usize = 48;

#[inline(always)]
fn push_weights_generic(
    [theta1, theta2, r]: [&[f32]; 3],
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    shift: Option<f64>,
    log_w: &mut [f64],
    prefix: &mut [f64],
) {
    // Chunks of particles small enough to stay in L1 while every sample
    // visits them: one pass over the particle arrays instead of one per sample.
    const CHUNK: usize = 256;
    let n = log_w.len();
    let (theta1, theta2, r) = (&theta1[..n], &theta2[..n], &r[..n]);
    let mut a = [[0.0f32; CHUNK]; 4];
    let mut acc = [0.0f32; CHUNK];
    let mut batch = [GoalSample::default(); SAMPLE_BATCH];
    let mut base = 0.0;
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        let len = end - start;
        {
            let [a11, a12, a21, a22] = &mut a;
            lds_chunk(
                [&theta1[start..end], &theta2[start..end], &r[start..end]],
                [
                    &mut a11[..len],
                    &mut a12[..len],
                    &mut a21[..len],
                    &mut a22[..len],
                ],
            );
        }
        let acc = &mut acc[..len];
        acc.fill(0.0);
        for group in samples.chunks(SAMPLE_BATCH) {
            let mut m = 0;
            for s in group.iter().filter(|s| s.inv_speed != 0.0) {
                batch[m] = GoalSample {
                    dx: (s.x - goal[0]) as f32,
                    dy: (s.y - goal[1]) as f32,
                    ux: (s.vx * s.inv_speed) as f32,
                    uy: (s.vy * s.inv_speed) as f32,
                };
                m += 1;
            }
            // Three samples per visit of the chunk: A is loaded once for them.
            let triples = batch[..m].chunks_exact(3);
            let rest = triples.remainder();
            for t in triples {
                add_cosines(&a, [t[0], t[1], t[2]], acc);
            }
            for &s in rest {
                add_cosines(&a, [s], acc);
            }
        }
        let out = &mut log_w[start..end];
        for (o, &c) in out.iter_mut().zip(acc.iter()) {
            *o = c as f64 * scale;
        }
        if let Some(shift) = shift {
            // The weights in f32 (eight lanes): the caller keeps log_w − shift
            // within [−80, 0] (up to a cosine's rounding above 1).
            let mut w32 = [0.0f32; CHUNK];
            for (w, &l) in w32.iter_mut().zip(out.iter()) {
                let x = (l - shift) as f32;
                *w = exp_f32_unit_range(if x < 0.0 { x } else { 0.0 });
            }
            let w = &mut prefix[start..end];
            for (w, &w32) in w.iter_mut().zip(w32.iter()) {
                *w = w32 as f64;
            }
            base = prefix_in_place(base, w);
        }
        start = end;
    }
}

/// acc[i] += the cosines of the `samples` at particle i of the chunk.
#[inline(always)]
fn add_cosines<const S: usize>(a: &[[f32; 256]; 4], samples: [GoalSample; S], acc: &mut [f32]) {
    const MIN_SPEED_SQ: f32 = (MIN_SPEED * MIN_SPEED) as f32;
    let len = acc.len();
    let [a11, a12, a21, a22] = a;
    let (a11, a12, a21, a22) = (&a11[..len], &a12[..len], &a21[..len], &a22[..len]);
    for i in 0..len {
        let mut sum = 0.0f32;
        for s in samples {
            let px = a11[i] * s.dx + a12[i] * s.dy;
            let py = a21[i] * s.dx + a22[i] * s.dy;
            let pp = px * px + py * py;
            let cos = (px * s.ux + py * s.uy) / pp.sqrt();
            sum += if pp >= MIN_SPEED_SQ { cos } else { 0.0 };
        }
        acc[i] += sum;
    }
}

/// Σₜ cos(ẋₜ, A(xₜ − g)) for a single matrix (the estimate ς is taken at), in
/// f64, over samples stored as (x, y, vx, vy). A sample whose observed or
/// predicted speed is below MIN_SPEED contributes 0, as in the likelihood.
pub fn push_cosine_at(a: [f64; 4], goal: [f64; 2], samples: &[[f64; 4]]) -> f64 {
    samples
        .iter()
        .map(|&[x, y, vx, vy]| {
            let observed = vx.hypot(vy);
            let (dx, dy) = (x - goal[0], y - goal[1]);
            let px = a[0] * dx + a[1] * dy;
            let py = a[2] * dx + a[3] * dy;
            let predicted = px.hypot(py);
            if observed >= MIN_SPEED && predicted >= MIN_SPEED {
                (px * vx + py * vy) / observed / predicted
            } else {
                0.0
            }
        })
        .sum()
}

/// out = the running sums of exp(log_w − max), from zero (`prefix_in_place`).
pub fn exp_prefix(log_w: &[f64], max: f64, out: &mut [f64]) {
    dispatch!(exp_prefix_generic, exp_prefix_avx2(log_w, max, out))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exp_prefix_avx2(log_w: &[f64], max: f64, out: &mut [f64]) {
    exp_prefix_generic(log_w, max, out)
}

#[inline(always)]
fn exp_prefix_generic(log_w: &[f64], max: f64, out: &mut [f64]) {
    // A chunk at a time, so the weights are summed while still in L1.
    const CHUNK: usize = 256;
    let n = log_w.len();
    let out = &mut out[..n];
    let mut base = 0.0;
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        let chunk = &mut out[start..end];
        for (w, &l) in chunk.iter_mut().zip(&log_w[start..end]) {
            *w = exp_nonpositive(l - max);
        }
        base = prefix_in_place(base, chunk);
        start = end;
    }
}

/// xs[i] = base + xs[0] + … + xs[i]; returns the last (base if empty). Four
/// quarters of the slice are summed side by side (four dependency chains
/// instead of one), then each is offset by the quarters before it.
pub fn prefix_in_place(base: f64, xs: &mut [f64]) -> f64 {
    let n = xs.len();
    let q = n / 4;
    let mut acc = [0.0f64; 4];
    for i in 0..q {
        for (k, a) in acc.iter_mut().enumerate() {
            *a += xs[k * q + i];
            xs[k * q + i] = *a;
        }
    }
    // The tail beyond four whole quarters continues the last one.
    for x in &mut xs[4 * q..] {
        acc[3] += *x;
        *x = acc[3];
    }
    let mut offset = base;
    for (k, &total) in acc.iter().enumerate() {
        let end = if k == 3 { n } else { (k + 1) * q };
        for x in &mut xs[k * q..end] {
            *x += offset;
        }
        offset += total;
    }
    offset
}

/// Lanes of the reductions below: independent accumulators in a fixed order,
/// so the result is the same whether or not the loop is vectorized.
const LANES: usize = 8;

/// max xs (−∞ for an empty slice; log-weights are never NaN).
pub fn max(xs: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            acc[l] = if c[l] > acc[l] { c[l] } else { acc[l] };
        }
    }
    acc.iter()
        .chain(tail)
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The index of the first largest element (0 for an empty slice): the
/// maximum by lanes, then a search for its first occurrence.
pub fn first_argmax(xs: &[f64]) -> usize {
    let top = max(xs);
    xs.iter().position(|&x| x == top).unwrap_or(0)
}

/// A of a chunk of particles from their shapes, in f32 (the push loop's
/// working precision), eight lanes wide.
#[inline(always)]
fn lds_chunk([t1, t2, r]: [&[f32]; 3], [a11, a12, a21, a22]: [&mut [f32]; 4]) {
    let len = t1.len();
    let (t2, r) = (&t2[..len], &r[..len]);
    let (a11, a12, a21, a22) = (
        &mut a11[..len],
        &mut a12[..len],
        &mut a21[..len],
        &mut a22[..len],
    );
    for i in 0..len {
        let (s1, c1) = crate::fastmath::sin_cos_half_turn_f32(t1[i]);
        let (s2, c2) = crate::fastmath::sin_cos_half_turn_f32(t2[i]);
        // A = V diag(−1, −1/r) V⁻¹ with one division: q = 1/(r·det V).
        let r = r[i];
        let q = 1.0 / (r * (c1 * s2 - s1 * c2));
        a11[i] = (c2 * s1 - c1 * s2 * r) * q;
        a12[i] = c1 * c2 * (r - 1.0) * q;
        a21[i] = s1 * s2 * (1.0 - r) * q;
        a22[i] = (s1 * c2 * r - s2 * c1) * q;
    }
}

/// The process model's update: ϑ += σ_ϑ·z wrapped into [0, π) (steps of π
/// or more first folded to (−π, π) when `fold`: a whole half-turn is no move
/// at all), r += σ_r·z_r clamped to [r_min, 1]; a particle whose move would
/// bring its eigenvectors closer than `min_sep` (modulo π) keeps its old
/// shape. `z` are standard normals. In f32, eight lanes wide, the half turn
/// being `PI_BELOW` (stored angles stay below π); the separation is checked
/// in f64 on the widened angles (their difference is exact there), as the
/// invariant is stated.
pub fn random_walk_shapes(
    shape: [&mut [f32]; 3],
    z: [&[f32]; 3],
    sigma: [f32; 2],
    fold: bool,
    r_min: f32,
    min_sep: f64,
) {
    if fold {
        random_walk_dispatch::<true>(shape, z, sigma, r_min, min_sep)
    } else {
        random_walk_dispatch::<false>(shape, z, sigma, r_min, min_sep)
    }
}

fn random_walk_dispatch<const FOLD: bool>(
    shape: [&mut [f32]; 3],
    z: [&[f32]; 3],
    sigma: [f32; 2],
    r_min: f32,
    min_sep: f64,
) {
    let (generic, avx2) = (random_walk_generic::<FOLD>, random_walk_avx2::<FOLD>);
    dispatch!(generic, avx2(shape, z, sigma, r_min, min_sep))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn random_walk_avx2<const FOLD: bool>(
    shape: [&mut [f32]; 3],
    z: [&[f32]; 3],
    sigma: [f32; 2],
    r_min: f32,
    min_sep: f64,
) {
    random_walk_generic::<FOLD>(shape, z, sigma, r_min, min_sep)
}

#[inline(always)]
fn random_walk_generic<const FOLD: bool>(
    shape: [&mut [f32]; 3],
    z: [&[f32]; 3],
    [sigma_theta, sigma_r]: [f32; 2],
    r_min: f32,
    min_sep: f64,
) {
    use crate::particles::PI_BELOW;
    #[inline(always)]
    fn step<const FOLD: bool>(z: f32, sigma: f32) -> f32 {
        let d = z * sigma;
        if FOLD && d.abs() >= PI_BELOW {
            d % PI_BELOW
        } else {
            d
        }
    }
    #[inline(always)]
    fn wrap(t: f32) -> f32 {
        let t = if t < 0.0 { t + PI_BELOW } else { t };
        // Also catches t + π rounding up to π for a tiny negative t.
        if t >= PI_BELOW {
            t - PI_BELOW
        } else {
            t
        }
    }
    let [theta1, theta2, r] = shape;
    let n = theta1.len();
    let (theta2, r) = (&mut theta2[..n], &mut r[..n]);
    let (z1, z2, zr) = (&z[0][..n], &z[1][..n], &z[2][..n]);
    for i in 0..n {
        let t1 = wrap(theta1[i] + step::<FOLD>(z1[i], sigma_theta));
        let t2 = wrap(theta2[i] + step::<FOLD>(z2[i], sigma_theta));
        let rn = (r[i] + zr[i] * sigma_r).max(r_min).min(1.0);
        let d = (t1 as f64 - t2 as f64).abs();
        let keep = d.min(std::f64::consts::PI - d) >= min_sep;
        theta1[i] = if keep { t1 } else { theta1[i] };
        theta2[i] = if keep { t2 } else { theta2[i] };
        r[i] = if keep { rn } else { r[i] };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_sums_by_quarters_match_the_serial_sum() {
        for n in (0..20).chain([255, 256, 257]) {
            let w: Vec<f64> = (0..n).map(|i| ((i * 37 % 11) as f64 + 0.5) / 7.0).collect();
            let mut sums = w.clone();
            let last = prefix_in_place(2.5, &mut sums);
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

    #[test]
    fn the_avx2_and_baseline_push_loops_give_the_same_bits() {
        let n = 777;
        let t1: Vec<f32> = (0..n).map(|i| (i as f32 * 0.004) % 3.1).collect();
        // Eigenvectors 0.5 to 1.7 rad apart (a valid shape), any r.
        let t2: Vec<f32> = (0..n)
            .map(|i| (t1[i] + 0.5 + (i % 5) as f32 * 0.3) % std::f32::consts::PI)
            .collect();
        let r: Vec<f32> = (0..n).map(|i| 0.1 + (i % 9) as f32 * 0.1).collect();
        // 14 samples (four triples and two alone), one of them standing still.
        let samples: Vec<PushSample> = (0..14)
            .map(|t| PushSample {
                x: 0.02 * t as f64,
                y: -0.01 * t as f64,
                vx: 0.3,
                vy: 0.1,
                inv_speed: if t == 5 { 0.0 } else { 1.0 / 0.1f64.hypot(0.3) },
            })
            .collect();
        let run = |avx2: bool| {
            let (mut log_w, mut prefix) = (vec![0.5; n], vec![0.5; n]);
            let shapes = [&t1[..], &t2[..], &r[..]];
            let weigh: fn(
                [&[f32]; 3],
                [f64; 2],
                &[PushSample],
                f64,
                Option<f64>,
                &mut [f64],
                &mut [f64],
            ) = if avx2 {
                push_weights
            } else {
                push_weights_generic
            };
            weigh(
                shapes,
                [1.0, 2.0],
                &samples,
                0.02,
                Some(0.3),
                &mut log_w,
                &mut prefix,
            );
            (log_w, prefix)
        };
        assert_eq!(run(true), run(false));
        let mut w = vec![0.0; n];
        let mut w_baseline = vec![0.0; n];
        let (log_w, _) = run(true);
        let top = max(&log_w);
        exp_prefix(&log_w, top, &mut w);
        exp_prefix_generic(&log_w, top, &mut w_baseline);
        assert_eq!(w, w_baseline);
    }
}
