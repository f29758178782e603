//! An animator's timed force: a uniform acceleration on the SPH-treated particles of one set,
//! on during `[start, end)` of simulated time (the scene's `[[force]]`). The work it does is
//! accumulated, so energy budgets can account for it.

use glam::Vec3;
use rayon::prelude::*;

use crate::particles::ParticleClass;

#[derive(Clone, Debug)]
pub struct TimedForce {
    /// Name of the particle set it pushes.
    pub set: String,
    /// Membership bit of that set.
    pub bit: u64,
    /// Acceleration, m/s².
    pub accel: Vec3,
    /// Simulated times it starts and ends, seconds.
    pub start: f64,
    pub end: f64,
}

impl TimedForce {
    /// Whether the force acts at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.end
    }

    /// Add the acceleration to the set's SPH-treated particles.
    pub fn apply(&self, a: &mut [Vec3], sets: &[u64], class: &[ParticleClass]) {
        let (acc, bit) = (self.accel, self.bit);
        a.par_iter_mut()
            .zip(sets.par_iter().zip(class.par_iter()))
            .with_min_len(4096)
            .for_each(|(a, (&s, c))| {
                if s & bit != 0 && c.is_sph_treated() {
                    *a += acc;
                }
            });
    }

    /// The work done in a leap-frog step of `dt` on the particles it pushed, `Σ m_i a·v_i·dt`
    /// with `v` the half-step velocity that drifts them (force times displacement), J.
    pub fn work(
        &self,
        v_half: &[Vec3],
        mass: &[f32],
        sets: &[u64],
        class: &[ParticleClass],
        dt: f32,
    ) -> f64 {
        let (acc, bit) = (self.accel, self.bit);
        v_half
            .par_iter()
            .zip(mass.par_iter())
            .zip(sets.par_iter().zip(class.par_iter()))
            .with_min_len(4096)
            .map(|((v, &m), (&s, c))| {
                if s & bit != 0 && c.is_sph_treated() {
                    m as f64 * acc.dot(*v) as f64 * dt as f64
                } else {
                    0.0
                }
            })
            .sum()
    }
}
