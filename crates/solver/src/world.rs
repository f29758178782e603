//! The world: all state of a run, and the accessors others read it through.
//!
//! What acts on the world lives with its concern, as `impl World` blocks there:
//! - [`crate::build`]: building a world from a scene ([`World::new`]) and seeding its particles;
//! - [`crate::pipeline`]: the step ([`World::step`]), one ordered list of named, timed stages per
//!   mode, and the report of that list ([`World::plan`]); the stages call the solvers' free
//!   functions ([`crate::sph::integrate`], [`crate::sph::check`], [`crate::sph::terms`], …);
//! - [`crate::metrics`]: the energies, mass, density error, class counts and gauge heights a run
//!   is judged by;
//! - [`crate::sets`] and [`crate::params`]: the narrow interface the animator's controller
//!   ([`crate::control`]) changes it through: start or stop a force on a set, add a set, change
//!   a declared parameter.

use glam::Vec3;

use crate::coupling::{Coupling, MacState};
use crate::effects::timed_force::Forces;
use crate::effects::{Declared, Gravity};
use crate::gauge::Gauge;
use crate::kernel::Kernel;
use crate::mac::{MacGrid, MacStepStats};
use crate::observe::{Layers, LogLevel, LogLine};
use crate::particles::{Particles, PermuteScratch};
use crate::scene::{Mode, Scene};
use crate::sph::boundary::{Boundary, Walls};
use crate::sph::grid::NeighbourGrid;
use crate::sph::{self, SphScratch, Tait};
use crate::stage::Stage;

/// SPH parameters in force, derived from the scene.
#[derive(Clone, Copy, Debug)]
pub struct SphParams {
    /// Particle spacing `s`, metres.
    pub spacing: f32,
    /// Speed of sound `c0`, m/s.
    pub c0: f32,
    /// Courant factor of the acoustic limit.
    pub cfl: f32,
    /// Upper bound on `dt`, seconds.
    pub max_dt: f32,
    /// Shepard filter period in steps (0: never).
    pub shepard_every: u32,
    /// Reorder period in steps.
    pub reorder_every: u32,
    /// Speed above which a run is declared blown up, m/s.
    pub speed_limit: f32,
}

/// All state of a run.
pub struct World {
    pub(crate) scene: Scene,
    pub(crate) mode: Mode,
    pub(crate) params: SphParams,
    pub(crate) kernel: Kernel,
    pub(crate) tait: Tait,
    pub(crate) walls: Walls,
    pub(crate) particles: Particles,
    /// Particle set names; bit `k` of `particles.sets` is set `k`.
    pub(crate) sets: Vec<String>,
    pub(crate) boundary: Boundary,
    pub(crate) gauges: Vec<Gauge>,
    pub(crate) probes: Vec<crate::instruments::probe::Probe>,
    /// The loads on the solids declared with `load = true`.
    pub(crate) loads: Vec<crate::instruments::load::Load>,
    pub(crate) effects: Declared,
    /// Surface normals in grid order: allocated only with surface tension.
    pub(crate) normals: Vec<glam::Vec3A>,
    pub(crate) grid: NeighbourGrid,
    pub(crate) scratch: SphScratch,
    pub(crate) permute_scratch: PermuteScratch,
    /// Completed steps.
    pub(crate) step: u64,
    /// Simulated time, seconds.
    pub(crate) time: f64,
    /// The last step's `dt`, seconds.
    pub(crate) dt: f32,
    /// `dt` of the step before, for the variable-step leap-frog kick.
    pub(crate) dt_prev: f32,
    /// Stages of the assembled step, in order ([`crate::pipeline`]).
    pub(crate) stages: Vec<Stage>,
    /// Wall time of each stage in the last step, ms (same order as `stages`).
    pub(crate) stage_ms: Vec<f64>,
    /// Particles the wall guard had to put back in the last step.
    pub(crate) wall_corrections: usize,
    /// Test hook: force the next step's `dt` (seconds).
    pub(crate) force_next_dt: Option<f32>,
    /// The MAC grid (`mac` and `mixed` modes).
    pub(crate) mac: Option<MacState>,
    /// The coupling's state (`mixed` mode).
    pub(crate) coupling: Option<Coupling>,
    /// The forces on particle sets: the scene's script still to start and the active forces.
    pub(crate) forces: Forces,
    /// Work done by the animator's forces so far, joules: on the SPH-treated particles and on
    /// the grid's pushed faces.
    pub(crate) scripted_work: f64,
    /// The energy budget the checks stage keeps ([`crate::budget`]).
    pub(crate) budget: crate::budget::EnergyBudget,
    /// The particles were set by hand since the budget started: it starts again at the next
    /// step.
    pub(crate) budget_stale: bool,
    /// What the step did that the run's log should show (forces started and ended).
    pub(crate) events: Vec<LogLine>,
    /// Previous marker positions (`mac` mode).
    pub(crate) marker_scratch: Vec<Vec3>,
    /// Run the grid step beside the far share of the neighbour pass
    /// ([`Stage::MacStepBesideForces`]; mixed mode, on by default).
    pub(crate) grid_beside_forces: bool,
    /// This step's gridded particles split by whether a MIXB particle may be their neighbour.
    pub(crate) near_mixb: sph::CellSplit,
}

