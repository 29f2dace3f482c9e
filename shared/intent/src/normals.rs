//! Standard normal draws in bulk for the process model, vectorized: eight
//! xoshiro128++ streams side by side (one per SIMD lane) feed the Box–Muller
//! transform in f32. The ziggurat of `rand_distr` takes a branch and a table
//! look-up per draw and cannot be vectorized; this path draws three normals
//! per particle in a few nanoseconds.
//!
//! Each block of draws comes from its own stream, seeded from a key and the
//! block's number, so a block's draws do not depend on which thread makes
//! them or in what order. Integer operations and correctly rounded f32
//! arithmetic (no fused multiply-add) give the same bits on every CPU.
//!
//! Precision: the uniform behind the radius has 24 bits, so |z| ≤ 5.77
//! (P(|z| > 5.77) ≈ 8·10⁻⁹ for a true normal); the logarithm and the
//! sine/cosine are good to a few f32 ulps. For random-walk steps that is
//! the normal distribution.

const LANES: usize = 8;

/// SplitMix64's output function: a bijective mix of 64 bits.
#[inline(always)]
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Eight xoshiro128++ generators, one per 32-bit lane (an AVX2 register
/// holds all eight), stored word-major.
struct LaneRng {
    s: [[u32; LANES]; 4],
}

impl LaneRng {
    /// Lanes seeded by SplitMix64 from `seed` (a lane is all-zero with
    /// probability 2⁻¹²⁸).
    fn new(seed: u64) -> Self {
        let mut counter = mix64(seed);
        let mut s = [[0u32; LANES]; 4];
        for lane in 0..LANES {
            for pair in 0..2 {
                counter = counter.wrapping_add(0x9e37_79b9_7f4a_7c15);
                let z = mix64(counter);
                s[2 * pair][lane] = z as u32;
                s[2 * pair + 1][lane] = (z >> 32) as u32;
            }
        }
        Self { s }
    }

    #[inline(always)]
    fn next(&mut self) -> [u32; LANES] {
        let [s0, s1, s2, s3] = &mut self.s;
        let mut out = [0u32; LANES];
        for l in 0..LANES {
            out[l] = s0[l].wrapping_add(s3[l]).rotate_left(7).wrapping_add(s0[l]);
            let t = s1[l] << 9;
            s2[l] ^= s0[l];
            s3[l] ^= s1[l];
            s1[l] ^= s2[l];
            s0[l] ^= s3[l];
            s2[l] ^= t;
            s3[l] = s3[l].rotate_left(11);
        }
        out
    }
}

/// ln x for x in (0, 1] (f32, a few ulps): x = 2ᵉ·m with m in [√½, √2), and
/// ln m = 2 atanh(s), s = (m − 1)/(m + 1), |s| ≤ 0.172, by its series to s⁹.
#[inline(always)]
fn ln_unit(x: f32) -> f32 {
    const LN_2: f32 = std::f32::consts::LN_2;
    let bits = x.to_bits();
    // Exponent and mantissa, the mantissa moved to [√½, √2).
    let shifted = bits.wrapping_sub(0x3f35_04f3); // bits of √½
    let e = (shifted as i32 >> 23) as f32;
    let m = f32::from_bits((shifted & 0x007f_ffff).wrapping_add(0x3f35_04f3));
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series = 2.0 + s2 * (2.0 / 3.0 + s2 * (2.0 / 5.0 + s2 * (2.0 / 7.0 + s2 * (2.0 / 9.0))));
    e * LN_2 + s * series
}

/// (cos ψ, sin ψ) for ψ in [0, π/2): by the series around π/4, then rotated.
#[inline(always)]
fn cos_sin_quarter(psi: f32) -> (f32, f32) {
    const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
    let x = psi - std::f32::consts::FRAC_PI_4; // |x| ≤ π/4
    let x2 = x * x;
    let sin_x = x * (1.0 + x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0))));
    let cos_x = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0))));
    // cos(π/4 + x), sin(π/4 + x).
    (
        (cos_x - sin_x) * FRAC_1_SQRT_2,
        (cos_x + sin_x) * FRAC_1_SQRT_2,
    )
}

/// Two standard normals from two 32-bit words: 24 bits of `a` for the
/// radius's uniform, 24 of `b` for an angle in the first quadrant, and one
/// low bit of each for the signs that spread it over the whole turn
/// (independent sign flips of (cos, sin) of a uniform quarter-turn angle
/// give a uniform full-turn angle).
#[inline(always)]
fn box_muller(a: u32, b: u32) -> (f32, f32) {
    const UNIT: f32 = 1.0 / (1u32 << 24) as f32;
    let u = ((a >> 8) + 1) as f32 * UNIT; // (0, 1]
    let psi = (b >> 8) as f32 * (UNIT * std::f32::consts::FRAC_PI_2);
    let radius = (-2.0 * ln_unit(u)).sqrt();
    let (c, s) = cos_sin_quarter(psi);
    (
        f32::from_bits((radius * c).to_bits() ^ (a << 31)),
        f32::from_bits((radius * s).to_bits() ^ (b << 31)),
    )
}

/// Normal draws times a scale, from one seeded stream.
pub struct NormalStream {
    rng: LaneRng,
    scale: f64,
}

impl NormalStream {
    pub fn new(seed: u64, scale: f64) -> Self {
        Self {
            rng: LaneRng::new(seed),
            scale,
        }
    }

