//! Time integration of the SPH-treated particles: the adaptive step, the leap-frog kick and
//! drift (eq. 8 of the paper) and the wall guard with the next step's velocity estimate.

use glam::Vec3;
use rayon::prelude::*;

use crate::particles::Particles;
use crate::sph::boundary::Walls;

/// What bounds the step.
#[derive(Clone, Copy, Debug)]
pub struct StepBounds {
    /// Smoothing length `h`, metres.
    pub h: f32,
    /// Speed of sound `c0`, m/s.
    pub c0: f32,
    /// Courant factor of the acoustic limit.
    pub cfl: f32,
    /// Upper bound, seconds.
    pub max_dt: f32,
}

/// `dt = min(max_dt, cfl·h/(c0 + v_max), 0.25·sqrt(h/a_max))` over the SPH-treated particles.
pub fn choose_dt(p: &Particles, b: StepBounds) -> f32 {
    let (v2, a2) =
        p.v.par_iter()
            .zip(p.a.par_iter())
            .zip(p.class.par_iter())
            .with_min_len(4096)
            .filter(|(_, c)| c.is_sph_treated())
            .map(|((v, a), _)| (v.length_squared(), a.length_squared()))
            .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
    let mut dt = b.max_dt.min(b.cfl * b.h / (b.c0 + v2.sqrt()));
    if a2 > 0.0 {
        dt = dt.min(0.25 * (b.h / a2.sqrt()).sqrt());
    }
    dt
}

/// Leap-frog (eq. 8) with a variable step: `v^{n+1/2} = v^{n−1/2} + ½(dt_{n−1} + dt_n)·a^n`,
/// `x^{n+1} = x^n + dt_n·v^{n+1/2}`, `ρ^{n+1} = max(ρ_floor, ρ^n + dt_n·((dρ/dt)^n + 2 v^{n+1/2}·G^n))`
/// with `G = Σ_b ψ ∇W_ib` the walls' kernel gradient, on the SPH-treated particles.
///
/// The walls' compression is taken with the velocity that drifts the particle, so it is
/// the change of the wall kernel sum over the drift and the wall acts as a potential. Taken
/// with the whole-step estimate `v^n` it lags the motion: a particle bouncing off a wall is
/// compressed too little on the way in and pushed too long on the way out. In
/// `scenes/hard/corner_jet.toml` a lone splash particle between the two close side walls
/// gained 15–30 % of its speed at every bounce until it passed 2 c0.
pub fn leapfrog(p: &mut Particles, dt: f32, dt_prev: f32, rho_floor: f32) {
    let kick = 0.5 * (dt_prev + dt);
    p.v_half
        .par_iter_mut()
        .zip(p.a.par_iter())
        .zip(p.x.par_iter_mut())
        .zip(p.rho.par_iter_mut().zip(p.drho.par_iter()))
        .zip(p.class.par_iter().zip(p.wall_grad.par_iter()))
        .with_min_len(4096)
        .for_each(|((((vh, a), x), (rho, drho)), (c, g))| {
            if c.is_sph_treated() {
                *vh += *a * kick;
                *x += *vh * dt;
                *rho = (*rho + (*drho + 2.0 * vh.dot(*g)) * dt).max(rho_floor);
            }
        });
}

/// Put back anything that left the fluid region; then estimate `v^{n+1}` for the next step's
/// forces: `v^{n+1} ≈ v^{n+1/2} + ½dt_n·a^n` ("half a step ahead"). Returns how many particles
/// the guard put back.
pub fn guard_walls(p: &mut Particles, walls: &Walls, dt: f32) -> usize {
    p.x.par_iter_mut()
        .zip(p.v_half.par_iter_mut())
        .zip(p.v.par_iter_mut().zip(p.a.par_iter()))
        .with_min_len(4096)
        .map(
            |((x, vh), (v, a)): ((&mut Vec3, &mut Vec3), (&mut Vec3, &Vec3))| {
                let fixed = walls.guard(x, vh);
                *v = *vh + *a * (0.5 * dt);
                fixed as usize
            },
        )
        .sum()
}