// What others read.
impl World {
    /// The scene the world was built from (its fields follow the parameters changed since).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn mode(&self) -> Mode {
        self.mode
    }
    pub fn params(&self) -> &SphParams {
        &self.params
    }
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }
    pub fn tait(&self) -> &Tait {
        &self.tait
    }
    pub fn walls(&self) -> &Walls {
        &self.walls
    }
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// Test hook: the particles, to set up a state no scene describes (the energy budget
    /// starts again from it at the next step).
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.budget_stale = true;
        &mut self.particles
    }
    /// Particle set names; bit `k` of a particle's `sets` is set `k`.
    pub fn sets(&self) -> &[String] {
        &self.sets
    }
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }
    /// Bench hook: the wall particles, to time a step without them (`benches/wall_cost.rs`).
    pub fn boundary_mut(&mut self) -> &mut Boundary {
        &mut self.boundary
    }
    pub fn gauges(&self) -> &[Gauge] {
        &self.gauges
    }
    pub fn gravity(&self) -> Option<&Gravity> {
        self.effects.gravity.as_ref()
    }
    /// Completed steps.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// Simulated time, seconds.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The last step's `dt`, seconds.
    pub fn dt(&self) -> f32 {
        self.dt
    }
    /// Particles the wall guard had to put back in the last step.
    pub fn wall_corrections(&self) -> usize {
        self.wall_corrections
    }
    /// Work done by the forces on sets so far, joules.
    pub fn scripted_work(&self) -> f64 {
        self.scripted_work
    }

    /// The energy budget the checks stage keeps: `E`, and its excess over the start plus the
    /// forces' work at the last step ([`crate::budget`]).
    pub fn energy_budget(&self) -> &crate::budget::EnergyBudget {
        &self.budget
    }
    /// Test hook: the next step takes this `dt`, seconds.
    pub fn set_next_dt(&mut self, dt: f32) {
        self.force_next_dt = Some(dt);
    }
    /// Stages of the assembled step, in order.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }
    /// Wall time of each stage in the last step, ms, in [`World::stages`] order.
    pub fn stage_ms(&self) -> &[f64] {
        &self.stage_ms
    }
    /// The forces on sets: the script still to start and the active ones.
    pub fn forces(&self) -> &Forces {
        &self.forces
    }
    /// The log lines of what the steps did since the last call (forces started and ended).
    pub fn take_events(&mut self) -> Vec<LogLine> {
        std::mem::take(&mut self.events)
    }

    /// Bytes of per-particle state held for declared effects (surface normals, XSPH
    /// corrections), as allocated now; zero when no such effect is declared.
    pub fn effect_state_bytes(&self) -> usize {
        self.normals.capacity() * std::mem::size_of::<glam::Vec3A>() + self.scratch.effect_bytes()
    }

    /// Names of the sets in a membership mask.
    pub fn set_names(&self, mask: u64) -> Vec<String> {
        self.sets
            .iter()
            .enumerate()
            .filter(|(k, _)| mask & (1u64 << k) != 0)
            .map(|(_, n)| n.clone())
            .collect()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// The MAC grid (`mac` and `mixed` modes).
    pub fn mac_grid(&self) -> Option<&MacGrid> {
        self.mac.as_ref().map(|m| &m.grid)
    }

    /// What the grid's last step did (`mac` and `mixed` modes).
    pub fn mac_stats(&self) -> Option<&MacStepStats> {
        self.mac.as_ref().map(|m| &m.stats)
    }

    /// The coupling's state (`mixed` mode).
    pub fn coupling(&self) -> Option<&Coupling> {
        self.coupling.as_ref()
    }

    /// Heights of the layer boundaries and the mesh's box (`mixed` mode).
    pub fn layers(&self) -> Option<Layers> {
        self.coupling.as_ref().map(|c| {
            let mut l = c.layout().layers();
            l.dropped = c.band.dropped();
            if c.layout().thickness.is_some() && !l.dropped.is_empty() {
                // The thin band has no one limit: the planes show the columns' mean.
                let mean = l.dropped.iter().map(|d| d.1).sum::<f32>() / l.dropped.len() as f32;
                let two_h = 2.0 * c.layout().h;
                (l.sph_mixa, l.mixa_mixb, l.mixb_mac) = (mean, mean - two_h, mean - 2.0 * two_h);
            }
            l
        })
    }

    /// The neighbour grid as of the last `Neighbours` stage.
    pub fn neighbour_grid(&self) -> &NeighbourGrid {
        &self.grid
    }

    /// Log what the step did.
    pub(crate) fn note(&mut self, level: LogLevel, text: String) {
        self.events.push(LogLine {
            step: self.step,
            time: self.time,
            level,
            text,
        });
    }
}
