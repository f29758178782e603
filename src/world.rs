//! The world owns all simulation state; [`World::step`] reads as the algorithm, one named,
//! timed stage per line.

use std::collections::HashMap;
use std::fmt;
use std::time::Instant;

use glam::{IVec3, Vec3, Vec3A};
use rayon::prelude::*;

use crate::control::{self, Controller, Param};
use crate::coupling::{self, Coupling, Layout, MacState};
use crate::effects::timed_force;
use crate::effects::{
    ArtificialViscosity, DensityDiffusion, DensityTerm, Gravity, NoDensityTerm, NoPairTerm,
    PairTerm, SurfaceTension, Xsph,
};
use crate::geometry::Aabb;
use crate::mac::{MacGrid, MacStepStats};
use crate::metrics::gauge::Gauge;
use crate::observe::Layers;
use crate::particles::{fixed_sum, ParticleClass, Particles, PermuteScratch};
use crate::scene::{Mode, Scene, ViscositySpec};
use crate::sph::boundary::{Boundary, Walls};
use crate::sph::grid::{CellLayout, NeighbourGrid, CELLS_PER_SUPPORT};
use crate::sph::kernel::Kernel;
use crate::sph::{self, SphScratch, Tait};

/// The stages a step can be assembled from, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Reorder particles by neighbour cell (every `reorder_every` steps).
    Reorder,
    /// Counting sort of particles into the `2h` grid.
    Neighbours,
    /// Shepard re-initialisation of density (every `shepard_every` steps).
    Shepard,
    /// Tait equation of state (eq. 6).
    Pressure,
    /// Surface normals for surface tension (an extra neighbour pass).
    Normals,
    /// The neighbour pass: pressure force, continuity, pair effects.
    SphForces,
    /// Gravity on SPH-treated particles.
    Gravity,
    /// Adaptive time step.
    TimeStep,
    /// XSPH velocity smoothing added to the half-step velocities, before the kick.
    Xsph,
    /// Leap-frog kick and drift (eq. 8).
    Integrate,
    /// Wall guard: nothing leaves the fluid region.
    Walls,
    /// Finite, inside, bounded.
    Checks,
    /// The band follows the surface: columns drop or rise (mixed mode, `[mixed.follow]`).
    Band,
    /// Re-classify particles by height (mixed mode, figure 3).
    Classify,
    /// Grid ← particles: SPH interpolation at the fixed nodes into the prescribed rows (eq. 9).
    Nodes,
    /// The MAC grid step: momentum, pressure Poisson equation, projection.
    MacStep,
    /// The MAC grid step run beside the neighbour pass of the particles that no MIXB particle
    /// can reach (mixed mode): their forces do not read the grid, so the grid's one thread
    /// takes a share of the machine while the others compute them. The rest of the pass
    /// follows in [`Stage::SphForces`], after the MIXB data; the results are the same bit for
    /// bit as [`Stage::MacStep`] then the whole pass.
    MacStepBesideForces,
    /// Particles ← grid: MIXB data (eq. 10) and the MAC part of the MIXA blend (eq. 11).
    MixbFromGrid,
    /// Timed forces on particle sets (`[[force]]`).
    Forces,
    /// The SPH part of the MIXA blend (eq. 11).
    MixaBlend,
    /// MIXB and MAC particles moved by the grid (markers).
    Markers,
    /// MIXB pressure from the grid, density from eq. 6 inverted (after the SPH step).
    MixPressureDensity,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Reorder => "reorder",
            Stage::Neighbours => "neighbours",
            Stage::Shepard => "shepard",
            Stage::Pressure => "pressure",
            Stage::Normals => "normals",
            Stage::SphForces => "sph_forces",
            Stage::Gravity => "gravity",
            Stage::TimeStep => "timestep",
            Stage::Xsph => "xsph",
            Stage::Integrate => "integrate",
            Stage::Walls => "walls",
            Stage::Checks => "checks",
            Stage::Band => "band",
            Stage::Classify => "classify",
            Stage::Nodes => "nodes",
            Stage::MacStep => "mac_momentum_poisson",
            Stage::MacStepBesideForces => "mac_step_beside_far_forces",
            Stage::MixbFromGrid => "mixb_from_grid",
            Stage::Forces => "forces",
            Stage::MixaBlend => "mixa_blend",
            Stage::Markers => "markers",
            Stage::MixPressureDensity => "mix_pressure_density",
        }
    }
}

/// One stage of the assembled step, as `macsph check` prints it.
#[derive(Clone, Debug)]
pub struct StageInfo {
    pub stage: Stage,
    /// What put the stage there (an effect of the scene, or the solver itself).
    pub origin: String,
    /// Extra memory per particle this stage needs, bytes.
    pub bytes_per_particle: usize,
}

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

/// A step that produced a non-finite or runaway value.
#[derive(Clone, Debug)]
pub struct BlowUp {
    pub step: u64,
    pub time: f64,
    /// Stable particle id (its index at creation).
    pub particle: u32,
    /// Names of the sets it belongs to.
    pub sets: Vec<String>,
    pub class: ParticleClass,
    /// The quantity at fault and its value.
    pub quantity: String,
}

impl fmt::Display for BlowUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sets = if self.sets.is_empty() {
            "none".to_string()
        } else {
            self.sets.join(", ")
        };
        write!(
            f,
            "numerical blow-up at step {} (t = {:.6} s): particle {} (set {}, class {}): {}",
            self.step,
            self.time,
            self.particle,
            sets,
            self.class.name(),
            self.quantity
        )
    }
}

impl std::error::Error for BlowUp {}

/// A world that cannot be built from a scene.
#[derive(Debug)]
pub struct BuildError(pub String);
impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for BuildError {}

