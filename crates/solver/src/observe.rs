//! The interface between the simulation and whatever watches it (a recorder, a CSV writer,
//! a test). The simulation side builds [`Frame`] snapshots and [`MetricsRow`]s; observers
//! consume them and never reach into the solver.

use std::sync::Arc;

use crate::geometry::Aabb;
use crate::particles::ParticleClass;
use crate::sph::check::BlowUp;

/// Static facts about a run, sent once before the first frame.
#[derive(Clone, Debug, Default)]
pub struct RunInfo {
    /// Scene name (file stem).
    pub scene_name: String,
    /// The scene file's text, verbatim.
    pub scene_text: String,
    /// Solver mode: `sph`, `mac` or `mixed`.
    pub mode: String,
    /// The container (solid walls on all six sides), metres.
    pub container: Aabb,
    /// The static solids inside the container, each its name and surface, metres.
    pub solids: Vec<SolidSurface>,
    /// Radius to draw a particle with: half the particle spacing, metres.
    pub particle_radius: f32,
    /// Names of the particle sets, in id order.
    pub sets: Vec<String>,
    /// The assembled step, one line per stage (`stage: effect`).
    pub stages: Vec<String>,
    /// Active effects and their parameters, one line each.
    pub effects: Vec<String>,
    /// Metric column names, in the order of every [`MetricsRow::values`].
    pub metric_names: Arc<[String]>,
    /// Output frames per simulated second.
    pub output_fps: f64,
    /// Rest density `ρ0`, kg/m³ (the density colour map's reference).
    pub rest_density: f32,
    /// Top of the pressure colour map, Pa: `ρ0·|g|·H` with `H` the container's height (the
    /// hydrostatic pressure under a full container), or `P0/10` without gravity.
    pub pressure_scale: f32,
    /// Where the scene's probes, gauges and loads stand (their readings come with each
    /// [`Frame`]).
    pub instruments: InstrumentPlaces,
}

/// Where a scene's instruments stand, for viewers; each list in the scene's order, the order of
/// [`Readings`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InstrumentPlaces {
    pub probes: Vec<ProbePlace>,
    pub gauges: Vec<GaugePlace>,
    pub loads: Vec<LoadPlace>,
}

/// A pressure probe (`[[probe]]`): its name and point, m.
#[derive(Clone, Debug, PartialEq)]
pub struct ProbePlace {
    pub name: String,
    pub at: [f32; 3],
}

/// A wave gauge (`[[gauge]]`): its name and its vertical wire from `foot` (on the container's
/// floor) to `head` (at its lid), m.
#[derive(Clone, Debug, PartialEq)]
pub struct GaugePlace {
    pub name: String,
    pub foot: [f32; 3],
    pub head: [f32; 3],
}

/// A solid whose load is read (`[[solid]] load = true`).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadPlace {
    pub name: String,
    /// The centre of the solid's bounds (the torque's reference point), m.
    pub centre: [f32; 3],
    /// A force scale, N: [`RunInfo::pressure_scale`] on the bounds' horizontal face. A viewer
    /// draws a load of this size as long as the container is high, so the buoyancy of a box
    /// held under water (`ρ0·|g|·V`) draws an arrow as long as the box is high.
    pub reference: f32,
}

/// The instruments' readings at one frame, in the order of [`InstrumentPlaces`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Readings {
    /// Each probe's pressure, Pa (its filtered value when it has a filter); empty before the
    /// first step, since a stage of the step reads probes and loads.
    pub probes: Vec<f32>,
    /// Each gauge's surface height, m.
    pub gauges: Vec<f32>,
    /// Each load's force, N; empty before the first step.
    pub loads: Vec<[f32; 3]>,
}

/// A solid's surface for viewers and exports: triangles facing out, world coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolidSurface {
    pub name: String,
    pub mesh: crate::solid::TriangleMesh,
}

/// Heights (metres, `y` up) of the mixed model's layer boundaries at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct Layers {
    /// SPH/MIXA limit `l` (the thin band: its columns' mean limit).
    pub sph_mixa: f32,
    /// MIXA/MIXB boundary (`l − 2h`).
    pub mixa_mixb: f32,
    /// MIXB/MAC boundary (`l − 4h`).
    pub mixb_mac: f32,
    /// The MAC mesh's extent.
    pub grid_bounds: Aabb,
    /// Columns whose limit has dropped below `l` (the band following the surface): each
    /// column's footprint, `[x_min, z_min, x_max, z_max]`, and its SPH/MIXA limit, metres.
    pub dropped: Vec<([f32; 4], f32)>,
}

/// The particles after one stage of a stage-by-stage step (`step --stages`).
#[derive(Clone, Debug)]
pub struct StageFrame {
    /// The stage's place in the step, from 0.
    pub index: usize,
    /// The stage's name ([`crate::stage::Stage::name`]).
    pub name: &'static str,
    /// The per-particle fields the stage writes ([`crate::stage::Stage::changes`]).
    pub changed: &'static [&'static str],
    /// The particles as the stage left them (`step` and `time` are the step's start; every
    /// per-particle field is filled), and after the grid's stage the grid's slice.
    pub frame: Frame,
    /// Accelerations, m/s².
    pub accelerations: Vec<[f32; 3]>,
}

