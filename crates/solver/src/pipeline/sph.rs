//! The WCSPH step (section 3 of the paper), and the stages the other modes share with it.
//!
//! reorder → neighbours → (shepard) → pressure (eq. 6) → (normals) → sph_forces (eq. 5, 7) →
//! (gravity) → (forces) → timestep → (instruments) → (xsph) → integrate (eq. 8) → walls → checks

use glam::Vec3;

use crate::effects::timed_force;
use crate::sph::check::{self, BlowUp, Limits};
use crate::sph::integrate::{self, StepBounds};
use crate::sph::terms::{Pass, PassTerms};
use crate::sph::{self, Neighbourhood, Share, WallPressure};
use crate::stage::Stage::{self, *};
use crate::world::World;

/// The stages of a pure SPH step, in order.
pub(crate) fn stages(w: &World) -> Vec<Stage> {
    let fx = &w.effects;
    let mut v = vec![Reorder, Neighbours];
    if w.params.shepard_every > 0 {
        v.push(Shepard);
    }
    v.push(Pressure);
    if fx.surface_tension.is_some() {
        v.push(Normals);
    }
    v.push(SphForces);
    if fx.gravity.is_some() {
        v.push(Gravity);
    }
    if w.forces.declared() {
        v.push(Forces);
    }
    v.push(TimeStep);
    if w.has_instruments() {
        v.push(Instruments);
    }
    if fx.xsph.is_some() {
        v.push(Xsph);
    }
    v.extend([Integrate, Walls, Checks]);
    v
}

/// Run one stage of the SPH step.
pub(crate) fn run(w: &mut World, stage: Stage) -> Result<(), BlowUp> {
    match stage {
        SphForces => {
            sph::gather(&w.grid, &w.particles, &mut w.scratch);
            forces_pass(w, Take::All);
        }
        TimeStep => w.dt = choose_dt(w),
        _ => shared(w, stage)?,
    }
    Ok(())
}

/// The stages every mode with particles runs the same way.
pub(super) fn shared(w: &mut World, stage: Stage) -> Result<(), BlowUp> {
    match stage {
        Reorder => reorder_if_due(w),
        Neighbours => sph::build_grid(
            &mut w.grid,
            &w.particles,
            w.coupling.as_ref().map(|c| c.in_sums.as_slice()),
        ),
        Shepard => {
            if w.step > 0 && w.step.is_multiple_of(w.params.shepard_every as u64) {
                sph::shepard(&w.kernel, &w.grid, &mut w.particles, &mut w.scratch);
            }
        }
        Pressure => sph::equation_of_state(&w.tait, &mut w.particles),
        Normals => sph::normals(
            &w.kernel,
            &w.grid,
            &w.particles,
            &mut w.scratch,
            &mut w.normals,
        ),
        Xsph => sph::add_smoothing(&w.grid, w.scratch.smoothing(), &mut w.particles),
        Gravity => {
            if let Some(g) = &w.effects.gravity {
                g.apply(&mut w.particles.a, &w.particles.class);
            }
        }
        Forces => {
            let p = &mut w.particles;
            timed_force::apply(w.forces.active(), &mut p.a, &p.sets, &p.class);
        }
        Integrate => kick_drift(w),
        Instruments => w.read_instruments(),
        Walls => {
            w.wall_corrections = integrate::guard_walls(&mut w.particles, &w.walls, w.dt);
        }
        Checks => return checks(w),
        other => unreachable!("stage {} is not shared", other.name()),
    }
    Ok(())
}

/// The walls' pressure model of the neighbour pass.
pub(super) fn wall_pressure(w: &World) -> WallPressure {
    WallPressure {
        gravity: w.effects.gravity.map_or(Vec3::ZERO, |g| g.g),
        clamp_negative: w.tait.clamp_negative,
        mirror: w.scene.spec.particles.wall_pressure,
    }
}

/// Which of the gathered particles a neighbour pass takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Take {
    All,
    /// Those a MIXB particle may reach (the mixed step, once the far share ran beside the grid).
    NearMixb,
}