/// All state of a run.
pub struct World {
    pub scene: Scene,
    pub mode: Mode,
    pub params: SphParams,
    pub kernel: Kernel,
    pub tait: Tait,
    pub walls: Walls,
    pub particles: Particles,
    /// Particle set names; bit `k` of `particles.sets` is set `k`.
    pub sets: Vec<String>,
    pub boundary: Boundary,
    pub gauges: Vec<Gauge>,
    gravity: Option<Gravity>,
    viscosity: Option<ArtificialViscosity>,
    xsph: Option<Xsph>,
    /// Surface tension's `γ` (`effects.surface_tension`).
    surface_tension: Option<f32>,
    /// Surface normals in grid order: allocated only with surface tension.
    normals: Vec<Vec3A>,
    diffusion: Option<DensityDiffusion>,
    wall_friction: Option<ArtificialViscosity>,
    grid: NeighbourGrid,
    scratch: SphScratch,
    permute_scratch: PermuteScratch,
    /// Completed steps.
    pub step: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// The last step's `dt`, seconds.
    pub dt: f32,
    /// `dt` of the step before, for the variable-step leap-frog kick.
    dt_prev: f32,
    /// Stages of the assembled step, in order.
    stages: Vec<StageInfo>,
    /// Wall time of each stage in the last step, ms (same order as `stages`).
    stage_ms: Vec<f64>,
    /// Particles the wall guard had to put back in the last step.
    pub wall_corrections: usize,
    /// Test hook: force the next step's `dt` (seconds).
    pub force_next_dt: Option<f32>,
    /// The MAC grid (`mac` and `mixed` modes).
    mac: Option<MacState>,
    /// The coupling's state (`mixed` mode).
    coupling: Option<Coupling>,
    /// The animator's control state: the scene's force script, live commands, active forces
    /// ([`crate::control`]).
    pub control: Controller,
    /// Work done by the animator's forces so far, joules: on the SPH-treated particles and on
    /// the grid's pushed faces.
    pub scripted_work: f64,
    /// Previous marker positions (`mac` mode).
    marker_scratch: Vec<Vec3>,
    /// Run the grid step beside the far share of the neighbour pass
    /// ([`Stage::MacStepBesideForces`]; mixed mode, on by default).
    grid_beside_forces: bool,
    /// This step's gridded particles split by whether a MIXB particle may be their neighbour.
    near_mixb: sph::CellSplit,
}

/// The world's declared pair effects as [`PassTerms`], borrowing only the fields it reads (so
/// that others may be borrowed mutably beside it).
macro_rules! pass_terms {
    ($w:ident) => {
        PassTerms {
            viscosity: $w.viscosity,
            xsph: $w.xsph,
            tension: $w.surface_tension.map(|gamma| {
                SurfaceTension::new(gamma, $w.tait.rho0, $w.kernel.support, &$w.normals)
            }),
            diffusion: $w.diffusion,
            friction: $w.wall_friction,
        }
    };
}

impl World {
    /// Build the world a scene describes.
    pub fn new(scene: Scene) -> Result<World, BuildError> {
        let spec = &scene.spec;
        let s = spec.particles.spacing;
        let h = spec.particles.h();
        let kernel = Kernel::with_shape(spec.particles.kernel, h);
        let rho0 = spec.fluid.rest_density;
        let c0 = spec.fluid.c0();
        let tait = Tait {
            rho0,
            p0: spec.fluid.p0(),
            clamp_negative: spec.fluid.clamp_negative_pressure,
        };
        let container = spec.container.aabb();
        let solids: Vec<Aabb> = spec.solids.iter().map(|b| b.aabb()).collect();
        let walls = Walls {
            container,
            solids,
            margin: 0.05 * s,
        };
        let gravity = spec.effects.gravity.map(|g| Gravity {
            g: Vec3::from(g.acceleration),
        });
        let (viscosity, xsph) = match spec.effects.viscosity {
            Some(ViscositySpec::Artificial { alpha }) => {
                (Some(ArtificialViscosity::new(alpha, c0, h)), None)
            }
            Some(ViscositySpec::Xsph { epsilon }) => (None, Some(Xsph::new(epsilon, kernel))),
            None => (None, None),
        };
        let surface_tension = spec.effects.surface_tension.map(|st| st.gamma);

        let diffusion = (spec.density.diffusion > 0.0).then(|| {
            DensityDiffusion::new(
                spec.density.diffusion,
                h,
                c0,
                rho0,
                gravity.map_or(Vec3::ZERO, |g| g.g),
            )
        });
        let wall_friction = spec
            .effects
            .wall_friction
            .as_ref()
            .map(|f| ArtificialViscosity::new(f.alpha, c0, h));
        let mass = rho0 * s * s * s;
        let particles = seed_particles(&scene, &walls, &tait, gravity.as_ref(), mass);
        if particles.is_empty() {
            return Err(BuildError(format!(
                "{}: the fluid blocks hold no particle",
                scene.path.display()
            )));
        }
        let sets = spec.blocks.iter().map(|b| b.name.clone()).collect();

        // One cell layout for fluid and walls: the container grown by the wall layers.
        let reach = kernel.support + s;
        let domain = Aabb::new(
            container.min - Vec3::splat(reach),
            container.max + Vec3::splat(reach),
        );
        let layout = CellLayout::covering_support(domain, kernel.support, CELLS_PER_SUPPORT);
        let mut boundary = Boundary::sample(&walls, s, kernel.support, mass, layout);
        if let Some(f) = &spec.effects.wall_friction {
            boundary.set_rough(|p| f.acts_at(p, &container));
        }
        let gauges = spec
            .gauges
            .iter()
            .map(|g| Gauge::new(g, &boundary, &kernel))
            .collect();

        // The MAC grid: the whole container (mode mac), or the shortened mesh under the SPH band
        // with its two prescribed rows and their nodes (mode mixed).
        let nu = spec.fluid.viscosity as f64;
        let body = gravity.map_or(Vec3::ZERO, |g| g.g);
        let grid_err =
            |e: crate::mac::MacError| BuildError(format!("{}: [mac]: {e}", scene.path.display()));
        let (mac, coupling) = match spec.mode {
            Mode::Sph => (None, None),
            Mode::Mac => {
                let mut grid = MacGrid::new(container, &spec.mac, nu).map_err(grid_err)?;
                for so in &walls.solids {
                    grid.mark_solid(so);
                }
                (Some(MacState::new(grid, body)), None)
            }
            Mode::Mixed => {
                let lay = Layout::from_spec(spec).map_err(|e| {
                    BuildError(format!(
                        "{}: field `{}`: {}",
                        scene.path.display(),
                        e.field,
                        e.message
                    ))
                })?;
                // The bulk is the same liquid as the band: the grid diffuses at least as much as
                // the SPH particles' artificial viscosity does.
                let nu = coupling::grid_viscosity(spec);
                // The grid's walls are the particles' (free-slip) unless the scene says otherwise.
                let mut params = spec.mac.clone();
                params.wall.get_or_insert(crate::mac::WallKind::FreeSlip);
                let mut grid = MacGrid::with_dims(lay.origin, lay.cell, lay.dims, &params, nu)
                    .map_err(grid_err)?;
                for so in &walls.solids {
                    grid.mark_solid(so);
                }
                grid.set_prescribed_row(lay.row);
                grid.set_velocity_interface(true);
                let band = coupling::band::Band::new(lay);
                let nodes = coupling::nodes::Nodes::new(
                    &mut grid, &band, &layout, &boundary, &kernel, rho0,
                );
                (
                    Some(MacState::new(grid, body)),
                    Some(Coupling::new(band, nodes)),
                )
            }
        };
        let control = Controller::from_scene(spec);

        let params = SphParams {
            spacing: s,
            c0,
            cfl: spec.time.cfl,
            max_dt: spec.time.max_dt,
            shepard_every: spec.density.shepard_every,
            reorder_every: spec.particles.reorder_every,
            speed_limit: 2.0 * c0,
        };
        let mut world = World {
            mode: spec.mode,
            params,
            kernel,
            tait,
            walls,
            particles,
            sets,
            boundary,
            gauges,
            gravity,
            viscosity,
            xsph,
            surface_tension,
            normals: Vec::new(),
            diffusion,
            wall_friction,
            grid: NeighbourGrid::new(layout),
            scratch: SphScratch::default(),
            permute_scratch: PermuteScratch::default(),
            step: 0,
            time: 0.0,
            dt: 0.0,
            dt_prev: 0.0,
            stages: Vec::new(),
            stage_ms: Vec::new(),
            wall_corrections: 0,
            force_next_dt: None,
            mac,
            coupling,
            control,
            scripted_work: 0.0,
            marker_scratch: Vec::new(),
            grid_beside_forces: true,
            near_mixb: sph::CellSplit::default(),
            scene,
        };
        world.stages = world.assemble();
        world.stage_ms = vec![0.0; world.stages.len()];
        sph::equation_of_state(&world.tait, &mut world.particles);
        // Initial classes: all markers (mac), or by height (mixed).
        if world.mode == Mode::Mac {
            world.particles.class.fill(ParticleClass::Mac);
        }
        world.grid_stage(Stage::Classify);
        Ok(world)
    }