/// One output frame: a snapshot of every particle, owned so it can cross a thread.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// The frame's number in its run, from 0 at the run's start (a resumed run goes on
    /// counting).
    pub index: u64,
    pub step: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Positions, metres.
    pub positions: Vec<[f32; 3]>,
    /// Velocities, m/s (empty when no observer asked for them).
    pub velocities: Vec<[f32; 3]>,
    /// Stable particle ids (a particle keeps its id when the storage is re-sorted; blow-up
    /// reports name it).
    pub ids: Vec<u32>,
    /// Densities, kg/m³.
    pub densities: Vec<f32>,
    /// Pressures, Pa.
    pub pressures: Vec<f32>,
    /// Class of each particle.
    pub classes: Vec<ParticleClass>,
    /// Bit `k` set when the particle belongs to set `k` of [`RunInfo::sets`].
    pub set_bits: Vec<u64>,
    /// Layer heights in mixed mode.
    pub layers: Option<Layers>,
    /// Active animator forces: (set name, centre of mass, acceleration m/s²).
    pub forces: Vec<(String, [f32; 3], [f32; 3])>,
    /// A slice of the MAC grid (`mac` and `mixed` modes, when an observer asks for it).
    pub grid: Option<GridSlice>,
    /// What the scene's instruments read (empty lists when it declares none).
    pub readings: Readings,
}

/// One plane of MAC cells, `z` constant through their centres, and the grid's worst cell.
/// Per-cell vectors hold the slice's non-solid cells, `i` fastest, then `j`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GridSlice {
    /// Interior cell counts of the grid, `[nx, ny, nz]`.
    pub dims: [usize; 3],
    /// The slice's cell layer `k` (1-based, as [`crate::mac::MacGrid::index`]).
    pub k: usize,
    /// Cell edge, m.
    pub cell_size: f32,
    /// Cell centres, m.
    pub centres: Vec<[f32; 3]>,
    /// Pressure at the centre, Pa (`ρ0` times the grid's kinematic pressure).
    pub pressure: Vec<f32>,
    /// Velocity at the centre (the mean of each axis's two faces), m/s.
    pub velocity: Vec<[f32; 3]>,
    /// Discrete divergence of the cell, 1/s.
    pub divergence: Vec<f32>,
    /// The fluid cell of the whole grid with the largest `|div u|`, in or out of the slice.
    pub max_divergence: Option<CellValue>,
}

/// A cell of the MAC grid and a value there.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellValue {
    /// `(i, j, k)`, 1-based.
    pub cell: [usize; 3],
    /// Its centre, m.
    pub centre: [f32; 3],
    pub value: f32,
}

/// One row of per-step metrics; names are in [`RunInfo::metric_names`].
#[derive(Clone, Debug)]
pub struct MetricsRow {
    pub step: u64,
    pub time: f64,
    pub values: Vec<f64>,
}

/// Something that watches a run. All methods have no-op defaults.
pub trait Observer: Send {
    /// Called once before the first step.
    fn begin(&mut self, _info: &RunInfo) -> anyhow::Result<()> {
        Ok(())
    }
    /// Whether this observer wants particle velocities in frames (they cost a copy).
    fn wants_velocities(&self) -> bool {
        false
    }
    /// Whether this observer wants frames at all.
    fn wants_frames(&self) -> bool {
        false
    }
    /// Whether this observer wants a [`GridSlice`] in frames (it costs a pass over the grid).
    fn wants_grid_slice(&self) -> bool {
        false
    }
    /// Whether this observer wants the particles after every stage of a step the animator
    /// asked to see stage by stage (`step --stages`).
    fn wants_stages(&self) -> bool {
        false
    }
    /// The particles after one stage of a stage-by-stage step.
    fn stage(&mut self, _stage: &StageFrame) -> anyhow::Result<()> {
        Ok(())
    }
    /// Whether this observer wants metric rows.
    fn wants_metrics(&self) -> bool {
        false
    }
    /// An output frame (at the scene's output rate).
    fn frame(&mut self, _frame: &Frame) -> anyhow::Result<()> {
        Ok(())
    }
    /// A metrics row (every step).
    fn metrics(&mut self, _row: &MetricsRow) -> anyhow::Result<()> {
        Ok(())
    }
    /// After every step: the completed steps, the simulated time and the time the run ends at,
    /// seconds (for a progress display).
    fn stepped(&mut self, _step: u64, _time: f64, _until: f64) {}
    /// A log line (an applied command, a warning, the reason a run stopped).
    fn log(&mut self, _step: u64, _time: f64, _level: LogLevel, _text: &str) {}
    /// The run stopped on a blow-up (just before [`Observer::finish`]); by default an error
    /// line with the report.
    fn blow_up(&mut self, report: &BlowUp) {
        self.log(
            report.step,
            report.time,
            LogLevel::Error,
            &report.to_string(),
        );
    }
    /// Called once at the end, also after a failure: the output must be left valid.
    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogLevel {
    Info,
    Warn,
    Error,
}

/// A line of the run's log, at the step and simulated time it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub step: u64,
    pub time: f64,
    pub level: LogLevel,
    pub text: String,
}

/// An observer that does nothing: for tests and benchmarks.
pub struct NoopObserver;
impl Observer for NoopObserver {}
