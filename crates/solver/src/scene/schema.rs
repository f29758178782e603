//! The scene schema. Every field is documented with its unit and default; `scenes/README.md`
//! restates this for scene authors.

use glam::Vec3;
use serde::Deserialize;

use crate::geometry::Aabb;

/// The whole scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Solver mode. Default `sph`.
    #[serde(default)]
    pub mode: Mode,
    /// The container: an axis-aligned box with solid walls on all six sides.
    pub container: BoxSpec,
    /// Static solids inside the container (`[[solid]]`): boxes, spheres, cylinders, meshes.
    #[serde(default, rename = "solid")]
    pub solids: Vec<SolidSpec>,
    /// Particle spacing and smoothing length.
    pub particles: ParticleParams,
    /// Fluid constants.
    #[serde(default)]
    pub fluid: FluidParams,
    /// Named fluid blocks (`[[block]]`); each is a particle set.
    #[serde(rename = "block")]
    pub blocks: Vec<BlockSpec>,
    /// Time stepping.
    #[serde(default)]
    pub time: TimeParams,
    /// Bounding the drift of the continuity density.
    #[serde(default)]
    pub density: DensityParams,
    /// Effects to simulate: only what is listed runs.
    #[serde(default)]
    pub effects: EffectsSpec,
    /// Wave gauges (`[[gauge]]`).
    #[serde(default, rename = "gauge")]
    pub gauges: Vec<GaugeSpec>,
    /// Pressure probes (`[[probe]]`).
    #[serde(default, rename = "probe")]
    pub probes: Vec<ProbeSpec>,
    /// Recorded output.
    #[serde(default)]
    pub output: OutputParams,
    /// The MAC grid (`mode = "mac"` and `"mixed"`): `[mac]`, every field optional (see
    /// [`crate::mac::MacParams`]).
    #[serde(default)]
    pub mac: crate::mac::MacParams,
    /// The mixed model's SPH/MIXA limit (`mode = "mixed"`): `[mixed]`.
    #[serde(default)]
    pub mixed: Option<MixedParams>,
    /// Timed forces on particle sets (`[[force]]`), e.g. to raise a block of liquid.
    #[serde(default, rename = "force")]
    pub forces: Vec<ForceSpec>,
}

/// The mixed model's interface: the SPH/MIXA limit `l`, fixed for the run. Give `limit` or
/// `depth`. Below `l` lie the MIXA band (`2h`), the MIXB band (`2h`) and the MAC bulk.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MixedParams {
    /// `l` as an absolute height, metres.
    #[serde(default)]
    pub limit: Option<f32>,
    /// `l` as a depth below the initial free surface (the top of the highest box block standing
    /// on the floor), metres.
    #[serde(default)]
    pub depth: Option<f32>,
    /// `[mixed.follow]`: the SPH band follows the free surface down where it comes near the
    /// grid (a crater, a deep trough). Without it the limit is `l` everywhere, all run long.
    #[serde(default)]
    pub follow: Option<FollowParams>,
    /// The thin band, instead of `limit`/`depth` and `[mixed.follow]`: every column's limit
    /// sits this far under the column's own free surface, metres, and moves with it, up and
    /// down, in whole MAC cells; the grid runs all the liquid beneath. At least `3h` (the nodes
    /// `2h` above the limit and `h` under the surface).
    #[serde(default)]
    pub thickness: Option<f32>,
    /// A released column (one the band hands wholly to SPH) is taken back only while the liquid
    /// over it and its neighbours moves slower than this, m/s. Default `0.1·sqrt(2 g H)`, `H`
    /// the initial surface's height above the floor.
    #[serde(default)]
    pub calm_speed: Option<f32>,
}