    /// The step assembled from the scene: solver stages plus one per declared effect.
    fn assemble(&self) -> Vec<StageInfo> {
        let solver = |stage, bytes| StageInfo {
            stage,
            origin: "sph solver".into(),
            bytes_per_particle: bytes,
        };
        let grid = |stage, origin: &str, bytes| StageInfo {
            stage,
            origin: origin.to_string(),
            bytes_per_particle: bytes,
        };
        if self.mode == Mode::Mac {
            return vec![
                grid(Stage::TimeStep, "mac grid: min(stable_dt, time.max_dt)", 0),
                grid(Stage::MacStep, &self.mac_origin(), 0),
                grid(Stage::Markers, "mac grid: advect_markers (RK2)", 12),
                grid(Stage::Checks, "mac grid", 0),
            ];
        }
        let mixed = self.mode == Mode::Mixed;
        let mut v = vec![solver(Stage::Reorder, 0)];
        if let Some(c) = self.coupling.as_ref() {
            if let Some(f) = c.layout().follow {
                let what = if c.layout().max_drop == 0 {
                    "no room under l for a drop of one MAC cell: the band stays at l"
                } else {
                    "the band follows the surface"
                };
                v.push(StageInfo {
                    stage: Stage::Band,
                    origin: format!(
                        "mixed.follow (max_drop = {:.3} m, lower_below = {}, raise_above = {}, \
                         hold = {} s): {what}",
                        c.layout().max_drop as f64 * c.layout().cell,
                        f.lower_below,
                        f.raise_above,
                        f.hold
                    ),
                    bytes_per_particle: 0,
                });
            }
        }
        if mixed {
            v.push(grid(
                Stage::Classify,
                "coupling: classes by height (figure 3)",
                9,
            ));
        }
        v.push(solver(Stage::Neighbours, 8));
        if self.params.shepard_every > 0 {
            v.push(StageInfo {
                stage: Stage::Shepard,
                origin: format!("density.shepard_every = {}", self.params.shepard_every),
                bytes_per_particle: 0,
            });
        }
        v.push(solver(Stage::Pressure, 0));
        if let Some(gamma) = self.surface_tension {
            v.push(StageInfo {
                stage: Stage::Normals,
                origin: format!(
                    "effects.surface_tension (gamma = {gamma}): {}",
                    SurfaceTension::NEEDS.what
                ),
                bytes_per_particle: SurfaceTension::NEEDS.bytes_per_particle,
            });
        }
        if mixed {
            v.extend([
                solver(Stage::TimeStep, 0),
                grid(
                    Stage::Nodes,
                    "coupling: the neighbour pass's gather, grid ← SPH at the fixed nodes (eq. 9)",
                    0,
                ),
                if self.grid_beside_forces {
                    grid(
                        Stage::MacStepBesideForces,
                        &format!(
                            "{}, beside the neighbour pass of the particles no MIXB particle reaches",
                            self.mac_origin()
                        ),
                        0,
                    )
                } else {
                    grid(Stage::MacStep, &self.mac_origin(), 0)
                },
                grid(
                    Stage::MixbFromGrid,
                    "coupling: MIXB from the grid (eq. 10), MAC part of the MIXA blend (eq. 11)",
                    40,
                ),
            ]);
        }
        let mut pair = "sph solver".to_string();
        match &self.scene.spec.effects.viscosity {
            Some(ViscositySpec::Artificial { alpha }) => {
                pair += &format!(" + effects.viscosity (artificial, alpha = {alpha})")
            }
            Some(ViscositySpec::Xsph { epsilon }) => {
                pair += &format!(" + effects.viscosity (xsph, epsilon = {epsilon})")
            }
            None => {}
        }
        if let Some(gamma) = self.surface_tension {
            pair += &format!(" + effects.surface_tension (gamma = {gamma})");
        }
        if let Some(f) = &self.scene.spec.effects.wall_friction {
            pair += &format!(" + effects.wall_friction (alpha = {})", f.alpha);
        }
        if self.diffusion.is_some() {
            pair += &format!(
                " + density.diffusion (delta = {})",
                self.scene.spec.density.diffusion
            );
        }
        v.push(StageInfo {
            stage: Stage::SphForces,
            origin: pair,
            bytes_per_particle: 52,
        });
        if let Some(g) = &self.gravity {
            v.push(StageInfo {
                stage: Stage::Gravity,
                origin: format!("effects.gravity ({:?} m/s²)", g.g.to_array()),
                bytes_per_particle: 0,
            });
        }
        if let Some(origin) = self.forces_origin() {
            v.push(StageInfo {
                stage: Stage::Forces,
                origin,
                bytes_per_particle: 0,
            });
        }
        if !mixed {
            v.push(solver(Stage::TimeStep, 0));
        }
        if let Some(ViscositySpec::Xsph { epsilon }) = &self.scene.spec.effects.viscosity {
            v.push(StageInfo {
                stage: Stage::Xsph,
                origin: format!(
                    "effects.viscosity (xsph, epsilon = {epsilon}): {}",
                    Xsph::NEEDS.what
                ),
                bytes_per_particle: Xsph::NEEDS.bytes_per_particle,
            });
        }
        v.push(solver(Stage::Integrate, 0));
        if mixed {
            v.extend([
                grid(
                    Stage::MixaBlend,
                    "coupling: SPH part of the MIXA blend (eq. 11)",
                    0,
                ),
                grid(
                    Stage::Markers,
                    "coupling: MIXB and MAC moved by the grid",
                    0,
                ),
                grid(
                    Stage::MixPressureDensity,
                    "coupling: MIXB pressure from the grid, density by eq. 6",
                    0,
                ),
            ]);
        }
        v.extend([solver(Stage::Walls, 0), solver(Stage::Checks, 0)]);
        v
    }

