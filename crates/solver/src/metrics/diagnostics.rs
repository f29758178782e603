//! What a run is judged by, summed over the particles: kinetic, potential and elastic energy,
//! total mass, density error, the fastest speed, particles per class and the gauges' heights. Energies and mass are fixed-order sums
//! ([`fixed_sum`]), so they do not depend on the thread count and a budget compares like with
//! like.

use rayon::prelude::*;

use crate::gauge::{Gauge, GaugeFrame};
use crate::particles::{fixed_sum, ParticleClass};
use crate::world::World;

impl World {
    /// Particles per class.
    pub fn class_counts(&self) -> [usize; 4] {
        self.particles
            .class
            .par_iter()
            .with_min_len(4096)
            .fold(
                || [0usize; 4],
                |mut c, k| {
                    c[*k as usize] += 1;
                    c
                },
            )
            .reduce(
                || [0; 4],
                |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]],
            )
    }

    /// Free-surface height at each gauge, metres.
    pub fn gauge_heights(&self) -> Vec<f32> {
        self.gauges.iter().map(|g| self.gauge_height(g)).collect()
    }

    /// What this world's gauges read besides the particles.
    pub fn gauge_frame(&self) -> GaugeFrame<'_> {
        GaugeFrame {
            kernel: &self.kernel,
            rho0: self.tait.rho0,
            container: &self.walls.container,
            spacing: self.params.spacing,
        }
    }

    /// Free-surface height at a gauge of this world (its own or another), metres.
    pub fn gauge_height(&self, g: &Gauge) -> f32 {
        g.height(&self.particles, &self.gauge_frame())
    }

    /// `(max |ρ/ρ0 − 1|, mean |ρ/ρ0 − 1|)` over SPH-treated particles.
    pub fn density_error(&self) -> (f64, f64) {
        let rho0 = self.tait.rho0 as f64;
        let p = &self.particles;
        let (max, sum, n) = p
            .rho
            .par_iter()
            .zip(p.class.par_iter())
            .with_min_len(4096)
            .filter(|(_, c)| c.is_sph_treated())
            .map(|(&r, _)| {
                let e = (r as f64 / rho0 - 1.0).abs();
                (e, e, 1usize)
            })
            .reduce(
                || (0.0, 0.0, 0),
                |a, b| (a.0.max(b.0), a.1 + b.1, a.2 + b.2),
            );
        (max, if n > 0 { sum / n as f64 } else { 0.0 })
    }

    /// The fastest particle's speed at the whole step, m/s.
    pub fn max_speed(&self) -> f32 {
        self.particles
            .v
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, f32::max)
    }

    /// Kinetic energy `Σ ½ m |v|²` at the whole step, joules.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        fixed_sum(p.len(), |i| {
            0.5 * p.mass[i] as f64 * p.v[i].length_squared() as f64
        })
    }

    /// Potential energy in the declared gravity (0 without gravity), joules.
    pub fn potential_energy(&self) -> f64 {
        self.effects.gravity.map_or(0.0, |g| {
            g.potential_energy(&self.particles.x, &self.particles.mass)
        })
    }

    /// Elastic energy held in the compression of the liquid (eq. 6), joules: `Σ m_i e(ρ_i)` over
    /// the particles whose density evolves (every class but the MAC markers, whose density is
    /// the grid's). A weakly compressible liquid released from rest gives some of it back as
    /// kinetic energy, so an energy budget counts it at the start.
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let t = self.tait;
        fixed_sum(p.len(), |i| {
            if p.class[i] == ParticleClass::Mac {
                0.0
            } else {
                p.mass[i] as f64 * t.elastic_energy(p.rho[i])
            }
        })
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        let m = &self.particles.mass;
        fixed_sum(m.len(), |i| m[i] as f64)
    }
}
