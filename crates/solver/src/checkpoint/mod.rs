//! Checkpoints: the whole state of a run in one file, and a run continued from it, to the bit.
//!
//! A checkpoint holds what a step hands the next: every per-particle array, the set names, the
//! grid's fields and cell flags, the coupling's per-column band and node state, the forces
//! (the script still to come and the active ones), the energy budget, the time step's history,
//! time and step, the parameters changed since the start, the probes' filter windows, and the
//! run's place in its output (the next frame's time and number). What a scene determines (the walls, the kernel, the
//! grid's shape, the stage list) is built again from the scene's text, which the file carries.
//! Resuming is therefore `World::new(scene)` and then this state put back: a resumed run steps
//! through exactly the numbers the uninterrupted one would (`tests/checkpoint.rs`).
//!
//! The container and the particle columns are documented byte by byte in docs/checkpoints.md;
//! the rest of the state is one `postcard` section (serde's compact binary encoding, chosen for
//! being small and exact for floats, with no schema to keep beside the Rust types).

pub mod format;

use std::fmt;
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use crate::budget::EnergyBudget;
use crate::build::BuildError;
use crate::coupling::Coupling;
use crate::effects::timed_force::Forces;
use crate::instruments::probe::Probe;
use crate::mac::GridState;
use crate::params::Param;
use crate::particles::{ParticleClass, Particles};
use crate::scene::{Mode, Scene, SceneError};
use crate::world::World;
use format::{put_string, Reader, Sections, Writer};

/// Where a run stands in its output when a checkpoint is taken: a resumed run carries on from
/// here, so its frames are the uninterrupted run's, numbered alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunPoint {
    /// Simulated time at or after which the next frame is output, seconds.
    pub next_frame: f64,
    /// Frames output so far: the next frame's number.
    pub frames: u64,
    /// A frame was output at this very step (a branch's first frame then takes its number).
    pub frame_here: bool,
}

/// Why a checkpoint cannot be written, read or resumed.
#[derive(Debug)]
pub enum CheckpointError {
    /// Reading or writing the file failed.
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    /// The file does not start as a checkpoint does.
    NotACheckpoint,
    /// A checkpoint of another layout version.
    Version { found: u32, expected: u32 },
    /// The file is shorter or longer than its header says: cut off or appended to.
    Length { expected: u64, found: u64 },
    /// The bytes do not give the checksum the header holds: the file is damaged.
    Checksum { stored: u32, computed: u32 },
    /// The checksum holds but a section cannot be read (written by a different build).
    Corrupt(String),
    /// The scene the checkpoint carries (or the branch's) is refused.
    Scene(SceneError),
    /// The world cannot be built from the scene.
    Build(BuildError),
    /// A branch changes what must stay as the checkpoint has it.
    Changed { field: &'static str, why: String },
}

impl fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CheckpointError::*;
        match self {
            Io { path, error } => write!(f, "{}: {error}", path.display()),
            NotACheckpoint => f.write_str("not a macsph checkpoint (no MACSPHCK header)"),
            Version { found, expected } => write!(
                f,
                "a checkpoint of format version {found}; this macsph reads version {expected}"
            ),
            Length { expected, found } => write!(
                f,
                "the file is {found} bytes where its header says {expected}: it was cut off or \
                 added to"
            ),
            Checksum { stored, computed } => write!(
                f,
                "checksum mismatch (the header says {stored:08x}, the bytes give \
                 {computed:08x}): the file is damaged"
            ),
            Corrupt(why) => write!(f, "the checkpoint cannot be read: {why}"),
            Scene(e) => write!(f, "the checkpoint's scene: {e}"),
            Build(e) => write!(f, "the checkpoint's world: {e}"),
            Changed { field, why } => write!(
                f,
                "`{field}` differs from the checkpoint's scene ({why}); a branch may change the \
                 effects, forces, gauges, probes, output and time, not the world's make-up"
            ),
        }
    }
}

impl std::error::Error for CheckpointError {}

/// The grid's part of the state (`mac` and `mixed`).
#[derive(serde::Serialize, serde::Deserialize)]
struct GridPart {
    grid: GridState,
    body_accel: DVec3,
    substeps: u32,
    lid_work: f64,
}