    /// What the grid stage runs, for `macsph check`.
    fn mac_origin(&self) -> String {
        match &self.mac {
            Some(m) => {
                let g = &m.grid;
                let d = g.dims();
                format!(
                    "mac grid {}×{}×{} cells of {} m, ν = {:.3e} m²/s, poisson {:?} to {:e}",
                    d[0],
                    d[1],
                    d[2],
                    g.cell_size(),
                    g.viscosity(),
                    g.params().poisson,
                    g.params().tolerance
                )
            }
            None => "mac grid".into(),
        }
    }

    /// Whether the grid step runs beside the far share of the neighbour pass (mixed mode;
    /// default on). Off, the step runs [`Stage::MacStep`] then the whole pass, so that each
    /// is timed alone; the results are the same either way.
    pub fn set_grid_beside_forces(&mut self, on: bool) {
        self.grid_beside_forces = on;
        self.stages = self.assemble();
        self.stage_ms = vec![0.0; self.stages.len()];
    }

    /// Stages of the assembled step, in order.
    pub fn stages(&self) -> &[StageInfo] {
        &self.stages
    }

    /// Wall time of each stage in the last step, ms, in [`World::stages`] order.
    pub fn stage_ms(&self) -> &[f64] {
        &self.stage_ms
    }

    /// Active effects, one line each with their parameters: what `[effects]` declares, the
    /// density diffusion of `[density]` and the animator forces (script or live control).
    pub fn effect_lines(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(g) = &self.gravity {
            v.push(format!("gravity: acceleration = {:?} m/s²", g.g.to_array()));
        }
        match &self.scene.spec.effects.viscosity {
            Some(ViscositySpec::Artificial { alpha }) => v.push(format!(
                "viscosity: artificial (Monaghan 1992), alpha = {alpha}, c0 = {} m/s, h = {} m",
                self.params.c0, self.kernel.h
            )),
            Some(ViscositySpec::Xsph { epsilon }) => v.push(format!(
                "viscosity: xsph velocity smoothing (Monaghan 1989), epsilon = {epsilon}, h = {} m",
                self.kernel.h
            )),
            None => {}
        }
        if let Some(gamma) = self.surface_tension {
            v.push(format!(
                "surface_tension: cohesion and curvature (Akinci et al. 2013), gamma = {gamma}, support = {} m, rest density = {} kg/m³",
                self.kernel.support, self.tait.rho0
            ));
        }
        if let Some(f) = &self.scene.spec.effects.wall_friction {
            let on = f.walls.as_ref().map_or("every wall".to_string(), |w| {
                w.iter().map(|w| w.name()).collect::<Vec<_>>().join(", ")
            });
            v.push(format!(
                "wall_friction: artificial viscosity against resting walls, alpha = {}, on {on}",
                f.alpha
            ));
        }
        if self.diffusion.is_some() {
            v.push(format!(
                "density_diffusion: delta-SPH (Molteni & Colagrossi 2009, Fourtakas et al. 2019), delta = {}",
                self.scene.spec.density.diffusion
            ));
        }
        if let Some(origin) = self.forces_origin() {
            v.push(format!("forces: {origin}"));
        }
        v
    }

    /// Bytes of per-particle state held for declared effects (surface normals, XSPH
    /// corrections), as allocated now; zero when no such effect is declared.
    pub fn effect_state_bytes(&self) -> usize {
        self.normals.capacity() * std::mem::size_of::<Vec3A>() + self.scratch.effect_bytes()
    }

    pub fn gravity(&self) -> Option<&Gravity> {
        self.gravity.as_ref()
    }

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

    fn run_stages(&mut self) -> Result<(), BlowUp> {
        control::drain(self);
        for s in self.stage_ms.iter_mut() {
            *s = 0.0;
        }
        for k in 0..self.stages.len() {
            let stage = self.stages[k].stage;
            let t0 = Instant::now();
            let result = self.run_stage(stage);
            self.stage_ms[k] = t0.elapsed().as_secs_f64() * 1e3;
            result?;
        }
        self.step += 1;
        self.time += self.dt as f64;
        Ok(())
    }

