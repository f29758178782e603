//! The mixed MAC–SPH step (section 4 of the paper, figure 3): the grid runs the deep bulk, SPH
//! the band under the free surface, and the MIXA and MIXB layers couple them.
//!
//! reorder → band (columns follow the surface, are released or taken back) → classify by
//! height → neighbours → (shepard) → pressure (eq. 6) → (normals) → timestep → nodes: grid ←
//! SPH at the fixed nodes (eq. 9) → MAC step (beside the far share of the neighbour pass) → MIXB ← grid (eq. 10) and the MAC
//! part of the MIXA blend (eq. 11) → sph_forces (the share near MIXB) → (instruments) → (gravity) → (forces) →
//! (xsph) → integrate (eq. 8) → SPH part of the MIXA blend (eq. 11) → markers moved by the
//! grid → MIXB pressure from the grid → walls → checks

use crate::coupling::band::Readings;
use crate::coupling::{self, from_grid};
use crate::particles::ParticleClass;
use crate::sph::check::BlowUp;
use crate::sph::terms::{Pass, PassTerms};
use crate::sph::{self, Neighbourhood, Share};
use crate::stage::Stage::{self, *};
use crate::world::World;

use super::sph::{choose_dt, forces_pass, shared, wall_pressure, Take};

/// The stages of a mixed step, in order.
pub(crate) fn stages(w: &World) -> Vec<Stage> {
    let fx = &w.effects;
    let mut v = vec![Reorder, Band, Classify, Neighbours];
    if w.params.shepard_every > 0 {
        v.push(Shepard);
    }
    v.push(Pressure);
    if fx.surface_tension.is_some() {
        v.push(Normals);
    }
    v.extend([
        TimeStep,
        Nodes,
        if w.grid_beside_forces {
            MacStepBesideForces
        } else {
            MacStep
        },
        MixbFromGrid,
        SphForces,
    ]);
    if w.has_instruments() {
        v.push(Instruments);
    }
    if fx.gravity.is_some() {
        v.push(Gravity);
    }
    if w.forces.declared() {
        v.push(Forces);
    }
    if fx.xsph.is_some() {
        v.push(Xsph);
    }
    v.extend([
        Integrate,
        MixaBlend,
        Markers,
        MixPressureDensity,
        Walls,
        Checks,
    ]);
    v
}

/// Run one stage of the mixed step.
pub(crate) fn run(w: &mut World, stage: Stage) -> Result<(), BlowUp> {
    let (Some(mac), Some(c)) = (w.mac.as_mut(), w.coupling.as_mut()) else {
        unreachable!("a mixed world has a grid and a coupling");
    };
    let (dt, p) = (w.dt, &mut w.particles);
    match stage {
        Band => {
            c.surface.measure(&p.x, &p.v);
            let nodes = &c.nodes;
            // Before the nodes' first interpolation their fractions say nothing: 1 everywhere.
            let started = nodes.started();
            let read = Readings {
                surface: &c.surface.heights,
                liquid_speed: &c.surface.speeds,
                energy_rising: w.budget.rising(),
            };
            c.band.update(dt, read, |i, k, j| {
                if started {
                    nodes.fraction_at(i, k, j)
                } else {
                    1.0
                }
            });
            c.nodes.follow(&c.band, &mut mac.grid);
        }
        Classify => {
            coupling::classes::classify(c, p, &mac.grid, &w.tait);
        }
        TimeStep => w.dt = choose_dt(w),
        Nodes => {
            // The neighbour pass's gather, shared: the nodes read the same state.
            sph::gather(&w.grid, p, &mut w.scratch);
            c.nodes.update(
                &w.kernel,
                &w.grid,
                w.scratch.gathered(),
                w.tait.rho0,
                &mut mac.grid,
                mac.body_accel,
            )
        }
        MacStep => {
            from_grid::sample_before(c, p, &mac.grid);
            let rho0 = w.tait.rho0 as f64;
            w.scripted_work += w.forces.push_grid(&mut mac.grid, p, dt as f64, rho0);
            mac.step(dt as f64);
        }
        MacStepBesideForces => grid_beside_far_forces(w),
        MixbFromGrid => from_grid::mixb_and_mac_part(c, p, &mac.grid, dt),
        SphForces => {
            // The nodes' stage gathered; the MIXB velocities have changed since.
            sph::regather_velocities(&w.grid, p, ParticleClass::MixB, &mut w.scratch);
            let take = if w.grid_beside_forces {
                Take::NearMixb
            } else {
                Take::All
            };
            forces_pass(w, take);
        }
        MixaBlend => from_grid::blend(c, p, dt),
        Markers => coupling::markers::advect(c, p, &mac.grid, dt, w.step),
        MixPressureDensity => from_grid::mixb_pressure_density(c, p, &mac.grid, &w.tait),
        _ => shared(w, stage)?,
    }
    Ok(())
}

/// [`Stage::MacStepBesideForces`]: the grid step (with its `u^n` sample and the animator's
/// pushes) on one side, the neighbour pass of the particles no MIXB particle can reach on the
/// other (from the state the nodes' stage gathered).
fn grid_beside_far_forces(w: &mut World) {
    let walls = wall_pressure(w);
    let (Some(mac), Some(c)) = (w.mac.as_mut(), w.coupling.as_mut()) else {
        return;
    };
    w.near_mixb
        .near_class(&w.grid, &w.particles.class, ParticleClass::MixB);
    let terms = PassTerms::declared(&w.effects, &w.normals, w.tait.rho0, w.kernel.support);
    let hood = Neighbourhood {
        kernel: &w.kernel,
        grid: &w.grid,
        boundary: &w.boundary,
        walls,
    };
    let (p, forces, dt) = (&w.particles, &mut w.forces, w.dt as f64);
    let (scratch, near) = (&mut w.scratch, &w.near_mixb);
    let rho0 = w.tait.rho0 as f64;
    let (grid_work, ()) = rayon::join(
        || {
            from_grid::sample_before(c, p, &mac.grid);
            let work = forces.push_grid(&mut mac.grid, p, dt, rho0);
            mac.step(dt);
            work
        },
        || {
            terms.run(Pass {
                hood,
                scratch,
                share: Share::Unflagged(near),
            });
        },
    );
    w.scripted_work += grid_work;
}