/// Everything but the particles and the scene: one postcard section.
#[derive(serde::Serialize, serde::Deserialize)]
struct State {
    mode: String,
    step: u64,
    time: f64,
    dt: f32,
    dt_prev: f32,
    scripted_work: f64,
    budget: EnergyBudget,
    budget_stale: bool,
    sets: Vec<String>,
    forces: Forces,
    /// Every declared changeable parameter's value, by name.
    parameters: Vec<(String, f32)>,
    grid: Option<GridPart>,
    coupling: Option<Coupling>,
    /// The probes, with their filters' windows.
    probes: Vec<Probe>,
    /// Each load's last force and torque (N, N·m), what the next frame shows.
    loads: Vec<(DVec3, DVec3)>,
    run: RunPoint,
}

const SCENE: [u8; 4] = *b"SCEN";
const VERSION: [u8; 4] = *b"VERS";
const PARTICLES: [u8; 4] = *b"PART";
const STATE: [u8; 4] = *b"STAT";

/// Bytes a particle takes in the `PART` section at most (id, five vectors, five scalars, class,
/// sets); a column of one value for every particle (the mass, mostly; the markers' lag outside
/// mixed runs) takes one, and the sets as many bytes as their count needs.
pub const PARTICLE_BYTES: usize = 4 + 5 * 12 + 5 * 4 + 1 + 8;

impl World {
    /// The checkpoint of the world as it stands, with the run's place in its output.
    pub fn checkpoint(&self, run: RunPoint) -> Vec<u8> {
        let n = self.particles.len();
        let mut w = Writer::with_capacity(n * PARTICLE_BYTES + (1 << 16));
        w.section(VERSION, |b| {
            put_string(b, env!("CARGO_PKG_VERSION"));
        });
        w.section(SCENE, |b| {
            let path =
                std::fs::canonicalize(&self.scene.path).unwrap_or_else(|_| self.scene.path.clone());
            put_string(b, &path.to_string_lossy());
            put_string(b, &self.scene.text);
        });
        w.section(PARTICLES, |b| write_particles(b, &self.particles));
        w.section(STATE, |b| {
            let state = State {
                mode: self.mode.name().to_string(),
                step: self.step,
                time: self.time,
                dt: self.dt,
                dt_prev: self.dt_prev,
                scripted_work: self.scripted_work,
                budget: self.budget.clone(),
                budget_stale: self.budget_stale,
                sets: self.sets.clone(),
                forces: self.forces.clone(),
                parameters: (Param::ALL.iter())
                    .filter_map(|&p| Some((p.name().to_string(), self.parameter(p)?)))
                    .collect(),
                grid: self.mac.as_ref().map(|m| GridPart {
                    grid: m.grid.saved(),
                    body_accel: m.body_accel,
                    substeps: m.substeps,
                    lid_work: m.lid_work,
                }),
                coupling: self.coupling.clone(),
                probes: self.probes.clone(),
                loads: self.loads.iter().map(|l| (l.force, l.torque)).collect(),
                run,
            };
            postcard::to_io(&state, b).expect("a Vec takes every write");
        });
        w.finish()
    }

    /// Write the checkpoint to `path` ([`format::write_atomic`]: a kill while writing leaves
    /// the file that was there whole).
    pub fn write_checkpoint(&self, path: &Path, run: RunPoint) -> Result<u64, CheckpointError> {
        let bytes = self.checkpoint(run);
        format::write_atomic(path, &bytes).map_err(|error| CheckpointError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Ok(bytes.len() as u64)
    }
}

/// A checkpoint read and checked, not yet a world.
pub struct Checkpoint {
    scene: Scene,
    particles: Particles,
    state: State,
    /// The macsph version that wrote it.
    pub written_by: String,
}

impl Checkpoint {
    /// Read and check the file at `path`.
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|error| CheckpointError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_bytes(&bytes)
    }