/// How the SPH band follows the surface (`[mixed.follow]`). The limit is kept per column of MAC
/// cells: where the liquid fraction at a column's nodes falls (the surface is coming down
/// towards them), its limit, its bands and its grid's top drop one whole cell; where the
/// liquid has covered the cell above the nodes again for `hold` seconds, they rise one cell.
/// Neighbouring columns differ by at most one cell.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct FollowParams {
    /// How far a column's limit may drop below `l`, metres; whole MAC cells, rounded down.
    /// Default: as far as the layout allows (the lowest limit's MIXA and MIXB bands above the
    /// floor, a fluid row under the lowest nodes).
    #[serde(default)]
    pub max_drop: Option<f32>,
    /// A column drops one cell when the liquid fraction at its nodes (`Σ V_j W`: 1 with the
    /// node's whole kernel in liquid, about 0.5 with the surface at the node) falls below this.
    /// Default 0.9.
    #[serde(default = "FollowParams::default_lower_below")]
    pub lower_below: f32,
    /// A dropped column rises one cell when the fraction at the cell above its nodes has stayed
    /// at or above this for `hold`. Default 0.98.
    #[serde(default = "FollowParams::default_raise_above")]
    pub raise_above: f32,
    /// Seconds the covering must last before a column rises. Default 0.05.
    #[serde(default = "FollowParams::default_hold")]
    pub hold: f32,
}

impl FollowParams {
    fn default_lower_below() -> f32 {
        0.9
    }
    fn default_raise_above() -> f32 {
        0.98
    }
    fn default_hold() -> f32 {
        0.05
    }
}

impl FollowParams {
    /// The thin band's rules (`[mixed] thickness`): only `hold` applies, the seconds a column
    /// must have had a cell of liquid more than `thickness` above its limit before it rises:
    /// 1 ms, a few steps, so that a flickering reading does not move the band while a column
    /// may still rise a cell per millisecond (the rising cubes' columns lagged up to three cells
    /// behind their surface with 10 ms).
    pub fn thin() -> Self {
        Self {
            hold: 0.001,
            ..Self::default()
        }
    }
}

impl Default for FollowParams {
    fn default() -> Self {
        Self {
            max_drop: None,
            lower_below: Self::default_lower_below(),
            raise_above: Self::default_raise_above(),
            hold: Self::default_hold(),
        }
    }
}

/// A scripted force on one particle set (`[[force]]`): an acceleration of every particle of
/// the set, or a total force spread over its mass, from `start` to `end` of simulated time. At
/// most one force acts on a set at a time, so the windows of one set must not overlap.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceSpec {
    /// Name of the particle set (a block's name). Required.
    pub set: String,
    /// Acceleration `[x, y, z]`, m/s² (added to gravity). Give this or `force`.
    #[serde(default)]
    pub acceleration: Option<[f32; 3]>,
    /// Total force `[x, y, z]`, N, spread over the set's mass when it starts (each particle
    /// takes `force / set mass`). Give this or `acceleration`.
    #[serde(default)]
    pub force: Option<[f32; 3]>,
    /// Simulated time it starts, seconds. Default 0.
    #[serde(default)]
    pub start: f64,
    /// Simulated time it ends, seconds. Default: the end of the run.
    #[serde(default)]
    pub end: Option<f64>,
}

/// Which solver runs the liquid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Weakly compressible SPH everywhere.
    #[default]
    Sph,
    /// The MAC grid alone (closed, completely filled domains).
    Mac,
    /// MAC in the deep bulk, SPH near the surface, MIXA/MIXB layers between.
    Mixed,
}

impl Mode {
    /// Every mode, in the order the documentation lists them.
    pub const ALL: [Mode; 3] = [Mode::Sph, Mode::Mac, Mode::Mixed];

    /// The scene file's and the command line's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Sph => "sph",
            Mode::Mac => "mac",
            Mode::Mixed => "mixed",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;

    fn from_str(s: &str) -> Result<Mode, String> {
        Mode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("no mode {s:?}; the modes are sph, mac and mixed"))
    }
}

/// An axis-aligned box, metres.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Lower corner `[x, y, z]`, metres (`y` is up).
    pub min: [f32; 3],
    /// Upper corner `[x, y, z]`, metres.
    pub max: [f32; 3],
}

impl BoxSpec {
    pub fn aabb(&self) -> Aabb {
        Aabb::new(Vec3::from(self.min), Vec3::from(self.max))
    }
}

