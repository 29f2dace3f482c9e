//! The per-particle loops, written branch-free over plain slices so they
//! vectorize, and compiled twice: for the baseline target and, where the CPU
//! has it, for AVX2. No fused multiply-add is used, so both give the same bits.

use crate::fastmath::exp_nonpositive;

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

/// The LDS matrices of a contiguous run of particles, row-major, one slice
/// per entry, in f32: the push loop's working precision (see there).
pub struct Matrices<'a> {
    pub a11: &'a [f32],
    pub a12: &'a [f32],
    pub a21: &'a [f32],
    pub a22: &'a [f32],
}

/// cos_sum[n] += Σₜ cos(ẋₜ, Aₙ(xₜ − g)) for particles that all share goal `g`.
///
/// The cosines are computed in f32, eight lanes per AVX2 instruction instead
/// of four: three times faster on the Zen-class CPUs HINT runs on, where f64
/// square roots and divisions are slow (a Newton reciprocal square root,
/// multiplications only, measured 1.7× slower than f32 sqrt and division here). Each cosine is then good to ~1e-6
/// (a few 1e-6 for the stiffest shapes, r = r_min with eigenvectors at
/// min_sep), so an increment's log-likelihood ((κ_p/N_τ)·Σ cos, ~0.2 for 12
/// samples) is good to ~1e-6 — far below anything a push can tell apart. The sums over
/// samples and everything downstream stay f64; ς uses the exact f64 path.
/// IEEE f32 arithmetic, square root and division are correctly rounded and no
/// fused multiply-add is used, so every CPU gives the same bits.
///
/// Writes log_w[n] = scale · Σₜ cos (the increment's log-likelihood) and
/// returns the largest of them (−∞ for no particles).
pub fn push_log_likelihood(
    m: &Matrices,
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    log_w: &mut [f64],
) -> f64 {
    dispatch!(
        push_log_likelihood_generic,
        push_log_likelihood_avx2(m, goal, samples, scale, log_w)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn push_log_likelihood_avx2(
    m: &Matrices,
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    log_w: &mut [f64],
) -> f64 {
    push_log_likelihood_generic(m, goal, samples, scale, log_w)
}

#[inline(always)]
fn push_log_likelihood_generic(
    m: &Matrices,
    goal: [f64; 2],
    samples: &[PushSample],
    scale: f64,
    cos_sum: &mut [f64],
) -> f64 {
    // Blocks of particles small enough to stay in L1 while every sample visits
    // them: one pass over the particle arrays instead of one per sample.
    const BLOCK: usize = 256;
    const MIN_SPEED_SQ: f32 = (MIN_SPEED * MIN_SPEED) as f32;
    let n = cos_sum.len();
    let (a11, a12, a21, a22) = (&m.a11[..n], &m.a12[..n], &m.a21[..n], &m.a22[..n]);
    let mut acc = [0.0f32; BLOCK];
    let mut top = [f64::NEG_INFINITY; LANES];
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let len = end - start;
        let (a11, a12, a21, a22) = (
            &a11[start..end],
            &a12[start..end],
            &a21[start..end],
            &a22[start..end],
        );
        let acc = &mut acc[..len];
        acc.fill(0.0);
        for s in samples {
            if s.inv_speed == 0.0 {
                continue;
            }
            let dx = (s.x - goal[0]) as f32;
            let dy = (s.y - goal[1]) as f32;
            // The observed direction as a unit vector.
            let ux = (s.vx * s.inv_speed) as f32;
            let uy = (s.vy * s.inv_speed) as f32;
            for i in 0..len {
                let px = a11[i] * dx + a12[i] * dy;
                let py = a21[i] * dx + a22[i] * dy;
                let pp = px * px + py * py;
                let cos = (px * ux + py * uy) / pp.sqrt();
                acc[i] += if pp >= MIN_SPEED_SQ { cos } else { 0.0 };
            }
        }
        for (i, (out, &a)) in cos_sum[start..end].iter_mut().zip(acc.iter()).enumerate() {
            *out = a as f64 * scale;
            let t = &mut top[i % LANES];
            *t = if *out > *t { *out } else { *t };
        }
        start = end;
    }
    max(&top)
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

/// weights[i] = exp(log_w[i] − max); returns their sum (as `sum` adds).
pub fn exp_shifted_sum(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    dispatch!(
        exp_shifted_sum_generic,
        exp_shifted_sum_avx2(log_w, max, weights)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exp_shifted_sum_avx2(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    exp_shifted_sum_generic(log_w, max, weights)
}

#[inline(always)]
fn exp_shifted_sum_generic(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    let n = log_w.len();
    let weights = &mut weights[..n];
    for (w, &l) in weights.iter_mut().zip(log_w) {
        *w = exp_nonpositive(l - max);
    }
    sum(weights)
}

/// Lanes of the reductions below: independent accumulators in a fixed order,
/// so the result is the same whether or not the loop is vectorized.
const LANES: usize = 8;

/// Σ xs, summed in `LANES` interleaved partial sums.
pub fn sum(xs: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let chunks = xs.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    acc.iter().sum::<f64>() + tail.iter().sum::<f64>()
}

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

/// Recompute A for every particle from its shape.
pub fn lds_matrices(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f32]; 4]) {
    dispatch!(
        lds_matrices_generic,
        lds_matrices_avx2(theta1, theta2, r, a)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lds_matrices_avx2(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f32]; 4]) {
    lds_matrices_generic(theta1, theta2, r, a)
}

#[inline(always)]
fn lds_matrices_generic(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f32]; 4]) {
    // In f32 throughout: the matrices are stored in f32 for the push loop.
    // The shapes are narrowed a block at a time first, so the main loop is
    // f32 only and runs eight lanes wide (mixed with f64 loads it ran four).
    const BLOCK: usize = 256;
    let n = theta1.len();
    let [a11, a12, a21, a22] = a;
    let mut narrow = [[0.0f32; BLOCK]; 3];
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK).min(n);
        let len = end - start;
        for (dst, src) in narrow.iter_mut().zip([theta1, theta2, r]) {
            for (d, &s) in dst[..len].iter_mut().zip(&src[start..end]) {
                *d = s as f32;
            }
        }
        let [t1, t2, r] = &narrow;
        let (t1, t2, r) = (&t1[..len], &t2[..len], &r[..len]);
        let (a11, a12, a21, a22) = (
            &mut a11[start..end],
            &mut a12[start..end],
            &mut a21[start..end],
            &mut a22[start..end],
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
        start = end;
    }
}