    /// Check a checkpoint's bytes: header, length, checksum, then each section.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, CheckpointError> {
        let sections = Sections::parse(bytes)?;
        let written_by = Reader::new(sections.get(VERSION)?, "VERS").string()?;
        let this = env!("CARGO_PKG_VERSION");
        if written_by != this {
            // The state section is the solver's own types, which may change between versions.
            return Err(CheckpointError::Corrupt(format!(
                "it was written by macsph {written_by}; this is macsph {this}"
            )));
        }
        let mut r = Reader::new(sections.get(SCENE)?, "SCEN");
        let path = PathBuf::from(r.string()?);
        let text = r.string()?;
        let particles = read_particles(sections.get(PARTICLES)?)?;
        let state: State = postcard::from_bytes(sections.get(STATE)?).map_err(|e| {
            CheckpointError::Corrupt(format!(
                "its state (written by macsph {written_by}) does not decode: {e}"
            ))
        })?;
        let mut scene = Scene::parse(&path, text).map_err(CheckpointError::Scene)?;
        scene.spec.mode = (state.mode.parse::<Mode>()).map_err(CheckpointError::Corrupt)?;
        scene.revalidate().map_err(CheckpointError::Scene)?;
        Ok(Self {
            scene,
            particles,
            state,
            written_by,
        })
    }

    /// The scene the run was started from (in the mode it ran in).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// Simulated time of the checkpoint, seconds.
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Steps completed at the checkpoint.
    pub fn step(&self) -> u64 {
        self.state.step
    }
    /// The run's place in its output.
    pub fn run_point(&self) -> RunPoint {
        self.state.run
    }

    /// The world as the checkpoint left it.
    pub fn resume(self) -> Result<World, CheckpointError> {
        let scene = self.scene.clone();
        self.into_world(scene, Continue::Resume)
    }

    /// The checkpoint's world under a changed scene: the particles, the grid and the band as
    /// the checkpoint has them; the effects, gauges, probes, output, time and forces of `scene`.
    /// The forces are the scene's script from the checkpoint's time on: an entry that ended
    /// before it is past, one running at it starts again at once with its own end; forces
    /// started from the console are not carried over. What the world is made of (the mode, the
    /// container, the solids, the particles' spacing and kernel, the fluid, the blocks, the
    /// `[mac]` and `[mixed]` tables) must be the checkpoint's: a change is refused, naming it.
    pub fn branch(self, scene: Scene) -> Result<World, CheckpointError> {
        let (was, now) = (&self.scene.spec, &scene.spec);
        let fixed: [(&'static str, String, String); 10] = [
            ("mode", was.mode.name().into(), now.mode.name().into()),
            (
                "particles.spacing",
                was.particles.spacing.to_string(),
                now.particles.spacing.to_string(),
            ),
            (
                "particles.h",
                was.particles.h().to_string(),
                now.particles.h().to_string(),
            ),
            ("particles", dbg(&was.particles), dbg(&now.particles)),
            ("container", dbg(&was.container), dbg(&now.container)),
            ("solid", dbg(&was.solids), dbg(&now.solids)),
            ("fluid", dbg(&was.fluid), dbg(&now.fluid)),
            ("block", dbg(&was.blocks), dbg(&now.blocks)),
            ("mac", dbg(&was.mac), dbg(&now.mac)),
            ("mixed", dbg(&was.mixed), dbg(&now.mixed)),
        ];
        for (field, a, b) in fixed {
            if a != b {
                return Err(CheckpointError::Changed {
                    field,
                    why: format!("the checkpoint has {}, the scene {}", clip(&a), clip(&b)),
                });
            }
        }
        let same_probes = dbg(&was.probes) == dbg(&now.probes);
        self.into_world(scene, Continue::Branch { same_probes })
    }

    /// Build the world of `scene` and put the checkpoint's state into it.
    fn into_world(self, scene: Scene, how: Continue) -> Result<World, CheckpointError> {
        let mut w = World::new(scene).map_err(CheckpointError::Build)?;
        let s = self.state;
        let corrupt = |why: &str| CheckpointError::Corrupt(why.to_string());
        if self.particles.len() != w.particles.len() {
            return Err(CheckpointError::Corrupt(format!(
                "it holds {} particles where its scene makes {}",
                self.particles.len(),
                w.particles.len()
            )));
        }
        w.particles = self.particles;
        w.sets = s.sets;
        w.step = s.step;
        w.time = s.time;
        w.dt = s.dt;
        w.dt_prev = s.dt_prev;
        w.scripted_work = s.scripted_work;
        w.budget = s.budget;
        // A branch may change gravity or surface tension: its budget starts again from the
        // state it starts from.
        w.budget_stale = s.budget_stale || matches!(how, Continue::Branch { .. });
        match how {
            Continue::Resume => w.forces = s.forces,
            Continue::Branch { .. } => {
                if s.forces.is_live() {
                    w.forces.declare_live();
                }
                w.forces.drop_ended(s.time);
            }
        }
        // A branch's probes are its scene's: unchanged, they keep their filters' windows.
        let (parameters, probes) = match how {
            Continue::Resume => (s.parameters, Some(s.probes)),
            Continue::Branch { same_probes } => (Vec::new(), same_probes.then_some(s.probes)),
        };
        if let Some(probes) = probes {
            if probes.len() != w.probes.len() {
                return Err(corrupt("its probes are not its scene's"));
            }
            w.probes = probes;
        }
        for (name, value) in parameters {
            let p = Param::from_name(&name).map_err(CheckpointError::Corrupt)?;
            if w.parameter(p).map(f32::to_bits) != Some(value.to_bits()) {
                w.set_parameter(p, value);
            }
        }
        match (w.mac.as_mut(), s.grid) {
            (Some(mac), Some(g)) => {
                // A branch's gravity is its scene's.
                let fresh = (mac.body_accel, mac.grid.body_accel);
                mac.grid.restore(g.grid).map_err(CheckpointError::Corrupt)?;
                mac.body_accel = g.body_accel;
                if let Continue::Branch { .. } = how {
                    (mac.body_accel, mac.grid.body_accel) = fresh;
                }
                mac.substeps = g.substeps;
                mac.lid_work = g.lid_work;
            }
            (None, None) => {}
            _ => return Err(corrupt("its grid does not match its mode")),
        }
        match (w.coupling.as_mut(), s.coupling) {
            (Some(c), Some(saved)) => *c = saved,
            (None, None) => {}
            _ => return Err(corrupt("its coupling does not match its mode")),
        }
        if s.loads.len() != w.loads.len() {
            return Err(corrupt("its loads are not its scene's"));
        }
        for (l, (force, torque)) in w.loads.iter_mut().zip(s.loads) {
            (l.force, l.torque) = (force, torque);
        }
        w.assemble();
        Ok(w)
    }
}