/// A static solid (`[[solid]]`). Give one shape: `min` and `max` (a box), `sphere`,
/// `cylinder` or `mesh`; place it with `scale` (meshes), `rotate` and `translate`:
/// `world = pivot + translate + R_z·R_y·R_x·(scale ⊙ (p − pivot))`, the pivot a mesh file's
/// origin or the centre of a box, sphere or cylinder.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidSpec {
    /// Name (letters, digits, `_`, `-`), unique among solids. Default `solid<i>`, `i` from 0.
    #[serde(default)]
    pub name: Option<String>,
    /// Report the liquid's load on the solid every step (`force_<name>_*`, `torque_<name>_*`;
    /// [`crate::instruments::load`]). Default false: it costs about a neighbour pass over the
    /// particles within `2h` of the solid.
    #[serde(default)]
    pub load: bool,
    /// A box's lower corner `[x, y, z]`, metres (with `max`).
    #[serde(default)]
    pub min: Option<[f32; 3]>,
    /// A box's upper corner `[x, y, z]`, metres (with `min`).
    #[serde(default)]
    pub max: Option<[f32; 3]>,
    /// A sphere.
    #[serde(default)]
    pub sphere: Option<SphereSpec>,
    /// A cylinder.
    #[serde(default)]
    pub cylinder: Option<CylinderSpec>,
    /// A closed triangle mesh: an `.obj` or `.stl` file (ASCII or binary), its path relative to
    /// the scene file.
    #[serde(default)]
    pub mesh: Option<std::path::PathBuf>,
    /// A mesh's scale: one factor or `[x, y, z]`, applied first, in the file's frame. Default 1.
    #[serde(default)]
    pub scale: Option<Scale>,
    /// Rotation, degrees `[x, y, z]`: about x first, then y, then z (the world's axes through
    /// the pivot). Default none.
    #[serde(default)]
    pub rotate: Option<[f32; 3]>,
    /// Translation `[x, y, z]`, metres, applied last. Default none.
    #[serde(default)]
    pub translate: Option<[f32; 3]>,
}

/// A mesh's scale factor: uniform or per axis.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

impl Scale {
    pub fn vector(self) -> Vec3 {
        match self {
            Scale::Uniform(k) => Vec3::splat(k),
            Scale::Axes(a) => Vec3::from(a),
        }
    }
}

/// A cylinder: its axis from `from` to `to`, metres, and its radius.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    /// One end's centre `[x, y, z]`, metres.
    pub from: [f32; 3],
    /// The other end's centre `[x, y, z]`, metres.
    pub to: [f32; 3],
    /// Radius, metres.
    pub radius: f32,
}

/// A sphere, metres.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre `[x, y, z]`, metres.
    pub center: [f32; 3],
    /// Radius, metres.
    pub radius: f32,
}

/// Particle spacing and smoothing length.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleParams {
    /// Initial distance between neighbouring particles (a cubic lattice), metres. Required.
    pub spacing: f32,
    /// Smoothing length `h`, metres; the kernel's support is `2h`. Default `1.2 × spacing`.
    #[serde(default)]
    pub h: Option<f32>,
    /// The smoothing kernel's shape. Default the paper's spiky kernel (eq. 7).
    #[serde(default)]
    pub kernel: crate::kernel::Shape,
    /// How the walls take a fluid particle's pressure (see [`crate::sph::WallMirror`]):
    /// `"gradient"` (default) or `"hydrostatic"`.
    #[serde(default)]
    pub wall_pressure: crate::sph::WallMirror,
    /// Reorder particles by neighbour cell every this many steps (cache locality). Default 20.
    #[serde(default = "default_reorder_every")]
    pub reorder_every: u32,
}

fn default_reorder_every() -> u32 {
    20
}

impl ParticleParams {
    /// The smoothing length in force.
    pub fn h(&self) -> f32 {
        self.h.unwrap_or(1.2 * self.spacing)
    }
}

