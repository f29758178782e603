//! Particles ← grid: MIXB data (eq. 10), the MIXA blend (eq. 11), and MIXB pressure and density
//! after the SPH step.
//!
//! The grid velocity is sampled at each MIXA/MIXB particle before (`u^n`) and after (`u^{n+1}`)
//! the grid step. MIXB particles, the SPH neighbours of the MIXA particles, take
//! `a^n = (u^{n+1} − u^n)/dt` and `v^{n+1/2} = u^n + a^n·dt/2` (eq. 10); in this step's SPH sums
//! they show the grid's new velocity `u^{n+1}`, the "late" value the paper notes (the grid has
//! already been moved by the band this step; the band's continuity equation then sees where the
//! grid is going, as a kick-then-drift pair would). MIXA particles
//! take `v^{n+1/2} = (1 − β)·v_SPH^{n+1/2} + β·u^{n+1}(x)`, `β = (l − y)/(2h)` (eq. 11): the MAC
//! part after the grid step, the SPH part after the leap-frog kick; the drift uses the blend.

use glam::Vec3;
use rayon::prelude::*;

use super::classes::grid_pressure;
use super::sampler::Sampler;
use super::Coupling;
use crate::mac::MacGrid;
use crate::particles::{DisjointWrites, ParticleClass, Particles};
use crate::sph::Tait;

/// Before the grid step: `u^n` at every MIXB particle (eq. 10 needs it; MIXA does not).
pub fn sample_before(c: &mut Coupling, p: &Particles, grid: &MacGrid) {
    let sampler = Sampler::new(grid);
    let (x, class) = (&p.x, &p.class);
    c.grid_before.resize(c.mix.len(), Vec3::ZERO);
    c.mix
        .par_iter()
        .zip(c.grid_before.par_iter_mut())
        .with_min_len(512)
        .for_each(|(&i, u)| {
            let i = i as usize;
            if class[i] == ParticleClass::MixB {
                *u = sampler.velocity(x[i].as_dvec3()).as_vec3();
            }
        });
}

/// After the grid step: eq. 10 for MIXB, and the MAC part `u^{n+1}` of the MIXA blend with its
/// weight `β` (at the particle's height at time `n`).
pub fn mixb_and_mac_part(c: &mut Coupling, p: &mut Particles, grid: &MacGrid, dt: f32) {
    let band = &c.band;
    let sampler = Sampler::new(grid);
    let n = c.mix.len();
    c.grid_after.resize(n, Vec3::ZERO);
    c.beta.resize(n, 0.0);
    let inv_dt = if dt > 0.0 { 1.0 / dt } else { 0.0 };
    let (x, class) = (&p.x, &p.class);
    let v = DisjointWrites::new(&mut p.v);
    let v_half = DisjointWrites::new(&mut p.v_half);
    let a = DisjointWrites::new(&mut p.a);
    c.mix
        .par_iter()
        .zip(c.grid_before.par_iter())
        .zip(c.grid_after.par_iter_mut().zip(c.beta.par_iter_mut()))
        .with_min_len(512)
        .for_each(|((&i, &u0), (after, beta))| {
            let i = i as usize;
            let u1 = sampler.velocity(x[i].as_dvec3()).as_vec3();
            *after = u1;
            if class[i] == ParticleClass::MixA {
                *beta = band.beta(x[i]);
            } else {
                *beta = 0.0;
                // SAFETY: the mix list holds each particle once; `i` is in bounds (indexing `class`,
                // as long as every particle array, checked it).
                unsafe {
                    *v.at(i) = u1;
                    *v_half.at(i) = 0.5 * (u0 + u1);
                    *a.at(i) = (u1 - u0) * inv_dt;
                }
            }
        });
}

/// After the leap-frog: the SPH part of eq. 11 for MIXA. The kick gave `v_SPH^{n+1/2}` and the
/// drift moved the particle with it; the blend replaces the velocity and corrects the drift by
/// `dt·(v_blend − v_SPH)`.
pub fn blend(c: &Coupling, p: &mut Particles, dt: f32) {
    let class = &p.class;
    let x = DisjointWrites::new(&mut p.x);
    let v_half = DisjointWrites::new(&mut p.v_half);
    c.mix
        .par_iter()
        .zip(c.beta.par_iter().zip(c.grid_after.par_iter()))
        .with_min_len(1024)
        .for_each(|(&i, (&beta, &u1))| {
            let i = i as usize;
            if class[i] != ParticleClass::MixA {
                return;
            }
            // SAFETY: the mix list holds each particle once; `i` is in bounds (indexing `class`,
            // as long as every particle array, checked it).
            let (x_i, vh_i) = unsafe { (x.at(i), v_half.at(i)) };
            let v_sph = *vh_i;
            let v = (1.0 - beta) * v_sph + beta * u1;
            *x_i += (v - v_sph) * dt;
            *vh_i = v;
        });
}

/// After the SPH step (the old values were needed in it): MIXB pressure from the grid at the new
/// positions (`ρ0·p/ρ`), density by the inverse of eq. 6. MIXA keeps its continuity density; its
/// pressure follows from eq. 6 in the next step's pressure stage. (Blending the MIXA density
/// towards the grid's, like its velocity, was tried: it pulled the band's pressure towards the
/// grid's hydrostatic one every step and fed a slow rise of the band, 0.6 J over 0.75 s on the
/// coarse drop, so it is not done.) In a step whose band moved a column ([`Band::changed`]) MIXB
/// keeps the density it had: that step's projection solves for another set of cells, and its
/// pressure carries the impulse that takes the freed cells' divergence out, not the liquid's
/// pressure (on the dam break over a cylinder with a 0.04 m band, MIXB's density jumped by up to
/// 4 kg/m³, 2.5 kPa, for the one step, and the third jump tripped the energy check).
///
/// [`Band::changed`]: super::band::Band::changed
pub fn mixb_pressure_density(c: &Coupling, p: &mut Particles, grid: &MacGrid, tait: &Tait) {
    if !c.band.changed.is_empty() {
        return;
    }
    let t = *tait;
    let (x, class) = (&p.x, &p.class);
    let pr = DisjointWrites::new(&mut p.p);
    let rho = DisjointWrites::new(&mut p.rho);
    c.mix.par_iter().with_min_len(512).for_each(|&i| {
        let i = i as usize;
        if class[i] == ParticleClass::MixB {
            let pg = grid_pressure(grid, &t, x[i]);
            // SAFETY: the mix list holds each particle once; `i` is in bounds (indexing `class`,
            // as long as every particle array, checked it).
            unsafe {
                *pr.at(i) = pg;
                *rho.at(i) = t.density(pg);
            }
        }
    });
}