    fn run_stage(&mut self, stage: Stage) -> Result<(), BlowUp> {
        match stage {
            Stage::Reorder => self.reorder_if_due(),
            Stage::Neighbours => sph::build_grid(
                &mut self.grid,
                &self.particles,
                self.coupling.as_ref().map(|c| c.in_sums.as_slice()),
            ),
            Stage::Shepard => {
                if self.step > 0 && self.step.is_multiple_of(self.params.shepard_every as u64) {
                    sph::shepard(
                        &self.kernel,
                        &self.grid,
                        &mut self.particles,
                        &mut self.scratch,
                    );
                }
            }
            Stage::Pressure => sph::equation_of_state(&self.tait, &mut self.particles),
            Stage::Normals => sph::normals(
                &self.kernel,
                &self.grid,
                &self.particles,
                &mut self.scratch,
                &mut self.normals,
            ),
            Stage::SphForces => self.sph_forces(),
            Stage::MacStepBesideForces => self.grid_beside_far_forces(),
            Stage::Xsph => {
                sph::add_smoothing(&self.grid, self.scratch.smoothing(), &mut self.particles)
            }
            Stage::Gravity => {
                if let Some(g) = &self.gravity {
                    g.apply(&mut self.particles.a, &self.particles.class);
                }
            }
            Stage::TimeStep => self.dt = self.choose_dt(),
            Stage::Integrate => {
                self.integrate();
                self.scripted_work +=
                    timed_force::work(self.control.forces(), &self.particles, self.dt);
            }
            Stage::Forces => {
                let p = &mut self.particles;
                timed_force::apply(self.control.forces(), &mut p.a, &p.sets, &p.class);
            }
            Stage::Band
            | Stage::Classify
            | Stage::Nodes
            | Stage::MacStep
            | Stage::MixbFromGrid
            | Stage::MixaBlend
            | Stage::Markers
            | Stage::MixPressureDensity => self.grid_stage(stage),
            Stage::Walls => self.guard_walls(),
            Stage::Checks => return self.check(),
        }
        Ok(())
    }

    fn wall_pressure(&self) -> sph::WallPressure {
        sph::WallPressure {
            gravity: self.gravity.map_or(Vec3::ZERO, |g| g.g),
            clamp_negative: self.tait.clamp_negative,
            mirror: self.scene.spec.particles.wall_pressure,
        }
    }

    /// The neighbour pass: whole, or, when the grid step ran beside its far share, the share
    /// near MIXB, with the MIXB velocities the grid has just given.
    fn sph_forces(&mut self) {
        let terms = pass_terms!(self);
        let hood = sph::Neighbourhood {
            kernel: &self.kernel,
            grid: &self.grid,
            boundary: &self.boundary,
            walls: self.wall_pressure(),
        };
        let p = &mut self.particles;
        // Mixed, the nodes' stage gathered; the MIXB velocities have changed since.
        let share = match (self.coupling.is_some(), self.grid_beside_forces) {
            (true, beside) => {
                sph::regather_velocities(&self.grid, p, ParticleClass::MixB, &mut self.scratch);
                if beside {
                    sph::Share::Flagged(&self.near_mixb)
                } else {
                    sph::Share::All
                }
            }
            (false, _) => {
                sph::gather(&self.grid, p, &mut self.scratch);
                sph::Share::All
            }
        };
        terms.run(Pass {
            hood,
            scratch: &mut self.scratch,
            share,
        });
        sph::scatter(&self.grid, &self.scratch, p);
    }

    /// [`Stage::MacStepBesideForces`]: the grid step (with its `u^n` sample and the animator's
    /// pushes) on one side, the neighbour pass of the particles no MIXB particle can reach on
    /// the other (from the state the nodes' stage gathered).
    fn grid_beside_far_forces(&mut self) {
        let walls = self.wall_pressure();
        let (Some(mac), Some(c)) = (self.mac.as_mut(), self.coupling.as_mut()) else {
            return;
        };
        self.near_mixb
            .near_class(&self.grid, &self.particles.class, ParticleClass::MixB);
        let terms = pass_terms!(self);
        let hood = sph::Neighbourhood {
            kernel: &self.kernel,
            grid: &self.grid,
            boundary: &self.boundary,
            walls,
        };
        let (p, control, dt) = (&self.particles, &mut self.control, self.dt as f64);
        let (scratch, near) = (&mut self.scratch, &self.near_mixb);
        let rho0 = self.tait.rho0 as f64;
        let (grid_work, ()) = rayon::join(
            || {
                coupling::from_grid::sample_before(c, p, &mac.grid);
                let work = control.push_grid(&mut mac.grid, p, dt, rho0);
                mac.step(dt);
                work
            },
            || {
                terms.run(Pass {
                    hood,
                    scratch,
                    share: sph::Share::Unflagged(near),
                });
            },
        );
        self.scripted_work += grid_work;
    }

    /// The stages of the MAC grid and the coupling (`mac` and `mixed` modes).
    fn grid_stage(&mut self, stage: Stage) {
        let Some(mac) = self.mac.as_mut() else {
            return;
        };
        let dt = self.dt;
        let p = &mut self.particles;
        match (stage, self.coupling.as_mut()) {
            (Stage::Band, Some(c)) if c.nodes.started() => {
                let nodes = &c.nodes;
                c.band.update(dt, |i, k, j| nodes.fraction_at(i, k, j));
                c.nodes.follow(&c.band, &mut mac.grid);
            }
            (Stage::Classify, Some(c)) => {
                coupling::classes::classify(c, p, &mac.grid, &self.tait);
            }
            (Stage::Nodes, Some(c)) => {
                // The neighbour pass's gather, shared: the nodes read the same state.
                sph::gather(&self.grid, p, &mut self.scratch);
                c.nodes.update(
                    &self.kernel,
                    &self.grid,
                    self.scratch.gathered(),
                    self.tait.rho0,
                    &mut mac.grid,
                    mac.body_accel,
                )
            }
            (Stage::MacStep, c) => {
                if let Some(c) = c {
                    coupling::from_grid::sample_before(c, p, &mac.grid);
                }
                self.scripted_work +=
                    self.control
                        .push_grid(&mut mac.grid, p, dt as f64, self.tait.rho0 as f64);
                mac.step(dt as f64);
            }
            (Stage::MixbFromGrid, Some(c)) => {
                coupling::from_grid::mixb_and_mac_part(c, p, &mac.grid, dt)
            }
            (Stage::MixaBlend, Some(c)) => coupling::from_grid::blend(c, p, dt),
            (Stage::Markers, Some(c)) => coupling::markers::advect(c, p, &mac.grid, dt, self.step),
            (Stage::Markers, None) => {
                coupling::markers::advect_all(p, &mac.grid, dt, &mut self.marker_scratch)
            }
            (Stage::MixPressureDensity, Some(c)) => {
                coupling::from_grid::mixb_pressure_density(c, p, &mac.grid, &self.tait)
            }
            _ => {}
        }
    }

