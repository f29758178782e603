//! The MAC grid alone (closed, completely filled domains): the particles are markers the grid
//! moves.
//!
//! timestep → mac_momentum_poisson (push, momentum, Poisson, projection) → (instruments) →
//! markers (RK2) → checks

use crate::coupling::markers;
use crate::sph::check::BlowUp;
use crate::stage::Stage::{self, *};
use crate::world::World;

/// The stages of a MAC step, in order.
pub(crate) fn stages(w: &World) -> Vec<Stage> {
    let mut v = vec![TimeStep, MacStep];
    if w.has_instruments() {
        v.push(Instruments);
    }
    v.extend([Markers, Checks]);
    v
}

/// Run one stage of the MAC step.
pub(crate) fn run(w: &mut World, stage: Stage) -> Result<(), BlowUp> {
    match stage {
        TimeStep => {
            w.dt = match w.force_next_dt.take() {
                Some(dt) => dt,
                None => {
                    let stable = w.mac.as_ref().map_or(f64::INFINITY, |m| m.grid.stable_dt());
                    stable.min(w.params.max_dt as f64) as f32
                }
            }
        }
        MacStep => {
            let Some(mac) = w.mac.as_mut() else {
                return Ok(());
            };
            let (dt, rho0) = (w.dt as f64, w.tait.rho0 as f64);
            w.scripted_work += w.forces.push_grid(&mut mac.grid, &w.particles, dt, rho0);
            mac.step(dt);
        }
        Markers => {
            if let Some(mac) = w.mac.as_ref() {
                markers::advect_all(&mut w.particles, &mac.grid, w.dt, &mut w.marker_scratch);
            }
        }
        Checks => return super::sph::checks(w),
        Instruments => w.read_instruments(),
        other => unreachable!("stage {} is not in the MAC step", other.name()),
    }
    Ok(())
}
