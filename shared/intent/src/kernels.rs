//! The per-particle loops, written branch-free over plain slices so they
//! vectorize, and compiled twice: for the baseline target and, where the CPU
//! has it, for AVX2. No fused multiply-add is used, so both give the same bits.

use crate::fastmath::exp_nonpositive;
use crate::shape::entries_from_trig;

/// Speeds below this (m/s) give no direction: the sample contributes 0.
pub const MIN_SPEED: f64 = 1e-6;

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

/// The LDS matrices of a contiguous run of particles, row-major, one slice per entry.
pub struct Matrices<'a> {
    pub a11: &'a [f64],
    pub a12: &'a [f64],
    pub a21: &'a [f64],
    pub a22: &'a [f64],
}

/// cos_sum[n] += Σₜ cos(ẋₜ, Aₙ(xₜ − g)) for particles that all share goal `g`.
pub fn add_push_cosines(m: &Matrices, goal: [f64; 2], samples: &[PushSample], cos_sum: &mut [f64]) {
    dispatch!(
        add_push_cosines_generic,
        add_push_cosines_avx2(m, goal, samples, cos_sum)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_push_cosines_avx2(
    m: &Matrices,
    goal: [f64; 2],
    samples: &[PushSample],
    cos_sum: &mut [f64],
) {
    add_push_cosines_generic(m, goal, samples, cos_sum)
}

#[inline(always)]
fn add_push_cosines_generic(
    m: &Matrices,
    goal: [f64; 2],
    samples: &[PushSample],
    cos_sum: &mut [f64],
) {
    let n = cos_sum.len();
    let (a11, a12, a21, a22) = (&m.a11[..n], &m.a12[..n], &m.a21[..n], &m.a22[..n]);
    for s in samples {
        if s.inv_speed == 0.0 {
            continue;
        }
        let dx = s.x - goal[0];
        let dy = s.y - goal[1];
        for i in 0..n {
            let px = a11[i] * dx + a12[i] * dy;
            let py = a21[i] * dx + a22[i] * dy;
            let speed = (px * px + py * py).sqrt();
            let cos = (px * s.vx + py * s.vy) * s.inv_speed / speed.max(MIN_SPEED);
            cos_sum[i] += if speed >= MIN_SPEED { cos } else { 0.0 };
        }
    }
}

/// Σₜ cos(ẋₜ, A(xₜ − g)) for a single matrix (the committed estimate).
pub fn push_cosine_single(a: [f64; 4], goal: [f64; 2], samples: &[PushSample]) -> f64 {
    let mut out = [0.0];
    let m = Matrices {
        a11: &[a[0]],
        a12: &[a[1]],
        a21: &[a[2]],
        a22: &[a[3]],
    };
    add_push_cosines_generic(&m, goal, samples, &mut out);
    out[0]
}

/// weights[i] = exp(log_w[i] − max); returns their sum.
pub fn exp_shifted(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    dispatch!(exp_shifted_generic, exp_shifted_avx2(log_w, max, weights))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn exp_shifted_avx2(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    exp_shifted_generic(log_w, max, weights)
}

#[inline(always)]
fn exp_shifted_generic(log_w: &[f64], max: f64, weights: &mut [f64]) -> f64 {
    for (w, &l) in weights.iter_mut().zip(log_w) {
        *w = exp_nonpositive(l - max);
    }
    // Summed apart from the loop above, in a fixed order, so the sum does not
    // depend on how the loop was vectorized.
    weights.iter().sum()
}

/// Recompute A for every particle from its shape.
pub fn lds_matrices(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f64]; 4]) {
    dispatch!(
        lds_matrices_generic,
        lds_matrices_avx2(theta1, theta2, r, a)
    )
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lds_matrices_avx2(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f64]; 4]) {
    lds_matrices_generic(theta1, theta2, r, a)
}

#[inline(always)]
fn lds_matrices_generic(theta1: &[f64], theta2: &[f64], r: &[f64], a: [&mut [f64]; 4]) {
    let n = theta1.len();
    let [a11, a12, a21, a22] = a;
    let (a11, a12, a21, a22) = (&mut a11[..n], &mut a12[..n], &mut a21[..n], &mut a22[..n]);
    let (theta2, r) = (&theta2[..n], &r[..n]);
    for i in 0..n {
        let (s1, c1) = crate::fastmath::sin_cos_half_turn(theta1[i]);
        let (s2, c2) = crate::fastmath::sin_cos_half_turn(theta2[i]);
        let e = entries_from_trig(s1, c1, s2, c2, r[i]);
        a11[i] = e[0];
        a12[i] = e[1];
        a21[i] = e[2];
        a22[i] = e[3];
    }
}