    /// Fill `out` with the stream's next draws (whole steps of the lanes:
    /// a length that is not a multiple of 16 discards the rest of its last).
    pub fn fill(&mut self, out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { fill_avx2(self, out) };
            }
        }
        fill_generic(self, out)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fill_avx2(stream: &mut NormalStream, out: &mut [f64]) {
    fill_generic(stream, out)
}

/// Draws made per pass: words, then normals in place, then f64 out.
pub const PASS: usize = 512;

#[inline(always)]
fn fill_generic(stream: &mut NormalStream, out: &mut [f64]) {
    let mut buf = [0u32; PASS];
    for chunk in out.chunks_mut(PASS) {
        let words = chunk.len().div_ceil(2 * LANES) * 2 * LANES;
        for step in buf[..words].chunks_exact_mut(LANES) {
            step.copy_from_slice(&stream.rng.next());
        }
        // Pair i is (word i, word half + i): the normals go back in place.
        let half = words / 2;
        let (first, second) = buf[..words].split_at_mut(half);
        for (a, b) in first.iter_mut().zip(second.iter_mut()) {
            let (z1, z2) = box_muller(*a, *b);
            *a = z1.to_bits();
            *b = z2.to_bits();
        }
        for (o, &z) in chunk.iter_mut().zip(buf.iter()) {
            *o = f32::from_bits(z) as f64 * stream.scale;
        }
    }
}

/// The seed of block `block` of a draw keyed by `key`.
pub fn block_seed(key: u64, block: u64) -> u64 {
    mix64(key ^ mix64(block.wrapping_add(0x632b_e59b_d9b4_e019)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn draws(n: usize, seed: u64) -> Vec<f64> {
        let mut z = vec![0.0; n];
        NormalStream::new(seed, 1.0).fill(&mut z);
        z
    }

    /// Φ(x) by the Abramowitz–Stegun 7.1.26 erf (error < 1.5e-7).
    fn normal_cdf(x: f64) -> f64 {
        let t = 1.0 / (1.0 + 0.327_591_1 * x.abs() / std::f64::consts::SQRT_2);
        let poly = t
            * (0.254_829_592
                + t * (-0.284_496_736
                    + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        let erf = 1.0 - poly * (-(x * x) / 2.0).exp();
        0.5 * (1.0 + if x >= 0.0 { erf } else { -erf })
    }

    #[test]
    fn draws_have_the_moments_of_a_standard_normal() {
        let z = draws(1_000_000, 11);
        let n = z.len() as f64;
        let mean = z.iter().sum::<f64>() / n;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let skew = z.iter().map(|x| (x - mean).powi(3)).sum::<f64>() / n / var.powf(1.5);
        let kurt = z.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n / (var * var);
        // Standard errors at n = 10⁶: mean 0.001, variance 0.0014, skew 0.0025, kurtosis 0.005.
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 1.0).abs() < 0.007, "variance {var}");
        assert!(skew.abs() < 0.0125, "skewness {skew}");
        assert!((kurt - 3.0).abs() < 0.025, "kurtosis {kurt}");
    }

    #[test]
    fn draws_pass_a_kolmogorov_smirnov_test_against_the_normal() {
        let mut z = draws(200_000, 5);
        z.sort_by(f64::total_cmp);
        let n = z.len() as f64;
        let d = z
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let f = normal_cdf(x);
                (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
            })
            .fold(0.0, f64::max);
        // The 1% critical value of D is 1.63/√n.
        assert!(d < 1.63 / n.sqrt(), "KS distance {d}");
    }

    #[test]
    fn pairs_from_one_draw_are_uncorrelated_and_tails_are_normal() {
        let z = draws(1_600_000, 3);
        // Draws i and i + 256 of each pass of 512 come from the same two words.
        let (mut sxy, mut count) = (0.0, 0.0);
        for c in z.chunks_exact(PASS) {
            for i in 0..PASS / 2 {
                sxy += c[i] * c[i + PASS / 2];
                count += 1.0;
            }
        }
        assert!(
            (sxy / count).abs() < 0.005,
            "pair correlation {}",
            sxy / count
        );
        let beyond_3 = z.iter().filter(|x| x.abs() > 3.0).count() as f64 / z.len() as f64;
        // 2·(1 − Φ(3)) = 0.0027; its standard error here is 4e-5.
        assert!(
            (beyond_3 - 0.0027).abs() < 0.0002,
            "P(|z| > 3) = {beyond_3}"
        );
    }

    #[test]
    fn the_same_seed_gives_the_same_draws_and_another_seed_others() {
        let mut scaled = vec![0.0; 50];
        NormalStream::new(9, 0.25).fill(&mut scaled);
        assert!(scaled.iter().zip(draws(50, 9)).all(|(s, z)| *s == z * 0.25));
        assert_eq!(draws(1001, 9), draws(1001, 9));
        assert_ne!(draws(64, 9), draws(64, 10));
        // Fills of the same whole passes agree on their common prefix, and
        // one fill equals two that continue the stream.
        assert_eq!(draws(1024, 4)[..512], draws(512, 4)[..]);
        let mut stream = NormalStream::new(4, 1.0);
        let mut two = vec![0.0; 1024];
        stream.fill(&mut two[..512]);
        stream.fill(&mut two[512..]);
        assert_eq!(two, draws(1024, 4));
    }

    #[test]
    fn the_avx2_and_baseline_paths_give_the_same_bits() {
        let mut a = vec![0.0; 4099];
        let mut b = vec![0.0; 4099];
        NormalStream::new(21, 0.3).fill(&mut a);
        fill_generic(&mut NormalStream::new(21, 0.3), &mut b);
        assert_eq!(a, b);
    }
}
