//! Building the world a scene describes: the derived SPH parameters, the declared effects, the
//! seeded particles, the wall particles, the gauges, the MAC grid (mode `mac`: the whole
//! container; mode `mixed`: the shortened mesh under the SPH band with its two prescribed rows
//! and their nodes), the script of forces, and the assembled step.

pub mod seed;

use std::fmt;

use glam::Vec3;

use crate::budget::EnergyBudget;
use crate::coupling::{self, Coupling, Layout, MacState};
use crate::effects::timed_force::{Forces, Push, Scripted, Until};
use crate::effects::{ArtificialViscosity, Declared, DensityDiffusion, Gravity, Xsph};
use crate::gauge::Gauge;
use crate::geometry::Aabb;
use crate::instruments::load::Load;
use crate::kernel::Kernel;
use crate::mac::MacGrid;
use crate::particles::{ParticleClass, PermuteScratch};
use crate::scene::{Mode, Scene, SceneSpec, ViscositySpec};
use crate::solid::Solid;
use crate::sph::boundary::{Boundary, Walls};
use crate::sph::grid::{CellLayout, NeighbourGrid, CELLS_PER_SUPPORT};
use crate::sph::{self, SphScratch, Tait};
use crate::world::{SphParams, World};

/// A world that cannot be built from a scene.
#[derive(Debug)]
pub struct BuildError(pub String);
impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for BuildError {}

/// The effects `spec` declares, with the constants they derive from the fluid and the kernel.
fn effects(spec: &SceneSpec, kernel: Kernel, c0: f32) -> Declared {
    let h = kernel.h;
    let rho0 = spec.fluid.rest_density;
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
    Declared {
        gravity,
        viscosity,
        xsph,
        surface_tension: spec.effects.surface_tension.map(|st| st.gamma),
        diffusion,
        wall_friction,
    }
}

/// The scene's `[[force]]` script (validated: sets exist, windows on a set do not overlap).
fn script(spec: &SceneSpec) -> Forces {
    Forces::new(
        spec.forces
            .iter()
            .map(|f| Scripted {
                start: f.start,
                set: f.set.clone(),
                push: match (f.acceleration, f.force) {
                    (_, Some(n)) => Push::Newton(Vec3::from(n)),
                    (Some(a), None) => Push::Accel(Vec3::from(a)),
                    (None, None) => Push::Accel(Vec3::ZERO),
                },
                until: f.end.map_or(Until::Stopped, Until::At),
            })
            .collect(),
    )
}

/// The MAC grid and the coupling: none (`sph`), the whole container (`mac`), or the shortened
/// mesh under the SPH band with its two prescribed rows and their nodes (`mixed`).
struct GridParts<'a> {
    scene: &'a Scene,
    walls: &'a Walls,
    body: Vec3,
    layout: CellLayout,
    boundary: &'a Boundary,
    kernel: &'a Kernel,
    /// The seeded particles' positions and velocities (the band's first reading).
    positions: &'a [Vec3],
    velocities: &'a [Vec3],
}