/// How a checkpoint is continued.
#[derive(Clone, Copy)]
enum Continue {
    /// As it was: its forces and parameters.
    Resume,
    /// Under another scene: that scene's forces and parameters, and its probes unless it
    /// declares them as the checkpoint's scene did.
    Branch { same_probes: bool },
}

fn dbg(x: &impl fmt::Debug) -> String {
    format!("{x:?}")
}

/// At most 160 characters of a field's description.
fn clip(s: &str) -> String {
    match s.char_indices().nth(160) {
        Some((at, _)) => format!("{}…", &s[..at]),
        None => s.to_string(),
    }
}

fn write_particles(b: &mut Vec<u8>, p: &Particles) {
    let n = p.len();
    b.extend_from_slice(&(n as u64).to_le_bytes());
    for id in &p.id {
        b.extend_from_slice(&id.to_le_bytes());
    }
    for v in [&p.x, &p.v_half, &p.v, &p.a, &p.wall_grad] {
        for x in v {
            for c in x.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    for v in [&p.rho, &p.drho, &p.p] {
        for x in v {
            b.extend_from_slice(&x.to_le_bytes());
        }
    }
    for v in [&p.mass, &p.lag] {
        // 1: one value for every particle; 0: a value each.
        match v.first() {
            Some(first) if v.iter().all(|x| x.to_bits() == first.to_bits()) => {
                b.push(1);
                b.extend_from_slice(&first.to_le_bytes());
            }
            _ => {
                b.push(0);
                for x in v {
                    b.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
    }
    b.extend(p.class.iter().map(|&c| class_code(c)));
    let all = p.sets.iter().fold(0u64, |a, &s| a | s);
    let width = set_width(all);
    b.push(width as u8);
    for s in &p.sets {
        b.extend_from_slice(&s.to_le_bytes()[..width]);
    }
}

/// Bytes a particle's set mask needs: 1, 2, 4 or 8.
fn set_width(all: u64) -> usize {
    match 64 - all.leading_zeros() {
        0..=8 => 1,
        9..=16 => 2,
        17..=32 => 4,
        _ => 8,
    }
}

fn class_code(c: ParticleClass) -> u8 {
    ParticleClass::ALL.iter().position(|&k| k == c).unwrap_or(0) as u8
}

fn read_particles(bytes: &[u8]) -> Result<Particles, CheckpointError> {
    let mut r = Reader::new(bytes, "PART");
    let n = r.u64()? as usize;
    if n > bytes.len() {
        return Err(CheckpointError::Corrupt(format!(
            "the PART section claims {n} particles in {} bytes",
            bytes.len()
        )));
    }
    let f = f32::from_le_bytes;
    let v3 = |b: [u8; 12]| {
        let c = |k: usize| f32::from_le_bytes(b[k..k + 4].try_into().expect("4"));
        Vec3::new(c(0), c(4), c(8))
    };
    let id = r.column(n, u32::from_le_bytes)?;
    let x = r.column(n, v3)?;
    let v_half = r.column(n, v3)?;
    let v = r.column(n, v3)?;
    let a = r.column(n, v3)?;
    let wall_grad = r.column(n, v3)?;
    let rho = r.column(n, f)?;
    let drho = r.column(n, f)?;
    let p = r.column(n, f)?;
    let scalar = |r: &mut Reader| match r.take(1)?[0] {
        1 => Ok(vec![r.column(1, f)?[0]; n]),
        0 => r.column(n, f),
        k => Err(CheckpointError::Corrupt(format!(
            "a PART column has encoding {k}"
        ))),
    };
    let mass = scalar(&mut r)?;
    let lag = scalar(&mut r)?;
    let class = r.column(n, |[c]: [u8; 1]| {
        ParticleClass::ALL.get(c as usize).copied()
    })?;
    let class: Option<Vec<ParticleClass>> = class.into_iter().collect();
    let class =
        class.ok_or_else(|| CheckpointError::Corrupt("a particle's class is not one".into()))?;
    let width = r.take(1)?[0] as usize;
    if ![1, 2, 4, 8].contains(&width) {
        return Err(CheckpointError::Corrupt(format!(
            "the sets' width is {width} bytes"
        )));
    }
    let sets = (r.take(n * width)?.chunks_exact(width))
        .map(|c| {
            let mut b = [0; 8];
            b[..width].copy_from_slice(c);
            u64::from_le_bytes(b)
        })
        .collect();
    if !r.is_empty() {
        return Err(CheckpointError::Corrupt(
            "the PART section runs on past its last column".into(),
        ));
    }
    Ok(Particles {
        id,
        x,
        v_half,
        v,
        a,
        rho,
        drho,
        wall_grad,
        p,
        mass,
        class,
        sets,
        lag,
    })
}

/// Where and how often a run writes checkpoints (`--checkpoint-every`, `--checkpoint-dir`).
#[derive(Clone, Debug)]
pub struct CheckpointPlan {
    /// Simulated time between checkpoints, seconds (infinite: only those asked for by the
    /// `checkpoint` command).
    pub every: f64,
    /// The folder the files go in, `<name>_<step:08>.ckpt`.
    pub dir: PathBuf,
    /// The files' name before the step: the scene's name by default; a branch's carries
    /// where it branched (`<scene>_from<step>`), so it never overwrites the original's.
    pub name: Option<String>,
}

impl CheckpointPlan {
    /// The first checkpoint time after `t`: the next whole multiple of `every`.
    pub fn next_after(&self, t: f64) -> f64 {
        (((t + 1e-12) / self.every).floor() + 1.0) * self.every
    }

    /// The file of the checkpoint at the world's present step.
    pub fn path(&self, w: &World) -> PathBuf {
        let name = self.name.as_deref().unwrap_or(&w.scene.name);
        self.dir.join(format!("{name}_{:08}.ckpt", w.step))
    }
}