/// Fluid constants.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidParams {
    /// Rest density `ρ0`, kg/m³. Default 1000 (water).
    #[serde(default = "default_rest_density")]
    pub rest_density: f32,
    /// Numerical speed of sound `c0`, m/s; sets the Tait constant `P0 = ρ0·c0²/7`.
    /// Give this or `p0`, not both. Default 30 when neither is given.
    #[serde(default)]
    pub speed_of_sound: Option<f32>,
    /// Tait constant `P0` of eq. 6, Pa. Alternative to `speed_of_sound`.
    #[serde(default)]
    pub p0: Option<f32>,
    /// Kinematic viscosity `ν`, m²/s, used by the MAC grid's diffusion. Default 1e-6 (water).
    #[serde(default = "default_viscosity")]
    pub viscosity: f32,
    /// Clamp negative Tait pressures to zero (no tension at the free surface); density is then
    /// also kept at or above `rest_density`. Default true.
    #[serde(default = "yes")]
    pub clamp_negative_pressure: bool,
}

fn default_rest_density() -> f32 {
    1000.0
}
fn default_viscosity() -> f32 {
    1e-6
}
fn yes() -> bool {
    true
}

impl Default for FluidParams {
    fn default() -> Self {
        Self {
            rest_density: default_rest_density(),
            speed_of_sound: None,
            p0: None,
            viscosity: default_viscosity(),
            clamp_negative_pressure: true,
        }
    }
}

impl FluidParams {
    /// Speed of sound in force, m/s.
    pub fn c0(&self) -> f32 {
        match (self.speed_of_sound, self.p0) {
            (Some(c), _) => c,
            (None, Some(p0)) => (7.0 * p0 / self.rest_density).sqrt(),
            (None, None) => 30.0,
        }
    }
    /// Tait constant `P0`, Pa.
    pub fn p0(&self) -> f32 {
        self.p0
            .unwrap_or_else(|| self.rest_density * self.c0() * self.c0() / 7.0)
    }
}

/// A named block of fluid: a box or a sphere. Every block is a particle set.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockSpec {
    /// Set name (letters, digits, `_`, `-`); unique. Required.
    pub name: String,
    /// The block as a box (give `box` or `sphere`).
    #[serde(default, rename = "box")]
    pub box_: Option<BoxSpec>,
    /// The block as a sphere.
    #[serde(default)]
    pub sphere: Option<SphereSpec>,
    /// Initial velocity `[x, y, z]`, m/s. Default at rest.
    #[serde(default)]
    pub velocity: [f32; 3],
    /// Start with the hydrostatic density profile below the block's top (a liquid at rest
    /// on the floor). Default true for boxes, false for spheres.
    #[serde(default)]
    pub hydrostatic: Option<bool>,
    /// A point `[x, y, z]`, m: fill only the block's lattice points reachable from it without
    /// crossing a solid (a flood fill), so that a box round a bowl or a vessel fills its inside
    /// and not its outside. At least a spacing outside every solid, inside the block. Default:
    /// every lattice point of the block outside the solids.
    #[serde(default)]
    pub fill_from: Option<[f32; 3]>,
}

/// Time stepping.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeParams {
    /// Courant factor of the acoustic limit `dt ≤ cfl·h/(c0 + v_max)`. Default 0.25: with
    /// the spiky kernel, leap-frog grows a lattice mode above about 0.3 (measured on
    /// `scenes/bench_block.toml`).
    #[serde(default = "default_cfl")]
    pub cfl: f32,
    /// Upper bound on the step, seconds. Default 1e-3.
    #[serde(default = "default_max_dt")]
    pub max_dt: f32,
    /// Simulated time at which the run ends, seconds. Default 1.
    #[serde(default = "default_end")]
    pub end: f64,
}

fn default_cfl() -> f32 {
    0.25
}
fn default_max_dt() -> f32 {
    1e-3
}
fn default_end() -> f64 {
    1.0
}

impl Default for TimeParams {
    fn default() -> Self {
        Self {
            cfl: default_cfl(),
            max_dt: default_max_dt(),
            end: default_end(),
        }
    }
}

/// Keeping the continuity density bounded.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityParams {
    /// Every this many steps, re-initialise density by a Shepard filter
    /// (`ρ_i = Σ m_j W_ij / Σ (m_j/ρ_j) W_ij`). 0 disables it. Default 30.
    #[serde(default = "default_shepard_every")]
    pub shepard_every: u32,
    /// δ of the δ-SPH density diffusion term (Molteni & Colagrossi 2009, with the hydrostatic
    /// correction of Fourtakas et al. 2019), in [0, 1]. 0 disables it. Default 0.1.
    #[serde(default = "default_diffusion")]
    pub diffusion: f32,
}

