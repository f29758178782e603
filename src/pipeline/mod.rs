//! The step, as the algorithm: one file per mode, each an ordered list of named stages
//! ([`sph`], [`mac`], [`mixed`]); effects insert their stages by declaration, so what a scene
//! does not declare is not in its step. [`World::step`] runs the list, timing every stage, and
//! [`World::plan`] reports it with what put each stage there ([`explain`]).
//!
//! Before the first stage the forces on sets are brought up to date: forces whose time is over
//! end, and the scene's scripted forces that are due start. The animator's live commands have
//! been applied by then, between steps, by the run loop's controller ([`crate::control`]).

pub mod explain;
pub mod mac;
pub mod mixed;
pub mod sph;

use std::time::Instant;

use crate::observe::LogLevel;
use crate::scene::Mode;
use crate::sph::check::BlowUp;
use crate::world::World;

impl World {
    /// Advance one step.
    pub fn step(&mut self) -> Result<(), BlowUp> {
        // The stages run on a worker of the thread pool: their parallel loops then fork from
        // inside it, rather than each handing its work over from this thread and sleeping until
        // it is done (a wake-up per loop, and a mixed step has some thirty loops).
        if rayon::current_thread_index().is_some() {
            self.run_stages()
        } else {
            rayon::scope(|_| self.run_stages())
        }
    }

    /// Whether the grid step runs beside the far share of the neighbour pass (mixed mode;
    /// default on). Off, the step runs [`Stage::MacStep`] then the whole pass, so that each
    /// is timed alone; the results are the same either way.
    pub fn set_grid_beside_forces(&mut self, on: bool) {
        self.grid_beside_forces = on;
        self.assemble();
    }

    /// A live control source is attached: forces may start at any step, so the step keeps its
    /// forces stage even without a script.
    pub fn declare_live_forces(&mut self) {
        self.forces.live = true;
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

    fn run_stages(&mut self) -> Result<(), BlowUp> {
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
        }
        self.step += 1;
        self.time += self.dt as f64;
        Ok(())
    }

    /// End the forces whose time is over, then start the scripted forces that are due.
    fn update_forces(&mut self) {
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
