//! Particle sets as a whole: their mass, centre of mass and mean velocity, and new sets from a
//! selection. A set is one bit of [`Particles::sets`]; membership travels with the particle
//! through reordering and class changes, so a set follows its liquid wherever it goes.
//!
//! Here too are the world's set commands, as the animator's controller applies them: start or
//! stop the force on a set (the world keeps them, [`crate::effects::timed_force::Forces`]) and
//! add a set.

use glam::DVec3;
use rayon::prelude::*;

use crate::effects::timed_force::{self, Push, TimedForce, Until};
use crate::geometry::Region;
use crate::particles::Particles;
use crate::world::World;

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

// The sets and the forces on them, as the animator's controller changes them: each call either
// changes what it says or, with an error naming the problem, nothing.
impl World {
    /// The index of the set named `name`.
    pub fn set_index(&self, name: &str) -> Result<usize, String> {
        self.sets
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| format!("unknown set `{name}` (sets: {})", self.sets.join(", ")))
    }

    /// Start a force on the set named `set`, replacing the one it had; returns what started.
    /// A force in newtons is spread over the set's mass as it is now.
    pub fn start_force(&mut self, set: &str, push: Push, until: Until) -> Result<String, String> {
        let k = self.set_index(set)?;
        let (accel, how) = match push {
            Push::Accel(a) => (a, String::new()),
            Push::Newton(f) => {
                let m = stats(&self.particles, k + 1)[k].mass;
                if m <= 0.0 {
                    return Err(format!("set `{set}` holds no particle"));
                }
                (
                    (f.as_dvec3() / m).as_vec3(),
                    format!(" ({:?} N over {m:.4} kg)", f.to_array()),
                )
            }
        };
        if !accel.is_finite() || accel.length() > timed_force::MAX_ACCEL {
            return Err(format!(
                "the acceleration {:?} m/s² exceeds {} m/s²",
                accel.to_array(),
                timed_force::MAX_ACCEL
            ));
        }
        let until = match until {
            Until::Stopped => None,
            Until::For(d) => Some(self.time + d),
            Until::At(t) => Some(t),
        };
        self.forces.start(TimedForce {
            set: set.to_string(),
            bit: 1u64 << k,
            accel,
            until,
        });
        let end = until.map_or("until stopped".to_string(), |u| format!("until t = {u} s"));
        Ok(format!(
            "force on `{set}`: {:?} m/s²{how} {end}",
            accel.to_array()
        ))
    }

    /// Stop the force on the set named `set`.
    pub fn stop_force(&mut self, set: &str) -> Result<String, String> {
        let bit = 1u64 << self.set_index(set)?;
        if !self.forces.stop(bit) {
            return Err(format!("no force acts on `{set}`"));
        }
        Ok(format!("stopped the force on `{set}`"))
    }

    /// Stop every force.
    pub fn stop_all_forces(&mut self) -> String {
        let names: Vec<String> = self
            .forces
            .stop_all()
            .into_iter()
            .map(|s| format!("`{s}`"))
            .collect();
        if names.is_empty() {
            "no force was acting".into()
        } else {
            format!("stopped the forces on {}", names.join(", "))
        }
    }

    /// Add a set named `name` of the particles inside `region`.
    pub fn select(&mut self, name: &str, region: &Region) -> Result<String, String> {
        if self.sets.iter().any(|s| s == name) {
            return Err(format!("a set named `{name}` exists already"));
        }
        if self.sets.len() >= MAX_SETS {
            return Err(format!("a run has at most {} sets", MAX_SETS));
        }
        if !any_inside(&self.particles, region) {
            return Err("the region holds no particle".into());
        }
        let bit = 1u64 << self.sets.len();
        let n = select(&mut self.particles, region, bit);
        self.sets.push(name.to_string());
        Ok(format!("set `{name}`: {n} particles"))
    }
}