fn default_diffusion() -> f32 {
    0.1
}

fn default_shepard_every() -> u32 {
    30
}

impl Default for DensityParams {
    fn default() -> Self {
        Self {
            shepard_every: default_shepard_every(),
            diffusion: default_diffusion(),
        }
    }
}

/// The effects a scene asks for. Anything absent is not simulated and costs nothing.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectsSpec {
    /// Uniform body acceleration.
    #[serde(default)]
    pub gravity: Option<GravitySpec>,
    /// Viscosity model for the SPH particles.
    #[serde(default)]
    pub viscosity: Option<ViscositySpec>,
    /// Friction of the liquid on the walls.
    #[serde(default)]
    pub wall_friction: Option<WallFrictionSpec>,
    /// Surface tension (cohesion and curvature) between fluid particles.
    #[serde(default)]
    pub surface_tension: Option<SurfaceTensionSpec>,
}

/// Surface tension after Akinci, Akinci & Teschner (2013): cohesion and curvature forces
/// between fluid particles, `a_i = −γ Σ_j K_ij [m_j C(r) x̂_ij + (n_i − n_j)]`. Needs one surface
/// normal per particle (an extra neighbour pass).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTensionSpec {
    /// Akinci's coefficient `γ`, in the acceleration form above (the cohesion part scales as
    /// `γ·ρ0` m/s², the curvature part as `γ` m/s²; it is not the physical `σ` in N/m), in
    /// [0, 10]. Default 0.1.
    #[serde(default = "default_gamma")]
    pub gamma: f32,
}

fn default_gamma() -> f32 {
    0.1
}

/// Wall friction: Monaghan's artificial viscosity between a fluid particle and the wall
/// particles, which are at rest. It slows flow along a wall (a floor's drag on a surge front)
/// but is not a no-slip condition: liquid still slides and does not stick.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallFrictionSpec {
    /// Dimensionless `α`, in [0, 1]. Default 0.02.
    #[serde(default = "default_alpha")]
    pub alpha: f32,
    /// The walls it acts on: container faces (`"x_min"` … `"z_max"`, `"y_min"` the floor),
    /// `"solids"` (every solid) and solids by name. Default: all of them.
    #[serde(default)]
    pub walls: Option<Vec<RoughWall>>,
}

/// A wall that [`WallFrictionSpec`] may act on, as the scene spells it: a container face's
/// name, `"solids"`, or any other word, a solid's name (checked against the scene's solids).
#[derive(Clone, Debug, Deserialize, PartialEq, Eq)]
#[serde(from = "String")]
pub enum RoughWall {
    XMin,
    XMax,
    YMin,
    YMax,
    ZMin,
    ZMax,
    /// Every solid.
    Solids,
    /// The solid of this name.
    Solid(String),
}

impl From<String> for RoughWall {
    fn from(word: String) -> Self {
        if word == RoughWall::Solids.name() {
            return RoughWall::Solids;
        }
        (RoughWall::FACES.into_iter())
            .find(|face| face.name() == word)
            .unwrap_or(RoughWall::Solid(word))
    }
}

impl RoughWall {
    /// The container's six faces.
    pub const FACES: [RoughWall; 6] = [
        RoughWall::XMin,
        RoughWall::XMax,
        RoughWall::YMin,
        RoughWall::YMax,
        RoughWall::ZMin,
        RoughWall::ZMax,
    ];

    /// The name the scene file spells.
    pub fn name(&self) -> &str {
        match self {
            RoughWall::XMin => "x_min",
            RoughWall::XMax => "x_max",
            RoughWall::YMin => "y_min",
            RoughWall::YMax => "y_max",
            RoughWall::ZMin => "z_min",
            RoughWall::ZMax => "z_max",
            RoughWall::Solids => "solids",
            RoughWall::Solid(name) => name,
        }
    }
}

