//! The process model: the random walk of the shapes, its normals drawn a
//! block at a time (see `normals`).

use super::{for_shape_parts, ParticleSet, WALK_BLOCK};
use crate::kernels;
use crate::normals::{self, NormalStream};
use crate::params::FilterParams;
use rand::Rng;
use std::f64::consts::PI;
use std::ops::Range;

impl ParticleSet {
    /// The process model: a random walk of ϑ₁, ϑ₂ (mod π) and r (clamped) with the
    /// given step sizes; a move that would break the minimum separation is refused.
    pub(crate) fn diffuse<R: Rng>(
        &mut self,
        rng: &mut R,
        sigma_theta: f64,
        sigma_r: f64,
        p: &FilterParams,
    ) {
        if sigma_theta == 0.0 && sigma_r == 0.0 {
            return;
        }
        // One draw of the filter's generator keys every normal of this step;
        // each block of particles has its own streams (see `normals`), drawn
        // a pass at a time into buffers that stay in L1.
        let key: u64 = rng.random();
        let walk = |first_block: usize, [t1, t2, r]: [&mut [f64]; 3]| {
            let mut z = [[0.0; normals::PASS]; 3];
            for (b, range) in blocks(t1.len()).enumerate() {
                let block = 3 * (first_block + b) as u64;
                let mut streams =
                    [(0, sigma_theta), (1, sigma_theta), (2, sigma_r)].map(|(i, sigma)| {
                        NormalStream::new(normals::block_seed(key, block + i), sigma)
                    });
                let mut start = range.start;
                while start < range.end {
                    let end = (start + normals::PASS).min(range.end);
                    let len = end - start;
                    for (stream, z) in streams.iter_mut().zip(z.iter_mut()) {
                        stream.fill(&mut z[..len]);
                    }
                    let [z1, z2, zr] = &mut z;
                    // |z| ≤ 5.8: only a huge σ_ϑ can step π or more; fold such
                    // steps to (−π, π), so one wrap in the walk suffices.
                    if sigma_theta * 5.8 >= PI {
                        kernels::fold_steps(&mut z1[..len]);
                        kernels::fold_steps(&mut z2[..len]);
                    }
                    kernels::random_walk_shapes(
                        [&mut t1[start..end], &mut t2[start..end], &mut r[start..end]],
                        [&z1[..len], &z2[..len], &zr[..len]],
                        p.r_min,
                        p.min_sep,
                    );
                    start = end;
                }
            }
        };
        let shapes = [
            &mut self.f.theta1[..],
            &mut self.f.theta2[..],
            &mut self.f.r[..],
        ];
        for_shape_parts(self.threads, shapes, |start, s| walk(start / WALK_BLOCK, s));
        self.matrices.current = false;
    }
}

/// The blocks of `WALK_BLOCK` particles covering 0..n.
fn blocks(n: usize) -> impl Iterator<Item = Range<usize>> {
    (0..n.div_ceil(WALK_BLOCK)).map(move |b| b * WALK_BLOCK..((b + 1) * WALK_BLOCK).min(n))
}
