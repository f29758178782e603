//! Particle sets as a whole: their mass, centre of mass and mean velocity, and new sets from a
//! selection. A set is one bit of [`Particles::sets`]; membership travels with the particle
//! through reordering and class changes, so a set follows its liquid wherever it goes.

use glam::DVec3;
use rayon::prelude::*;

use super::command::Region;
use crate::particles::Particles;

/// The most sets a run can have (one bit each of a `u64`).
pub const MAX_SETS: usize = 64;

/// One set at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SetStats {
    /// Particles in the set.
    pub count: usize,
    /// Total mass, kg.
    pub mass: f64,
    /// Centre of mass, metres (NaN for an empty set).
    pub com: DVec3,
    /// Velocity of the centre of mass `Σ m v / Σ m` at the whole step, m/s (NaN when empty).
    pub velocity: DVec3,
}

/// The first `n` sets' statistics, in one pass over the particles.
pub fn stats(p: &Particles, n: usize) -> Vec<SetStats> {
    let n = n.min(MAX_SETS);
    if n == 0 {
        return Vec::new();
    }
    // Per set: count, mass, Σ m x, Σ m v; fixed chunks summed in order, so the result does not
    // depend on how the threads shared the work.
    const CHUNK: usize = 8192;
    let zero = vec![(0usize, 0.0f64, DVec3::ZERO, DVec3::ZERO); n];
    let bits = mask(n);
    let parts: Vec<_> = (0..p.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut acc = zero.clone();
            for i in c * CHUNK..((c + 1) * CHUNK).min(p.len()) {
                let mut b = p.sets[i] & bits;
                let m = p.mass[i] as f64;
                while b != 0 {
                    let a = &mut acc[b.trailing_zeros() as usize];
                    b &= b - 1;
                    a.0 += 1;
                    a.1 += m;
                    a.2 += m * p.x[i].as_dvec3();
                    a.3 += m * p.v[i].as_dvec3();
                }
            }
            acc
        })
        .collect();
    let mut sums = zero;
    for part in parts {
        for (x, y) in sums.iter_mut().zip(part) {
            x.0 += y.0;
            x.1 += y.1;
            x.2 += y.2;
            x.3 += y.3;
        }
    }
    sums.into_iter()
        .map(|(count, mass, mx, mv)| SetStats {
            count,
            mass,
            com: mx / mass,
            velocity: mv / mass,
        })
        .collect()
}

/// The bits of the first `n` sets.
fn mask(n: usize) -> u64 {
    if n >= 64 {
        u64::MAX
    } else {
        (1u64 << n) - 1
    }
}

/// Add every particle inside `region` to set `bit`; returns how many joined.
pub fn select(p: &mut Particles, region: &Region, bit: u64) -> usize {
    p.sets
        .par_iter_mut()
        .zip(p.x.par_iter())
        .with_min_len(4096)
        .map(|(s, x)| {
            if region.contains(*x) {
                *s |= bit;
                1
            } else {
                0
            }
        })
        .sum()
}

/// Whether any particle lies inside `region`.
pub fn any_inside(p: &Particles, region: &Region) -> bool {
    p.x.par_iter().any(|x| region.contains(*x))
}
