//! MIXB and MAC particles are markers: the grid moves them, second order in time, never into a
//! solid cell.

use glam::Vec3;
use rayon::prelude::*;

use super::sampler::Sampler;
use super::Coupling;
use crate::mac::MacGrid;
use crate::particles::{ParticleClass, Particles};

/// MAC markers are moved every this many steps, a fixed share of them (by stable id) each step,
/// by the time since their last move; MIXB particles, SPH neighbours, every step.
pub const MARKER_CADENCE: u64 = 4;

/// Move this step's markers through the grid's velocity field, second order in time: every MIXB
/// particle by `dt` with its eq. 10 velocity, and the MAC markers whose turn it is
/// ([`MARKER_CADENCE`]) by `dt` plus the time since their last move (`Particles::lag`); the
/// others only age. A move is at most a few SPH steps long, far less than a cell: one that would
/// end outside an open cell, or span more than half a cell, is left to
/// [`MacGrid::advect_markers`] (substeps, sliding along walls). Moved MAC markers take the
/// velocity that moved them (`v = v^{n+1/2}`, `a = 0`); MIXB particles keep the eq. 10
/// velocities set before the SPH step.
pub fn advect(c: &mut Coupling, p: &mut Particles, grid: &MacGrid, dt: f32, step: u64) {
    let turn = step % MARKER_CADENCE;
    c.moving.clear();
    for &i in &c.markers {
        let iu = i as usize;
        if p.class[iu] == ParticleClass::MixB || p.id[iu] as u64 % MARKER_CADENCE == turn {
            c.moving.push(i);
        } else {
            p.lag[iu] += dt;
        }
    }
    let sampler = Sampler::new(grid);
    let h = grid.cell_size();
    let (x, lag, v_half, class) = (&p.x, &p.lag, &p.v_half, &p.class);
    c.marker_x.resize(c.moving.len(), Vec3::ZERO);
    c.marker_v.resize(c.moving.len(), Vec3::ZERO);
    c.moving
        .par_iter()
        .zip(c.marker_x.par_iter_mut().zip(c.marker_v.par_iter_mut()))
        .with_min_len(1024)
        .for_each(|(&i, (xo, vo))| {
            let i = i as usize;
            let x0 = x[i];
            let span = dt + lag[i];
            let t = span as f64;
            let xd = x0.as_dvec3();
            // A MIXB particle drifts with its eq. 10 velocity `½(u^n + u^{n+1})` at `x^n`, the
            // velocity its SPH neighbours saw (trapezoidal in time; the path's spatial change
            // within one acoustic step, far under a cell, is second order and neglected). A MAC
            // marker, moved every few steps, takes the explicit midpoint.
            let v = if class[i] == ParticleClass::MixB {
                v_half[i].as_dvec3()
            } else {
                let v1 = sampler.velocity(xd);
                sampler.velocity(xd + 0.5 * t * v1)
            };
            let target = (xd + t * v).as_vec3();
            if v.abs().max_element() * t < 0.5 * h && grid.is_open(target.as_dvec3()) {
                *xo = target;
                *vo = v.as_vec3();
            } else {
                let mut m = x0;
                grid.advect_markers(std::slice::from_mut(&mut m), t);
                *xo = m;
                *vo = if span > 0.0 {
                    (m - x0) / span
                } else {
                    Vec3::ZERO
                };
            }
        });
    for ((&i, &xn), &v) in c.moving.iter().zip(&c.marker_x).zip(&c.marker_v) {
        let i = i as usize;
        if p.class[i] == ParticleClass::Mac {
            p.v_half[i] = v;
            p.v[i] = v;
            p.a[i] = Vec3::ZERO;
        }
        p.x[i] = xn;
        p.lag[i] = 0.0;
    }
}

/// `mode = "mac"`: every particle is a marker. `old` is scratch for the previous positions.
pub fn advect_all(p: &mut Particles, grid: &MacGrid, dt: f32, old: &mut Vec<Vec3>) {
    old.clear();
    old.extend_from_slice(&p.x);
    grid.advect_markers(&mut p.x, dt as f64);
    let inv_dt = if dt > 0.0 { 1.0 / dt } else { 0.0 };
    p.x.par_iter()
        .zip(old.par_iter())
        .zip(p.v_half.par_iter_mut().zip(p.v.par_iter_mut()))
        .zip(p.a.par_iter_mut())
        .with_min_len(4096)
        .for_each(|(((x, x0), (vh, v)), a)| {
            let vel = (*x - *x0) * inv_dt;
            *vh = vel;
            *v = vel;
            *a = Vec3::ZERO;
        });
}