impl GridParts<'_> {
    fn build(self) -> Result<(Option<MacState>, Option<Coupling>), BuildError> {
        let (scene, spec) = (self.scene, &self.scene.spec);
        let grid_err =
            |e: crate::mac::MacError| BuildError(format!("{}: [mac]: {e}", scene.path.display()));
        match spec.mode {
            Mode::Sph => Ok((None, None)),
            Mode::Mac => {
                let nu = spec.fluid.viscosity as f64;
                let mut grid =
                    MacGrid::new(self.walls.container, &spec.mac, nu).map_err(grid_err)?;
                for so in &self.walls.solids {
                    grid.mark_solid_where(|c| so.contains_cell_center(c));
                }
                Ok((Some(MacState::new(grid, self.body)), None))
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
                // The liquid's own viscosity (the particles' artificial one is the SPH scheme's:
                // see `coupling`).
                let nu = spec.fluid.viscosity as f64;
                // The grid's walls are the particles' (free-slip) unless the scene says otherwise.
                let mut params = spec.mac.clone();
                params.wall.get_or_insert(crate::mac::WallKind::FreeSlip);
                let mut grid = MacGrid::with_dims(lay.origin, lay.cell, lay.dims, &params, nu)
                    .map_err(grid_err)?;
                for so in &self.walls.solids {
                    grid.mark_solid_where(|c| so.contains_cell_center(c));
                }
                grid.set_prescribed_row(lay.row);
                grid.set_velocity_interface(true);
                let mut band = coupling::band::Band::new(lay);
                // The thin band's columns start below the mesh's top row.
                let (nx, nz) = band.columns();
                if lay.start_drop > 0 {
                    for k in 0..nz {
                        for i in 0..nx {
                            grid.set_column_top(i + 1, k + 1, band.node_row(i, k));
                        }
                    }
                }
                let mut surface = coupling::surface::SurfaceHeights::new(
                    &lay,
                    &grid,
                    spec.container.max[1],
                    spec.particles.spacing,
                );
                let mut nodes = coupling::nodes::Nodes::new(
                    &mut grid,
                    &band,
                    &self.layout,
                    self.boundary,
                    self.kernel,
                    spec.fluid.rest_density,
                );
                // Columns with no liquid to hold are released before the first step.
                surface.measure(self.positions, self.velocities);
                let read = coupling::band::Readings {
                    surface: &surface.heights,
                    liquid_speed: &surface.speeds,
                    energy_rising: false,
                };
                // A column beside one released reads that one's surface too: settle.
                for _ in 0..nx.max(nz) {
                    band.update(0.0, read, |_, _, _| 1.0);
                    if band.changed.is_empty() {
                        break;
                    }
                    nodes.follow(&band, &mut grid);
                }
                Ok((
                    Some(MacState::new(grid, self.body)),
                    Some(Coupling::new(band, nodes, surface)),
                ))
            }
        }
    }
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
        let (cell, pad) = crate::solid::field_grid(s, h);
        let solids = (scene.solids.iter())
            .map(|d| Solid::new(d.name.clone(), d.shape.clone(), cell, pad))
            .collect();
        let walls = Walls {
            container,
            solids,
            margin: 0.05 * s,
        };
        let effects = effects(spec, kernel, c0);
        let mass = rho0 * s * s * s;
        let particles = seed::particles(&scene, &walls, &tait, effects.gravity.as_ref(), mass)
            .map_err(|e| BuildError(format!("{}: {e}", scene.path.display())))?;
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
            let names: Vec<&str> = walls.solids.iter().map(|s| s.name.as_str()).collect();
            boundary.set_rough(|p, owner| f.acts_at(p, owner, &container, &names));
        }
        let frame = crate::gauge::GaugeFrame {
            kernel: &kernel,
            rho0,
            container: &container,
            spacing: s,
        };
        let gauges = (spec.gauges.iter())
            .map(|g| Gauge::new(g, &boundary, &frame))
            .collect();
        let probes = (spec.probes.iter())
            .map(|p| crate::instruments::probe::Probe::new(p, &boundary, &kernel, rho0))
            .collect();
        let (mac, coupling) = GridParts {
            scene: &scene,
            walls: &walls,
            body: effects.gravity.map_or(Vec3::ZERO, |g| g.g),
            layout,
            boundary: &boundary,
            kernel: &kernel,
            positions: &particles.x,
            velocities: &particles.v,
        }
        .build()?;
        let forces = script(spec);
        // The load on every solid the scene asks it of.
        let loads = (spec.solids.iter().zip(&walls.solids).enumerate())
            .filter(|(_, (sp, _))| sp.load)
            .map(|(k, (_, so))| Load::new(so, k, &boundary, mac.as_ref().map(|m| &m.grid)))
            .collect();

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
            probes,
            loads,
            effects,
            normals: Vec::new(),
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
            forces,
            scripted_work: 0.0,
            budget: EnergyBudget::default(),
            budget_stale: false,
            events: Vec::new(),
            marker_scratch: Vec::new(),
            grid_beside_forces: true,
            near_mixb: sph::CellSplit::default(),
            scene,
        };
        world.assemble();
        sph::equation_of_state(&world.tait, &mut world.particles);
        // Initial classes: all markers (mac), or by height (mixed).
        if world.mode == Mode::Mac {
            world.particles.class.fill(ParticleClass::Mac);
        }
        if let (Some(mac), Some(c)) = (world.mac.as_ref(), world.coupling.as_mut()) {
            coupling::classes::classify(c, &mut world.particles, &mac.grid, &world.tait);
        }
        world.restart_energy_budget();
        Ok(world)
    }
}
