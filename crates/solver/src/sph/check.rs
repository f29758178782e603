//! Blow-up detection: after every step each particle's position, half-step velocity and density
//! must be finite, its speed under the limit (twice the speed of sound) and under one kernel
//! support per step, its density within `[0.3, 3]·ρ0`, and it must lie in the fluid region. The
//! first particle that fails is reported with the quantity at fault, so a run that goes wrong
//! says where and how instead of drawing NaNs.

use std::fmt;

use glam::Vec3;
use rayon::prelude::*;

use crate::particles::{ParticleClass, Particles};
use crate::sph::boundary::Walls;

/// A step that produced a non-finite or runaway value.
#[derive(Clone, Debug)]
pub struct BlowUp {
    pub step: u64,
    pub time: f64,
    /// Stable particle id (its index at creation).
    pub particle: u32,
    /// Names of the sets it belongs to.
    pub sets: Vec<String>,
    pub class: ParticleClass,
    /// The quantity at fault and its value.
    pub quantity: String,
}

impl fmt::Display for BlowUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sets = if self.sets.is_empty() {
            "none".to_string()
        } else {
            self.sets.join(", ")
        };
        write!(
            f,
            "numerical blow-up at step {} (t = {:.6} s): particle {} (set {}, class {}): {}",
            self.step,
            self.time,
            self.particle,
            sets,
            self.class.name(),
            self.quantity
        )
    }
}

impl std::error::Error for BlowUp {}

/// The bounds a step's particles must keep.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Speed above which a run is blown up, m/s.
    pub speed: f32,
    /// The kernel's support, metres: no particle may move further in one step.
    pub support: f32,
    /// The step just taken, seconds.
    pub dt: f32,
    /// Rest density `ρ0`, kg/m³.
    pub rho0: f32,
}

/// The first particle out of bounds: its index and the quantity at fault.
#[derive(Clone, Debug)]
pub struct Fault {
    pub index: usize,
    pub quantity: String,
}

/// The first particle (by index) that breaks `limits` or leaves the fluid region, if any.
pub fn first_fault(p: &Particles, walls: &Walls, limits: Limits) -> Option<Fault> {
    let limit2 = limits.speed * limits.speed;
    let rho0 = limits.rho0;
    // A particle that moves further than the kernel's support in one step has skipped
    // over its neighbours: the step is invalid whatever the wall guard did with it.
    let support = limits.support;
    let dt = limits.dt;
    let reach2 = (support / dt.max(f32::MIN_POSITIVE)).powi(2);
    let speed2 = limit2.min(reach2);
    // Every test without a branch (`&`, not `&&`; NaN fails each comparison), so a chunk is
    // one straight pass; the first failing particle is looked for only once one fails.
    let ok = |x: Vec3, v: Vec3, r: f32| {
        let v2 = v.length_squared();
        (v2 <= speed2) & (r >= 0.3 * rho0) & (r <= 3.0 * rho0) & x.is_finite()
    };
    let all_ok =
        p.x.par_chunks(4096)
            .zip(p.v_half.par_chunks(4096).zip(p.rho.par_chunks(4096)))
            .all(|(xs, (vs, rs))| {
                let fine = xs
                    .iter()
                    .zip(vs.iter().zip(rs))
                    .fold(true, |acc, (&x, (&v, &r))| acc & ok(x, v, r));
                fine && xs.iter().all(|&x| walls.is_fluid(x))
            });
    if all_ok {
        return None;
    }
    let i = (0..p.len())
        .into_par_iter()
        .with_min_len(4096)
        .find_first(|&i| {
            let (x, v, r) = (p.x[i], p.v_half[i], p.rho[i]);
            !ok(x, v, r) || !walls.is_fluid(x)
        })?;
    let (x, v, r) = (p.x[i], p.v_half[i], p.rho[i]);
    let quantity = if !x.is_finite() {
        format!("position = {:?} is not finite", x.to_array())
    } else if !v.is_finite() {
        format!("velocity = {:?} is not finite", v.to_array())
    } else if !r.is_finite() {
        format!("density = {r} is not finite")
    } else if v.length_squared() > limit2 {
        format!(
            "speed = {:.3} m/s exceeds the limit {:.3} m/s (twice the speed of sound)",
            v.length(),
            limits.speed
        )
    } else if v.length_squared() > reach2 {
        format!(
            "displacement in one step = {:.4} m exceeds the kernel support {support:.4} m (dt = {:.3e} s)",
            v.length() * dt,
            dt
        )
    } else if !(0.3 * rho0..=3.0 * rho0).contains(&r) {
        format!("density = {r:.3} kg/m³ is outside [0.3, 3]·ρ0")
    } else {
        format!("position = {:?} is outside the fluid region", x.to_array())
    };
    Some(Fault { index: i, quantity })
}

/// The fastest particle's index (its half-step speed; the first of equals), 0 for none.
pub fn fastest(p: &Particles) -> usize {
    p.v_half
        .par_iter()
        .enumerate()
        .map(|(i, v)| (v.length_squared(), i))
        .reduce(
            || (f32::NEG_INFINITY, usize::MAX),
            |a, b| {
                if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                    b
                } else {
                    a
                }
            },
        )
        .1
        .min(p.len().saturating_sub(1))
}
