//! Butterworth high-passes as cascaded biquads: a fan's hum and rumble lie
//! below speech's formants. PocketSphinx decodes through the fourth-order
//! one; the end-pointer's minimum floor measures levels through the
//! eighth-order one.

/// One biquad section's coefficients and state (direct form I).
#[derive(Debug, Clone)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl Biquad {
    fn high_pass(hz: f64, q: f64, rate: f64) -> Self {
        let w = 2.0 * std::f64::consts::PI * hz / rate;
        let alpha = w.sin() / (2.0 * q);
        let a0 = 1.0 + alpha;
        let c = w.cos();
        Self {
            b: [(1.0 + c) / 2.0, -(1.0 + c), (1.0 + c) / 2.0].map(|v| v / a0),
            a: [-2.0 * c / a0, (1.0 - alpha) / a0],
            x: [0.0; 2],
            y: [0.0; 2],
        }
    }

    fn step(&mut self, v: f64) -> f64 {
        let y = self.b[0] * v + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [v, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// The filter with its state: feed it a stream sample by sample.
#[derive(Debug, Clone)]
pub struct HighPass {
    sections: Vec<Biquad>,
}

/// The Q of each section of a fourth- and an eighth-order Butterworth.
#[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
const FOURTH_ORDER: [f64; 2] = [0.541_196_1, 1.306_563];
const EIGHTH_ORDER: [f64; 4] = [0.509_795_6, 0.601_344_9, 0.899_976_1, 2.562_915_4];

impl HighPass {
    /// Fourth order (24 dB an octave), a corner at `hz` for 16 kHz audio.
    #[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
    pub fn new(hz: f64) -> Self {
        Self::with_sections(hz, &FOURTH_ORDER)
    }

    /// Eighth order (48 dB an octave): a mains or fan tone an octave under
    /// the corner is 48 dB down, not 24.
    pub fn steep(hz: f64) -> Self {
        Self::with_sections(hz, &EIGHTH_ORDER)
    }

    fn with_sections(hz: f64, qs: &[f64]) -> Self {
        Self {
            sections: qs
                .iter()
                .map(|&q| Biquad::high_pass(hz, q, 16_000.0))
                .collect(),
        }
    }

    pub fn step(&mut self, v: f64) -> f64 {
        self.sections.iter_mut().fold(v, |v, s| s.step(v))
    }
}

/// A whole buffer through a fresh filter, rounded back to 16 bits.
#[cfg_attr(not(feature = "pocketsphinx"), allow(dead_code))]
pub fn highpassed(samples: &[i16], hz: f64) -> Vec<i16> {
    let mut f = HighPass::new(hz);
    samples
        .iter()
        .map(|&s| f.step(f64::from(s)).round().clamp(-32768.0, 32767.0) as i16)
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A sine of `hz` at amplitude `amp`, `ms` long, at 16 kHz.
    pub(crate) fn tone(hz: f64, amp: f64, ms: usize) -> Vec<i16> {
        (0..ms * 16)
            .map(|i| (amp * (2.0 * std::f64::consts::PI * hz * i as f64 / 16_000.0).sin()) as i16)
            .collect()
    }

    fn rms(x: &[i16]) -> f64 {
        (x.iter().map(|&s| f64::from(s).powi(2)).sum::<f64>() / x.len() as f64).sqrt()
    }

    #[test]
    fn the_high_pass_takes_a_hum_out_and_leaves_speech_band_tones() {
        let hum = highpassed(&tone(100.0, 8000.0, 500), 250.0);
        let voice = highpassed(&tone(1000.0, 8000.0, 500), 250.0);
        // After the filter's first 100 ms.
        assert!(rms(&hum[1600..]) < 0.1 * rms(&tone(100.0, 8000.0, 400)));
        let kept = rms(&voice[1600..]) / rms(&tone(1000.0, 8000.0, 400));
        assert!((0.9..1.1).contains(&kept), "{kept}");
    }

    #[test]
    fn the_steep_filter_takes_a_tone_an_octave_under_the_corner_out() {
        let through = |mut f: HighPass, hz: f64| {
            let y: Vec<i16> = tone(hz, 8000.0, 500)
                .iter()
                .map(|&s| f.step(f64::from(s)).round() as i16)
                .collect();
            rms(&y[1600..]) / rms(&tone(hz, 8000.0, 400))
        };
        // Butterworth: 1 / sqrt(1 + (corner / f)^(2n)) an octave under.
        assert!((through(HighPass::new(400.0), 200.0) - 0.0624).abs() < 0.01);
        assert!((through(HighPass::steep(400.0), 200.0) - 0.0039).abs() < 0.003);
        assert!((through(HighPass::steep(400.0), 1600.0) - 1.0).abs() < 0.05);
    }

    #[test]
    fn a_stream_in_pieces_is_filtered_as_one_buffer() {
        let x = tone(180.0, 9000.0, 300);
        let mut f = HighPass::new(250.0);
        let streamed: Vec<i16> = x
            .chunks(77)
            .flat_map(|c| {
                c.iter()
                    .map(|&s| f.step(f64::from(s)).round() as i16)
                    .collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(streamed, highpassed(&x, 250.0));
    }
}
