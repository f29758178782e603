//! Gravity: a uniform body acceleration `g` on every particle the SPH solver moves,
//! and the body force of the MAC grid.

use glam::Vec3;
use rayon::prelude::*;

use crate::particles::ParticleClass;

#[derive(Clone, Copy, Debug)]
pub struct Gravity {
    /// Acceleration, m/s².
    pub g: Vec3,
}

impl Gravity {
    /// Add `g` to the acceleration of SPH-treated particles.
    pub fn apply(&self, a: &mut [Vec3], class: &[ParticleClass]) {
        let g = self.g;
        a.par_iter_mut()
            .zip(class.par_iter())
            .with_min_len(4096)
            .for_each(|(a, c)| {
                if c.is_sph_treated() {
                    *a += g;
                }
            });
    }

    /// Potential energy `−Σ m g·x`, joules (zero at the origin).
    pub fn potential_energy(&self, x: &[Vec3], mass: &[f32]) -> f64 {
        let g = self.g;
        crate::particles::fixed_sum(x.len(), |i| -(mass[i] as f64) * (g.dot(x[i]) as f64))
    }
}