/// The neighbour pass over `take` of the gathered particles, then the scatter of its results.
pub(super) fn forces_pass(w: &mut World, take: Take) {
    let walls = wall_pressure(w);
    let terms = PassTerms::declared(&w.effects, &w.normals, w.tait.rho0, w.kernel.support);
    let hood = Neighbourhood {
        kernel: &w.kernel,
        grid: &w.grid,
        boundary: &w.boundary,
        walls,
    };
    let share = match take {
        Take::All => Share::All,
        Take::NearMixb => Share::Flagged(&w.near_mixb),
    };
    terms.run(Pass {
        hood,
        scratch: &mut w.scratch,
        share,
    });
    sph::scatter(&w.grid, &w.scratch, &mut w.particles);
}

fn reorder_if_due(w: &mut World) {
    if !w.step.is_multiple_of(w.params.reorder_every as u64) {
        return;
    }
    w.grid.build(&w.particles.x, None);
    let order = std::mem::take(&mut w.grid.sorted);
    w.particles.permute(&order, &mut w.permute_scratch);
    w.grid.sorted = order;
}

/// The acoustic and force limits on the SPH-treated particles ([`integrate::choose_dt`]), or
/// the test hook's value.
pub(super) fn choose_dt(w: &mut World) -> f32 {
    if let Some(dt) = w.force_next_dt.take() {
        return dt;
    }
    let prm = &w.params;
    integrate::choose_dt(
        &w.particles,
        StepBounds {
            h: w.kernel.h,
            c0: prm.c0,
            cfl: prm.cfl,
            max_dt: prm.max_dt,
        },
    )
}

/// Leap-frog (eq. 8), and the work the forces on sets did in it.
fn kick_drift(w: &mut World) {
    // A liquid that cannot pull (no tension) cannot be stretched below rest density either:
    // below ρ0 its pressure is zero anyway, and a splash particle that kept a lower density
    // would carry a pressure hole back into the bulk.
    let rho_floor = if w.tait.clamp_negative {
        w.tait.rho0
    } else {
        0.0
    };
    integrate::leapfrog(&mut w.particles, w.dt, w.dt_prev, rho_floor);
    w.dt_prev = w.dt;
    w.scripted_work += timed_force::work(w.forces.active(), &w.particles, w.dt);
}

/// Finite, inside, bounded ([`check::first_fault`]); the first particle at fault is reported.
/// Then the energy budget ([`crate::budget`]): a gain beyond its tolerance is reported with the
/// fastest particle, where the energy went.
pub(super) fn checks(w: &mut World) -> Result<(), BlowUp> {
    let limits = Limits {
        speed: w.params.speed_limit,
        support: w.kernel.support,
        dt: w.dt,
        rho0: w.tait.rho0,
    };
    if let Some(f) = check::first_fault(&w.particles, &w.walls, limits) {
        return Err(w.blow_up(f.index, f.quantity));
    }
    let energy = w.budget_energy();
    let work = w.budget_work();
    let Some(gain) = w.budget.check(energy, work) else {
        return Ok(());
    };
    let fastest = check::fastest(&w.particles);
    let quantity = format!("{gain}; running: {}", w.running());
    Err(w.blow_up(fastest, quantity))
}

impl World {
    /// The report of a step that failed at particle `index`.
    fn blow_up(&self, index: usize, quantity: String) -> BlowUp {
        let p = &self.particles;
        BlowUp {
            step: self.step,
            time: self.time,
            particle: p.id[index],
            sets: self.set_names(p.sets[index]),
            class: p.class[index],
            quantity,
        }
    }

    /// What the step was running, for a report: the mode, the grid's share in `mixed`, the
    /// animator's forces.
    fn running(&self) -> String {
        let mut out = self.mode.name().to_string();
        if let Some(c) = &self.coupling {
            let (nx, nz) = c.band.columns();
            let counts = self.class_counts();
            out += &format!(
                " ({} of {} columns released, {} of {} particles SPH-treated)",
                c.band.released_columns(),
                nx * nz,
                counts[0] + counts[1],
                self.particles.len()
            );
        }
        let forces = self.forces.active();
        if forces.is_empty() {
            out += ", no force on a set";
        } else {
            let sets: Vec<String> = forces.iter().map(|f| format!("`{}`", f.set)).collect();
            out += &format!(", forces on {}", sets.join(", "));
        }
        out
    }
}