impl WallFrictionSpec {
    /// Whether the friction acts on the wall particle at `p` that belongs to `owner` (0 the
    /// container, `k + 1` the solid `k` of `solids`, the run's solid names in order): beyond a
    /// listed face of `container` (a corner's particle lies beyond two or three), or of a
    /// listed solid, or of any solid when `"solids"` is listed.
    pub fn acts_at(
        &self,
        p: glam::Vec3,
        owner: u16,
        container: &crate::geometry::Aabb,
        solids: &[&str],
    ) -> bool {
        let Some(walls) = &self.walls else {
            return true;
        };
        let solid = (owner as usize).checked_sub(1).map(|k| solids[k]);
        walls.iter().any(|w| match w {
            RoughWall::XMin => p.x <= container.min.x,
            RoughWall::XMax => p.x >= container.max.x,
            RoughWall::YMin => p.y <= container.min.y,
            RoughWall::YMax => p.y >= container.max.y,
            RoughWall::ZMin => p.z <= container.min.z,
            RoughWall::ZMax => p.z >= container.max.z,
            RoughWall::Solids => solid.is_some(),
            RoughWall::Solid(name) => solid == Some(name.as_str()),
        })
    }
}

/// Gravity.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Acceleration `[x, y, z]`, m/s². Default `[0, -9.81, 0]`.
    #[serde(default = "default_g")]
    pub acceleration: [f32; 3],
}

fn default_g() -> [f32; 3] {
    [0.0, -9.81, 0.0]
}

/// Viscosity model.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "model", rename_all = "snake_case")]
pub enum ViscositySpec {
    /// Monaghan's artificial viscosity (Monaghan 1992):
    /// `Π_ij = −α·c0·h·(v_ij·x_ij) / (ρ̄_ij (|x_ij|² + 0.01h²))` for approaching pairs.
    Artificial {
        /// Dimensionless `α`, in [0, 1]. Default 0.02.
        #[serde(default = "default_alpha")]
        alpha: f32,
    },
    /// XSPH velocity smoothing (Monaghan 1989) used as a viscosity: before each kick a
    /// particle's velocity takes `δv_i = ε Σ_j (m_j/ρ̄_ij)(v_j − v_i) W_ij`.
    Xsph {
        /// Dimensionless `ε`, in [0, 1]. Default 0.1.
        #[serde(default = "default_epsilon")]
        epsilon: f32,
    },
}

fn default_epsilon() -> f32 {
    0.1
}

fn default_alpha() -> f32 {
    0.02
}

/// A wave gauge: the free-surface height above a horizontal position.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaugeSpec {
    /// Column name suffix (`gauge_<name>`). Required, unique.
    pub name: String,
    /// Horizontal position `x`, metres.
    pub x: f32,
    /// Horizontal position `z`, metres.
    pub z: f32,
    /// What the gauge reads: `"wire"` (default) or `"continuous"` ([`crate::gauge`]).
    #[serde(default)]
    pub reading: GaugeReading,
}

impl GaugeSpec {
    /// A wire gauge named `name` at `(x, z)`.
    pub fn at(name: impl Into<String>, x: f32, z: f32) -> Self {
        Self {
            name: name.into(),
            x,
            z,
            reading: GaugeReading::default(),
        }
    }
}

/// A pressure probe: the pressure at a point, every step ([`crate::instruments::probe`]).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// Column name suffix (`probe_<name>`). Required, unique among probes.
    pub name: String,
    /// The point `[x, y, z]`, metres: in the liquid, or on a wall or a solid's face.
    pub at: [f32; 3],
    /// Averaging window, seconds: the probe reports its mean over the last `filter` seconds.
    /// Default: none (each step's reading).
    #[serde(default)]
    pub filter: Option<f64>,
}

/// What a gauge reads ([`crate::gauge`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaugeReading {
    /// The base plus the wetted length of the line above it (a wire probe).
    #[default]
    Wire,
    /// The top of the liquid continuous from the floor (or a solid it rests on).
    Continuous,
}

/// Recorded output.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputParams {
    /// Output frames per simulated second. Default 25.
    #[serde(default = "default_fps")]
    pub fps: f64,
}

fn default_fps() -> f64 {
    25.0
}

impl Default for OutputParams {
    fn default() -> Self {
        Self { fps: default_fps() }
    }
}
