//! Branch-free sin/cos and exp for the per-particle loops, so the compiler can
//! vectorize them (libm calls cannot be). Plain Taylor/Horner forms on a reduced
//! range; accurate to ~1e-13, checked against std below.

use std::f64::consts::{FRAC_PI_2, LN_2, LOG2_E};

/// Taylor coefficients 1/k! for k = 0..=20.
const INV_FACT: [f64; 21] = {
    let mut c = [1.0; 21];
    let mut k = 1;
    while k < 21 {
        c[k] = c[k - 1] / k as f64;
        k += 1;
    }
    c
};

/// Σᵢ cᵢ zⁱ by Horner's rule; `N` is a constant, so the loop unrolls.
#[inline(always)]
fn horner<const N: usize>(z: f64, c: [f64; N]) -> f64 {
    let mut acc = c[N - 1];
    let mut i = N - 1;
    while i > 0 {
        i -= 1;
        acc = acc * z + c[i];
    }
    acc
}

/// Alternating-sign coefficients (−1)ⁱ/(2i + offset)! of the sine/cosine series.
const fn trig_series<const N: usize>(offset: usize) -> [f64; N] {
    let mut c = [0.0; N];
    let mut i = 0;
    while i < N {
        let f = INV_FACT[2 * i + offset];
        c[i] = if i % 2 == 0 { f } else { -f };
        i += 1;
    }
    c
}

const SIN_SERIES: [f64; 10] = trig_series::<10>(1);
const COS_SERIES: [f64; 11] = trig_series::<11>(0);

/// (sin x, cos x) for x in [0, π] (the range of eigenvector angles).
#[inline(always)]
pub fn sin_cos_half_turn(x: f64) -> (f64, f64) {
    // u in [−π/2, π/2]: sin x = cos u, cos x = −sin u; the series to u¹⁹ and u²⁰.
    let u = x - FRAC_PI_2;
    let u2 = u * u;
    let sin_u = u * horner(u2, SIN_SERIES);
    let cos_u = horner(u2, COS_SERIES);
    (cos_u, -sin_u)
}

/// The same coefficients rounded to f32.
const fn to_f32<const N: usize>(c: [f64; N]) -> [f32; N] {
    let mut out = [0.0f32; N];
    let mut i = 0;
    while i < N {
        out[i] = c[i] as f32;
        i += 1;
    }
    out
}

const SIN_SERIES_F32: [f32; 7] = to_f32(trig_series::<7>(1));
const COS_SERIES_F32: [f32; 8] = to_f32(trig_series::<8>(0));

#[inline(always)]
fn horner_f32<const N: usize>(z: f32, c: [f32; N]) -> f32 {
    let mut acc = c[N - 1];
    let mut i = N - 1;
    while i > 0 {
        i -= 1;
        acc = acc * z + c[i];
    }
    acc
}

/// (sin x, cos x) in f32 for x in [0, π], to ~1e-7 (the series to u¹³, u¹⁴):
/// for the push loop's f32 matrices.
#[inline(always)]
pub fn sin_cos_half_turn_f32(x: f32) -> (f32, f32) {
    let u = x - std::f32::consts::FRAC_PI_2;
    let u2 = u * u;
    (
        horner_f32(u2, COS_SERIES_F32),
        -(u * horner_f32(u2, SIN_SERIES_F32)),
    )
}

/// e^x for x ≤ 0 (log-weights after subtracting their maximum); 0 below −708.
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    // Round x·log2(e) to an integer k with the 1.5·2⁵² trick: the sum's low
    // mantissa bits then hold k, so 2^k is built with integer ops only.
    const SHIFTER: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const LN2_HI: f64 = 0.693_147_180_369_123_816_49;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

    let xc = x.max(-708.0);
    let t = xc * LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    let r = (xc - k * LN2_HI) - k * LN2_LO; // |r| ≤ ln2/2
    debug_assert!(r.abs() <= LN_2 * 0.5 + 1e-9);
    // The series to r¹¹ (the next term is below 7e-15 for |r| ≤ ln2/2), by
    // Estrin's scheme: a shallow dependency chain instead of Horner's eleven steps.
    let c = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    let p = (c[0] + c[1] * r)
        + r2 * (c[2] + c[3] * r)
        + r4 * ((c[4] + c[5] * r) + r2 * (c[6] + c[7] * r))
        + r8 * ((c[8] + c[9] * r) + r2 * (c[10] + c[11] * r));
    let bits = t.to_bits().wrapping_add(1023) << 52;
    let y = p * f64::from_bits(bits);
    if x < -708.0 {
        0.0
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn sin_cos_matches_std_on_the_half_turn() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let x = PI * i as f64 / 100_000.0;
            let (s, c) = sin_cos_half_turn(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 1e-13, "worst error {worst}");
    }

    #[test]
    fn f32_sin_cos_matches_std_on_the_half_turn() {
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let x = PI * i as f64 / 100_000.0;
            let (s, c) = sin_cos_half_turn_f32(x as f32);
            worst = worst
                .max((s as f64 - x.sin()).abs())
                .max((c as f64 - x.cos()).abs());
        }
        assert!(worst < 5e-7, "worst error {worst}");
    }

    #[test]
    fn exp_matches_std_for_nonpositive_arguments() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -700.0 * i as f64 / 200_000.0;
            let rel = (exp_nonpositive(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
        }
        assert!(worst < 1e-14, "worst relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert_eq!(exp_nonpositive(-1e6), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
    }
}