    fn reorder_if_due(&mut self) {
        if !self.step.is_multiple_of(self.params.reorder_every as u64) {
            return;
        }
        self.grid.build(&self.particles.x, None);
        let order = std::mem::take(&mut self.grid.sorted);
        self.particles.permute(&order, &mut self.permute_scratch);
        self.grid.sorted = order;
    }

    /// `dt = min(max_dt, cfl·h/(c0 + v_max), 0.25·sqrt(h/a_max))`, or the test hook's value.
    fn choose_dt(&mut self) -> f32 {
        if let Some(dt) = self.force_next_dt.take() {
            return dt;
        }
        if self.mode == Mode::Mac {
            let stable = self
                .mac
                .as_ref()
                .map_or(f64::INFINITY, |m| m.grid.stable_dt());
            return stable.min(self.params.max_dt as f64) as f32;
        }
        let p = &self.particles;
        let (v2, a2) =
            p.v.par_iter()
                .zip(p.a.par_iter())
                .zip(p.class.par_iter())
                .with_min_len(4096)
                .filter(|(_, c)| c.is_sph_treated())
                .map(|((v, a), _)| (v.length_squared(), a.length_squared()))
                .reduce(|| (0.0, 0.0), |x, y| (x.0.max(y.0), x.1.max(y.1)));
        let h = self.kernel.h;
        let prm = &self.params;
        let mut dt = prm.max_dt.min(prm.cfl * h / (prm.c0 + v2.sqrt()));
        if a2 > 0.0 {
            dt = dt.min(0.25 * (h / a2.sqrt()).sqrt());
        }
        dt
    }

    /// Leap-frog (eq. 8) with a variable step: `v^{n+1/2} = v^{n−1/2} + ½(dt_{n−1} + dt_n)·a^n`,
    /// `x^{n+1} = x^n + dt_n·v^{n+1/2}`, `ρ^{n+1} = ρ^n + dt_n·((dρ/dt)^n + 2 v^{n+1/2}·G^n)`
    /// with `G = Σ_b ψ ∇W_ib` the walls' kernel gradient.
    ///
    /// The walls' compression is taken with the velocity that drifts the particle, so it is
    /// the change of the wall kernel sum over the drift and the wall acts as a potential. Taken
    /// with the whole-step estimate `v^n` it lags the motion: a particle bouncing off a wall is
    /// compressed too little on the way in and pushed too long on the way out. In
    /// `scenes/hard/corner_jet.toml` a lone splash particle between the two close side walls
    /// gained 15–30 % of its speed at every bounce until it passed 2 c0.
    fn integrate(&mut self) {
        let dt = self.dt;
        let kick = 0.5 * (self.dt_prev + dt);
        // A liquid that cannot pull (no tension) cannot be stretched below rest density either:
        // below ρ0 its pressure is zero anyway, and a splash particle that kept a lower density
        // would carry a pressure hole back into the bulk.
        let rho_floor = if self.tait.clamp_negative {
            self.tait.rho0
        } else {
            0.0
        };
        let p = &mut self.particles;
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
        self.dt_prev = dt;
    }

    /// Put back anything that left the fluid region; then estimate `v^{n+1}` for the next
    /// step's forces: `v^{n+1} ≈ v^{n+1/2} + ½dt_n·a^n` ("half a step ahead").
    fn guard_walls(&mut self) {
        let dt = self.dt;
        let walls = &self.walls;
        let p = &mut self.particles;
        self.wall_corrections =
            p.x.par_iter_mut()
                .zip(p.v_half.par_iter_mut())
                .zip(p.v.par_iter_mut().zip(p.a.par_iter()))
                .with_min_len(4096)
                .map(|((x, vh), (v, a))| {
                    let fixed = walls.guard(x, vh);
                    *v = *vh + *a * (0.5 * dt);
                    fixed as usize
                })
                .sum();
    }

    /// Positions, velocities and densities finite; speeds below the limit; no particle moved
    /// further than the kernel support in the step; densities within [0.3, 3]·ρ0; every
    /// particle in the fluid region.
    fn check(&self) -> Result<(), BlowUp> {
        let p = &self.particles;
        let limit2 = self.params.speed_limit * self.params.speed_limit;
        let rho0 = self.tait.rho0;
        let walls = &self.walls;
        // A particle that moves further than the kernel's support in one step has skipped
        // over its neighbours: the step is invalid whatever the wall guard did with it.
        let support = self.kernel.support;
        let reach2 = (support / self.dt.max(f32::MIN_POSITIVE)).powi(2);
        let speed2 = limit2.min(reach2);
        // Every test without a branch (`&`, not `&&`; NaN fails each comparison), so a chunk is
        // one straight pass; the first failing particle is looked for only once one fails.
        let ok = |x: Vec3, v: Vec3, r: f32| {
            let v2 = v.length_squared();
            (v2 <= speed2) & (r >= 0.3 * rho0) & (r <= 3.0 * rho0) & x.is_finite()
        };
        let all_ok =
            p.x.par_chunks(4096)
                .zip(p.v_half.par_chunks(4096).zip(p.rho.par_chunks(4096)))
                .all(|(xs, (vs, rs))| {
                    let fine = xs
                        .iter()
                        .zip(vs.iter().zip(rs))
                        .fold(true, |acc, (&x, (&v, &r))| acc & ok(x, v, r));
                    fine && xs.iter().all(|&x| walls.is_fluid(x))
                });
        if all_ok {
            return Ok(());
        }
        let bad = (0..p.len())
            .into_par_iter()
            .with_min_len(4096)
            .find_first(|&i| {
                let (x, v, r) = (p.x[i], p.v_half[i], p.rho[i]);
                !ok(x, v, r) || !walls.is_fluid(x)
            });
        let Some(i) = bad else { return Ok(()) };
        let (x, v, r) = (p.x[i], p.v_half[i], p.rho[i]);
        let quantity = if !x.is_finite() {
            format!("position = {:?} is not finite", x.to_array())
        } else if !v.is_finite() {
            format!("velocity = {:?} is not finite", v.to_array())
        } else if !r.is_finite() {
            format!("density = {r} is not finite")
        } else if v.length_squared() > limit2 {
            format!(
                "speed = {:.3} m/s exceeds the limit {:.3} m/s (twice the speed of sound)",
                v.length(),
                self.params.speed_limit
            )
        } else if v.length_squared() > reach2 {
            format!(
                "displacement in one step = {:.4} m exceeds the kernel support {support:.4} m (dt = {:.3e} s)",
                v.length() * self.dt,
                self.dt
            )
        } else if !(0.3 * rho0..=3.0 * rho0).contains(&r) {
            format!("density = {r:.3} kg/m³ is outside [0.3, 3]·ρ0")
        } else {
            format!("position = {:?} is outside the fluid region", x.to_array())
        };
        Err(BlowUp {
            step: self.step,
            time: self.time,
            particle: p.id[i],
            sets: self.set_names(p.sets[i]),
            class: p.class[i],
            quantity,
        })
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

    /// Particles per class.
    pub fn class_counts(&self) -> [usize; 4] {
        self.particles
            .class
            .par_iter()
            .with_min_len(4096)
            .fold(
                || [0usize; 4],
                |mut c, k| {
                    c[*k as usize] += 1;
                    c
                },
            )
            .reduce(
                || [0; 4],
                |a, b| [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]],
            )
    }

