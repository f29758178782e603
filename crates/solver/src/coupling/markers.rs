//! MIXB and MAC particles are markers: the grid moves them, second order in time, never into a
//! solid cell.

use glam::Vec3;
use rayon::prelude::*;

use super::sampler::Sampler;
use super::Coupling;
use crate::mac::MacGrid;
use crate::particles::{DisjointWrites, ParticleClass, Particles};

/// MAC markers are moved every this many steps, a fixed share of them (by stable id) each step,
/// by the time since their last move; MIXB particles, SPH neighbours, every step.
pub const MARKER_CADENCE: u64 = 8;

/// Move this step's markers through the grid's velocity field, second order in time: every MIXB
/// particle by `dt` with its eq. 10 velocity, and the MAC markers whose turn it is
/// ([`MARKER_CADENCE`]) by `dt` plus the time since their last move (`Particles::lag`); the
/// others only age. A move is at most a few SPH steps long, far less than a cell: one that would
/// end outside an open cell, or span more than half a cell, is left to
/// [`MacGrid::advect_markers`] (substeps, sliding along walls). Moved MAC markers take the
/// velocity that moved them (`v = v^{n+1/2}`, `a = 0`); MIXB particles keep the eq. 10
/// velocities set before the SPH step. One parallel pass over the markers, each writing only its
/// own particle.
pub fn advect(c: &Coupling, p: &mut Particles, grid: &MacGrid, dt: f32, step: u64) {
    let turn = step % MARKER_CADENCE;
    let sampler = Sampler::new(grid);
    let (id, class) = (&p.id, &p.class);
    let x = DisjointWrites::new(&mut p.x);
    let lag = DisjointWrites::new(&mut p.lag);
    let v_half = DisjointWrites::new(&mut p.v_half);
    let v_out = DisjointWrites::new(&mut p.v);
    let a_out = DisjointWrites::new(&mut p.a);
    c.markers.par_iter().with_min_len(1024).for_each(|&i| {
        let i = i as usize;
        // SAFETY (all `at(i)` below): the marker list holds each particle once; `i` is in bounds
        // (indexing `class`, as long as every particle array, checked it).
        let lag_i = unsafe { lag.at(i) };
        let mixb = class[i] == ParticleClass::MixB;
        if !mixb && id[i] as u64 % MARKER_CADENCE != turn {
            *lag_i += dt;
            return;
        }
        let x_i = unsafe { x.at(i) };
        let vh_i = unsafe { v_half.at(i) };
        let x0 = *x_i;
        let span = dt + *lag_i;
        // A MIXB particle drifts with its eq. 10 velocity `½(u^n + u^{n+1})` at `x^n`, the
        // velocity its SPH neighbours saw (trapezoidal in time; the path's spatial change within
        // one acoustic step, far under a cell, is second order and neglected). A MAC marker,
        // moved every few steps, takes the explicit midpoint.
        let vel = if mixb {
            vh_i.as_dvec3()
        } else {
            midpoint(&sampler, x0, span)
        };
        let (xn, vn) = travel(grid, x0, vel, span);
        if !mixb {
            *vh_i = vn;
            unsafe {
                *v_out.at(i) = vn;
                *a_out.at(i) = Vec3::ZERO;
            }
        }
        *x_i = xn;
        *lag_i = 0.0;
    });
}

/// The explicit midpoint velocity of a move from `x` through `span` seconds of the grid's flow.
#[inline]
pub(crate) fn midpoint(sampler: &Sampler, x: Vec3, span: f32) -> glam::DVec3 {
    let (xd, t) = (x.as_dvec3(), span as f64);
    let v1 = sampler.velocity(xd);
    sampler.velocity(xd + 0.5 * t * v1)
}

/// A marker's move from `x0` with velocity `vel` for `span` seconds: the new position and the
/// velocity that moved it. A move longer than half a cell, or one that would end outside an open
/// cell, is left to [`MacGrid::advect_markers`] (substeps, sliding along walls).
#[inline]
pub(crate) fn travel(grid: &MacGrid, x0: Vec3, vel: glam::DVec3, span: f32) -> (Vec3, Vec3) {
    let t = span as f64;
    let target = (x0.as_dvec3() + t * vel).as_vec3();
    if vel.abs().max_element() * t < 0.5 * grid.cell_size() && grid.is_open(target.as_dvec3()) {
        (target, vel.as_vec3())
    } else {
        let mut m = x0;
        grid.advect_markers(std::slice::from_mut(&mut m), t);
        let vn = if span > 0.0 {
            (m - x0) / span
        } else {
            Vec3::ZERO
        };
        (m, vn)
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
