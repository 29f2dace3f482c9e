//! Velocity from positions: NatNet sends none.
//!
//! The estimate is the slope of a least-squares straight line through the
//! last N positions against their frame timestamps (the first-order
//! Savitzky–Golay differentiator, generalised to uneven spacing, so a
//! dropped frame is handled by its timestamp, not assumed away).
//!
//! - Delay: the slope of a line fit is the derivative at the window's mean
//!   time, (N − 1)/2 frames back: 3 frames = 25 ms for N = 7 at 120 Hz.
//! - Noise: with white position noise σ and period T, the slope's standard
//!   deviation is σ / (T·√(Σ(k − k̄)²)) = σ/(T·√28) for N = 7, about 23σ per
//!   second: 0.2 mm of Motive jitter gives ≈ 4.5 mm/s.
//! - Start-up: after a reset (tracking lost, a long gap) the fit uses the
//!   samples it has: zero velocity from one, a difference from two.

use std::collections::VecDeque;

#[derive(Debug, Clone)]
pub struct LineFitVelocity {
    capacity: usize,
    samples: VecDeque<(f64, [f64; 3])>,
}

impl LineFitVelocity {
    pub fn new(window: usize) -> Self {
        let capacity = window.max(2);
        Self {
            capacity,
            samples: VecDeque::with_capacity(capacity),
        }
    }

    pub fn window(&self) -> usize {
        self.capacity
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    pub fn reset(&mut self) {
        self.samples.clear();
    }

    /// Adds a sample (time in seconds) and returns the velocity estimate.
    /// A time that does not move forward restarts the window.
    pub fn push(&mut self, t: f64, p: [f64; 3]) -> [f64; 3] {
        if self.samples.back().is_some_and(|&(last, _)| t <= last) {
            self.samples.clear();
        }
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back((t, p));
        self.velocity()
    }

    pub fn velocity(&self) -> [f64; 3] {
        let n = self.samples.len();
        if n < 2 {
            return [0.0; 3];
        }
        let t0 = self.samples[0].0;
        let mean_t = self.samples.iter().map(|(t, _)| t - t0).sum::<f64>() / n as f64;
        let stt: f64 = self
            .samples
            .iter()
            .map(|(t, _)| (t - t0 - mean_t).powi(2))
            .sum();
        if stt <= 0.0 {
            return [0.0; 3];
        }
        let mut v = [0.0; 3];
        for (axis, out) in v.iter_mut().enumerate() {
            let mean_p = self.samples.iter().map(|(_, p)| p[axis]).sum::<f64>() / n as f64;
            let stp: f64 = self
                .samples
                .iter()
                .map(|(t, p)| (t - t0 - mean_t) * (p[axis] - mean_p))
                .sum();
            *out = stp / stt;
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_velocity_is_recovered_exactly_even_with_a_missing_frame() {
        let mut f = LineFitVelocity::new(7);
        let mut v = [0.0; 3];
        for k in [0, 1, 2, 4, 5, 6, 7, 8] {
            let t = k as f64 / 120.0;
            v = f.push(t, [0.3 * t, -0.1 * t, 1.0]);
        }
        assert!((v[0] - 0.3).abs() < 1e-9 && (v[1] + 0.1).abs() < 1e-9 && v[2].abs() < 1e-9);
    }

    #[test]
    fn the_estimate_lags_a_ramp_change_by_half_the_window() {
        // Constant acceleration a: the slope equals the true velocity at the
        // window's mean time, (N-1)/2 frames before the newest.
        let (a, dt, n) = (0.6, 1.0 / 120.0, 7);
        let mut f = LineFitVelocity::new(n);
        let mut v = [0.0; 3];
        let mut t = 0.0;
        for k in 0..20 {
            t = k as f64 * dt;
            v = f.push(t, [0.5 * a * t * t, 0.0, 0.0]);
        }
        let delayed = a * (t - (n as f64 - 1.0) / 2.0 * dt);
        assert!((v[0] - delayed).abs() < 1e-9, "{} vs {delayed}", v[0]);
    }

    #[test]
    fn one_sample_gives_zero_and_time_going_back_restarts() {
        let mut f = LineFitVelocity::new(5);
        assert_eq!(f.push(1.0, [1.0, 0.0, 0.0]), [0.0; 3]);
        f.push(1.1, [2.0, 0.0, 0.0]);
        assert_eq!(f.push(0.5, [9.0, 0.0, 0.0]), [0.0; 3]);
        assert_eq!(f.len(), 1);
    }
}