    /// `(max |ρ/ρ0 − 1|, mean |ρ/ρ0 − 1|)` over SPH-treated particles.
    pub fn density_error(&self) -> (f64, f64) {
        let rho0 = self.tait.rho0 as f64;
        let p = &self.particles;
        let (max, sum, n) = p
            .rho
            .par_iter()
            .zip(p.class.par_iter())
            .with_min_len(4096)
            .filter(|(_, c)| c.is_sph_treated())
            .map(|(&r, _)| {
                let e = (r as f64 / rho0 - 1.0).abs();
                (e, e, 1usize)
            })
            .reduce(
                || (0.0, 0.0, 0),
                |a, b| (a.0.max(b.0), a.1 + b.1, a.2 + b.2),
            );
        (max, if n > 0 { sum / n as f64 } else { 0.0 })
    }

    /// The fastest particle's speed at the whole step, m/s.
    pub fn max_speed(&self) -> f32 {
        self.particles
            .v
            .par_iter()
            .map(|v| v.length())
            .reduce(|| 0.0, f32::max)
    }

    /// Kinetic energy `Σ ½ m |v|²` at the whole step, joules.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        fixed_sum(p.len(), |i| {
            0.5 * p.mass[i] as f64 * p.v[i].length_squared() as f64
        })
    }

    /// Potential energy in the declared gravity (0 without gravity), joules.
    pub fn potential_energy(&self) -> f64 {
        self.gravity.map_or(0.0, |g| {
            g.potential_energy(&self.particles.x, &self.particles.mass)
        })
    }

    /// Elastic energy held in the compression of the liquid (eq. 6), joules: `Σ m_i e(ρ_i)` over
    /// the particles whose density evolves (every class but the MAC markers, whose density is
    /// the grid's). A weakly compressible liquid released from rest gives some of it back as
    /// kinetic energy, so an energy budget counts it at the start.
    pub fn elastic_energy(&self) -> f64 {
        let p = &self.particles;
        let t = self.tait;
        fixed_sum(p.len(), |i| {
            if p.class[i] == ParticleClass::Mac {
                0.0
            } else {
                p.mass[i] as f64 * t.elastic_energy(p.rho[i])
            }
        })
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        let m = &self.particles.mass;
        fixed_sum(m.len(), |i| m[i] as f64)
    }

    /// Free-surface height at each gauge, metres.
    pub fn gauge_heights(&self) -> Vec<f32> {
        self.gauges.iter().map(|g| g.height(self)).collect()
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
            l
        })
    }

    /// The neighbour grid as of the last `Neighbours` stage.
    pub fn neighbour_grid(&self) -> &NeighbourGrid {
        &self.grid
    }
}

// The animator's control channel (src/control): its stage, live sources, parameters.
impl World {
    /// Take live commands from `inbox` (console, TCP); the step gains its forces stage.
    pub fn attach_control(&mut self, inbox: control::Inbox) {
        self.control.attach(inbox);
        self.stages = self.assemble();
        self.stage_ms = vec![0.0; self.stages.len()];
    }

    /// What the forces stage applies, for `macsph check`; `None` when the step needs none (no
    /// script, no live source; MAC runs push their markers through the grid stage).
    fn forces_origin(&self) -> Option<String> {
        let script: Vec<String> = self
            .control
            .script()
            .map(|(start, c)| match c {
                control::Command::Force { set, push, until } => {
                    let what = match push {
                        control::Push::Accel(a) => format!("{:?} m/s²", a.to_array()),
                        control::Push::Newton(f) => format!("{:?} N", f.to_array()),
                    };
                    let end = match until {
                        control::Until::At(t) => format!("{t}"),
                        _ => "end".into(),
                    };
                    format!("force on `{set}`: {what} during [{start}, {end}) s")
                }
                other => format!("{other:?} at {start} s"),
            })
            .collect();
        if self.mode == Mode::Mac || (script.is_empty() && !self.control.is_live()) {
            return None;
        }
        let mut origin = "animator forces on particle sets".to_string();
        if self.control.is_live() {
            origin += " (live control)";
        }
        if !script.is_empty() {
            origin += ": ";
            origin += &script.join("; ");
        }
        Some(origin)
    }

    /// A changeable parameter's value, `None` when the scene does not declare its effect.
    pub fn parameter(&self, p: Param) -> Option<f32> {
        let spec = &self.scene.spec;
        // The grid alone has no SPH particles to tune; only its step bound applies.
        if self.mode == Mode::Mac && p != Param::MaxDt {
            return None;
        }
        match p {
            Param::Viscosity => match spec.effects.viscosity {
                Some(ViscositySpec::Artificial { alpha }) => Some(alpha),
                // XSPH's ε is another coefficient: the artificial α is not declared.
                Some(ViscositySpec::Xsph { .. }) | None => None,
            },
            Param::WallFriction => spec.effects.wall_friction.as_ref().map(|f| f.alpha),
            Param::Cfl => Some(self.params.cfl),
            Param::MaxDt => Some(self.params.max_dt),
        }
    }