/// Random-walk steps of π or more folded to (−π, π) (a whole half-turn is
/// no move at all), so one wrap in `random_walk_shapes` suffices.
pub fn fold_steps(steps: &mut [f64]) {
    use std::f64::consts::PI;
    for d in steps {
        if d.abs() >= PI {
            *d %= PI;
        }
    }
}

/// The process model's update: ϑ += δ wrapped into [0, π) (|δ| < π), r += δ_r
/// clamped to [r_min, 1]; a particle whose move would bring its eigenvectors
/// closer than `min_sep` (modulo π) keeps its old shape.
pub fn random_walk_shapes(shape: [&mut [f64]; 3], steps: [&[f64]; 3], r_min: f64, min_sep: f64) {
    dispatch!(
        random_walk_generic,
        random_walk_avx2(shape, steps, r_min, min_sep)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn random_walk_avx2(shape: [&mut [f64]; 3], steps: [&[f64]; 3], r_min: f64, min_sep: f64) {
    random_walk_generic(shape, steps, r_min, min_sep)
}

#[inline(always)]
fn random_walk_generic(shape: [&mut [f64]; 3], steps: [&[f64]; 3], r_min: f64, min_sep: f64) {
    use std::f64::consts::PI;
    #[inline(always)]
    fn fold(t: f64) -> f64 {
        let t = if t < 0.0 { t + PI } else { t };
        // Also catches t + π rounding up to π for a tiny negative t.
        if t >= PI {
            t - PI
        } else {
            t
        }
    }
    let [theta1, theta2, r] = shape;
    let n = theta1.len();
    let (theta2, r) = (&mut theta2[..n], &mut r[..n]);
    let (d1, d2, dr) = (&steps[0][..n], &steps[1][..n], &steps[2][..n]);
    for i in 0..n {
        let t1 = fold(theta1[i] + d1[i]);
        let t2 = fold(theta2[i] + d2[i]);
        let rn = (r[i] + dr[i]).max(r_min).min(1.0);
        let d = (t1 - t2).abs();
        let keep = d.min(PI - d) >= min_sep;
        theta1[i] = if keep { t1 } else { theta1[i] };
        theta2[i] = if keep { t2 } else { theta2[i] };
        r[i] = if keep { rn } else { r[i] };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_avx2_and_baseline_push_loops_give_the_same_bits() {
        let n = 777;
        let f = |i: usize, k: f32| ((i as f32 * 0.37 + k).sin() * 3.0) - 1.0;
        let (a11, a12, a21, a22): (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>) = (
            (0..n).map(|i| f(i, 0.1)).collect(),
            (0..n).map(|i| f(i, 0.2)).collect(),
            (0..n).map(|i| f(i, 0.3)).collect(),
            (0..n).map(|i| f(i, 0.4)).collect(),
        );
        let m = Matrices {
            a11: &a11,
            a12: &a12,
            a21: &a21,
            a22: &a22,
        };
        let samples: Vec<PushSample> = (0..12)
            .map(|t| PushSample {
                x: 0.02 * t as f64,
                y: -0.01 * t as f64,
                vx: 0.3,
                vy: 0.1,
                inv_speed: 1.0 / 0.1f64.hypot(0.3),
            })
            .collect();
        let mut dispatched = vec![0.5; n];
        let mut baseline = vec![0.5; n];
        let top = push_log_likelihood(&m, [1.0, 2.0], &samples, 0.02, &mut dispatched);
        let top_baseline =
            push_log_likelihood_generic(&m, [1.0, 2.0], &samples, 0.02, &mut baseline);
        assert_eq!(dispatched, baseline);
        assert_eq!(top, top_baseline);
        assert_eq!(top, max(&dispatched));
        let mut w = vec![0.0; n];
        let mut w_baseline = vec![0.0; n];
        let total = exp_shifted_sum(&dispatched, top, &mut w);
        let total_baseline = exp_shifted_sum_generic(&dispatched, top, &mut w_baseline);
        assert_eq!((w.clone(), total), (w_baseline, total_baseline));
        assert_eq!(total, sum(&w));
        let mut a = vec![0.0f32; n];
        let mut b = vec![0.0f32; n];
        let (mut c, mut d, mut e) = (a.clone(), a.clone(), a.clone());
        let (mut g, mut h, mut k) = (a.clone(), a.clone(), a.clone());
        let t1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.004) % 3.1).collect();
        let t2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.007 + 1.0) % 3.1).collect();
        let r: Vec<f64> = (0..n).map(|i| 0.1 + (i % 9) as f64 * 0.1).collect();
        lds_matrices(&t1, &t2, &r, [&mut a, &mut b, &mut c, &mut d]);
        lds_matrices_generic(&t1, &t2, &r, [&mut e, &mut g, &mut h, &mut k]);
        assert_eq!((a, b, c, d), (e, g, h, k));
    }
}
