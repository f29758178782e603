//! The step, as the algorithm: one file per mode, each an ordered list of named stages
//! ([`sph`], [`mac`], [`mixed`]); effects insert their stages by declaration, so what a scene
//! does not declare is not in its step. [`World::step`] runs the list, timing every stage, and
//! [`World::plan`] reports it with what put each stage there ([`explain`]).
//!
//! Before the first stage the forces on sets are brought up to date: forces whose time is over
//! end, and the scene's scripted forces that are due start. The animator's live commands have
//! been applied by then, between steps, by the run loop's controller ([`crate::control`]).

pub mod explain;
pub mod instruments;
pub mod mac;
pub mod mixed;
pub mod sph;

use std::time::Instant;

use crate::budget::{EnergyBudget, Start};
use crate::observe::LogLevel;
use crate::scene::Mode;
use crate::sph::check::BlowUp;
use crate::stage::Stage;
use crate::world::World;

/// What a stage-by-stage step calls after each stage: its place, the stage, the world.
pub type AfterStage<'a> = &'a mut (dyn FnMut(usize, Stage, &World) + Send);

impl World {
    /// Advance one step.
    pub fn step(&mut self) -> Result<(), BlowUp> {
        self.step_watched(None)
    }

    /// Advance one step, handing the world to `after` after every stage with the stage's
    /// place in the step (a debugger's step, stage by stage; the numbers are those of
    /// [`World::step`]).
    pub fn step_by_stage(&mut self, after: AfterStage<'_>) -> Result<(), BlowUp> {
        self.step_watched(Some(after))
    }

    fn step_watched(&mut self, after: Option<AfterStage<'_>>) -> Result<(), BlowUp> {
        // The stages run on a worker of the thread pool: their parallel loops then fork from
        // inside it, rather than each handing its work over from this thread and sleeping until
        // it is done (a wake-up per loop, and a mixed step has some thirty loops).
        if rayon::current_thread_index().is_some() {
            self.run_stages(after)
        } else {
            rayon::scope(|_| self.run_stages(after))
        }
    }

    /// Whether the grid step runs beside the far share of the neighbour pass (mixed mode;
    /// default on). Off, the step runs the grid step then the whole pass, so that each
    /// is timed alone; the results are the same either way
    /// ([`crate::stage::Stage::MacStep`]).
    pub fn set_grid_beside_forces(&mut self, on: bool) {
        self.grid_beside_forces = on;
        self.assemble();
    }

    /// A live control source is attached: forces may start at any step, so the step keeps its
    /// forces stage even without a script (for the rest of the world's life).
    pub fn declare_live_forces(&mut self) {
        self.forces.declare_live();
        self.assemble();
    }

    /// Assemble the step for the world's mode and declarations.
    pub(crate) fn assemble(&mut self) {
        self.stages = match self.mode {
            Mode::Sph => sph::stages(self),
            Mode::Mac => mac::stages(self),
            Mode::Mixed => mixed::stages(self),
        };
        self.stage_ms = vec![0.0; self.stages.len()];
    }

    fn run_stages(&mut self, mut after: Option<AfterStage<'_>>) -> Result<(), BlowUp> {
        if self.budget_stale {
            self.restart_energy_budget();
        }
        self.update_forces();
        for s in self.stage_ms.iter_mut() {
            *s = 0.0;
        }
        for k in 0..self.stages.len() {
            let stage = self.stages[k];
            let t0 = Instant::now();
            let result = match self.mode {
                Mode::Sph => sph::run(self, stage),
                Mode::Mac => mac::run(self, stage),
                Mode::Mixed => mixed::run(self, stage),
            };
            self.stage_ms[k] = t0.elapsed().as_secs_f64() * 1e3;
            result?;
            if let Some(f) = after.as_mut() {
                f(k, stage, self);
            }
        }
        self.step += 1;
        self.time += self.dt as f64;
        Ok(())
    }

    /// Starts the energy budget from the world's state now ([`crate::budget`]): at the start of
    /// a run, and after a test set particles by hand.
    pub(crate) fn restart_energy_budget(&mut self) {
        let energy = self.budget_energy();
        let mass = self.total_mass();
        let floor = crate::budget::scale_floor(mass, self.params.c0 as f64);
        let scale = match self.mode {
            Mode::Mac => energy,
            _ => {
                let g = self.effects.gravity.map_or(glam::Vec3::ZERO, |g| g.g);
                energy - mass * self.walls.container.lowest_along(g)
            }
        };
        let start = Start {
            energy,
            scale,
            floor,
            work: self.budget_work(),
        };
        self.budget = EnergyBudget::new(start, self.effects.surface_tension.is_none());
        self.budget_stale = false;
    }

    /// The energy the budget holds now, J ([`crate::budget`]): the particles' in `sph` and
    /// `mixed`, the grid's kinetic energy in `mac`.
    pub(crate) fn budget_energy(&mut self) -> f64 {
        match (self.mode, self.mac.as_ref()) {
            (Mode::Mac, Some(mac)) => self.tait.rho0 as f64 * mac.grid.kinetic_energy(),
            _ => {
                let g = self.effects.gravity.map_or(glam::Vec3::ZERO, |g| g.g);
                self.budget.particle_energy(&self.particles, g, &self.tait)
            }
        }
    }

    /// The work the budget credits since the start, J: the animator's forces' and a moving
    /// lid's.
    pub(crate) fn budget_work(&self) -> f64 {
        let lid = self.mac.as_ref().map_or(0.0, |m| m.lid_work);
        self.scripted_work + self.tait.rho0 as f64 * lid
    }

    /// End the forces whose time is over, then start the scripted forces that are due (at the
    /// top of every step, and by the controller before it applies live commands). Calling it
    /// again at the same time changes nothing.
    pub fn update_forces(&mut self) {
        let t = self.time;
        for set in self.forces.end_expired(t) {
            self.note(LogLevel::Info, format!("force on `{set}` ended"));
        }
        while let Some(s) = self.forces.next_due(t) {
            match self.start_force(&s.set, s.push, s.until) {
                Ok(msg) => self.note(LogLevel::Info, format!("[script] {msg}")),
                Err(e) => self.note(LogLevel::Warn, format!("[script] refused ``: {e}")),
            }
        }
    }
}