    /// Change a parameter (checked by [`Param::check`], declared: [`World::parameter`]); the
    /// scene's field follows, so `check`-style descriptions stay true.
    pub fn set_parameter(&mut self, p: Param, value: f32) {
        let (c0, h) = (self.params.c0, self.kernel.h);
        let spec = &mut self.scene.spec;
        match p {
            Param::Viscosity => {
                spec.effects.viscosity = Some(ViscositySpec::Artificial { alpha: value });
                self.viscosity = Some(ArtificialViscosity::new(value, c0, h));
                if let (Some(mac), Some(_)) = (self.mac.as_mut(), self.coupling.as_ref()) {
                    mac.grid.nu = coupling::grid_viscosity(spec);
                }
            }
            Param::WallFriction => {
                if let Some(f) = spec.effects.wall_friction.as_mut() {
                    f.alpha = value;
                }
                self.wall_friction = Some(ArtificialViscosity::new(value, c0, h));
            }
            Param::Cfl => {
                spec.time.cfl = value;
                self.params.cfl = value;
            }
            Param::MaxDt => {
                spec.time.max_dt = value;
                self.params.max_dt = value;
            }
        }
        // The same stages, their descriptions refreshed. (The control state is out of the world
        // while it applies a command, so a fresh assembly would lack the forces stage.)
        let fresh = self.assemble();
        for s in self.stages.iter_mut() {
            if let Some(f) = fresh.iter().find(|f| f.stage == s.stage) {
                s.origin.clone_from(&f.origin);
            }
        }
    }
}

/// The pair effects a scene declared, copied out of the world for one neighbour pass.
#[derive(Clone, Copy)]
struct PassTerms<'a> {
    viscosity: Option<ArtificialViscosity>,
    xsph: Option<Xsph>,
    tension: Option<SurfaceTension<'a>>,
    diffusion: Option<DensityDiffusion>,
    friction: Option<ArtificialViscosity>,
}

impl PassTerms<'_> {
    /// Runs the pass monomorphised for the declared terms: nothing undeclared is in the loop.
    /// Viscosity models exclude each other (one `effects.viscosity`).
    fn run(self, pass: Pass) {
        let (diffusion, friction) = (self.diffusion, self.friction);
        match (self.viscosity, self.xsph, self.tension) {
            (Some(v), _, Some(t)) => pass.with_walls((v, t), diffusion, friction),
            (Some(v), _, None) => pass.with_walls(v, diffusion, friction),
            (None, Some(x), Some(t)) => pass.with_walls((x, t), diffusion, friction),
            (None, Some(x), None) => pass.with_walls(x, diffusion, friction),
            (None, None, Some(t)) => pass.with_walls(t, diffusion, friction),
            (None, None, None) => pass.with_walls(NoPairTerm, diffusion, friction),
        }
    }
}

/// What one share of the neighbour pass reads and writes, split-borrowed from the world.
struct Pass<'a> {
    hood: sph::Neighbourhood<'a>,
    scratch: &'a mut SphScratch,
    share: sph::Share<'a>,
}

impl Pass<'_> {
    /// Choose the density term and the wall term, then run [`sph::neighbour_pass`].
    fn with_walls<T: PairTerm>(
        self,
        term: T,
        diffusion: Option<DensityDiffusion>,
        friction: Option<ArtificialViscosity>,
    ) {
        match (diffusion, friction) {
            (Some(d), Some(f)) => self.run(term, d, f),
            (Some(d), None) => self.run(term, d, NoPairTerm),
            (None, Some(f)) => self.run(term, NoDensityTerm, f),
            (None, None) => self.run(term, NoDensityTerm, NoPairTerm),
        }
    }

    fn run<T: PairTerm, D: DensityTerm, F: PairTerm>(self, pair: T, density: D, wall: F) {
        let terms = sph::Terms {
            pair,
            density,
            wall,
        };
        sph::neighbour_pass(&self.hood, terms, self.scratch, self.share);
    }
}

/// Fill the blocks with particles on one global lattice `container.min + (k + ½)·s`, so
/// overlapping blocks share particles (which then belong to both sets) and no two particles
/// coincide. Lattice points inside solids are skipped.
fn seed_particles(
    scene: &Scene,
    walls: &Walls,
    tait: &Tait,
    gravity: Option<&Gravity>,
    mass: f32,
) -> Particles {
    let spec = &scene.spec;
    let s = spec.particles.spacing;
    let origin = walls.container.min;
    let mut taken: HashMap<IVec3, usize> = HashMap::new();
    let mut particles = Particles::default();
    let g = gravity.map_or(0.0, |g| g.g.length());
    for (k, block) in spec.blocks.iter().enumerate() {
        let bit = 1u64 << k;
        let bounds = crate::scene::block_bounds(block).expect("validated block");
        let lo = ((bounds.min - origin) / s - Vec3::splat(0.5))
            .ceil()
            .as_ivec3();
        let hi = ((bounds.max - origin) / s - Vec3::splat(0.5))
            .floor()
            .as_ivec3();
        let hydrostatic = block.hydrostatic.unwrap_or(block.box_.is_some()) && g > 0.0;
        let top = bounds.max.y;
        for kz in lo.z..=hi.z {
            for ky in lo.y..=hi.y {
                for kx in lo.x..=hi.x {
                    let idx = IVec3::new(kx, ky, kz);
                    let x = origin + (idx.as_vec3() + Vec3::splat(0.5)) * s;
                    let inside = match (&block.box_, &block.sphere) {
                        (Some(_), _) => bounds.contains(x),
                        (None, Some(sp)) => (x - Vec3::from(sp.center)).length() <= sp.radius,
                        _ => false,
                    };
                    if !inside || !walls.is_fluid(x) || !walls.container.contains_strict(x, 0.0) {
                        continue;
                    }
                    if let Some(&i) = taken.get(&idx) {
                        particles.sets[i] |= bit;
                        continue;
                    }
                    let rho = if hydrostatic {
                        tait.density(tait.rho0 * g * (top - x.y).max(0.0))
                    } else {
                        tait.rho0
                    };
                    taken.insert(idx, particles.len());
                    particles.push(x, rho, mass, bit);
                    let v = Vec3::from(block.velocity);
                    *particles.v_half.last_mut().expect("pushed") = v;
                    *particles.v.last_mut().expect("pushed") = v;
                }
            }
        }
    }
    particles
}
