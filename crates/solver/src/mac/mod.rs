//! The MAC staggered-grid solver (Harlow & Welch 1965; Griebel, Dornseifer & Neunhoeffer 1998,
//! "GDN98"): the deep bulk of the mixed model, usable alone for closed, completely filled domains.
//!
//! # Grid
//! Cubic cells of edge `h`, `nx × ny × nz` interior cells plus one ghost layer on every side.
//! Interior cell `(i, j, k)`, `1 ≤ i ≤ nx` (likewise `j`, `k`), spans
//! `origin + h·[(i−1, j−1, k−1), (i, j, k)]`. Every field is a flat `Vec<f64>` of
//! `(nx+2)(ny+2)(nz+2)` entries indexed by [`MacGrid::index`] `= i + sx·j + sx·sy·k`:
//! - `p(i,j,k)`: kinematic pressure `p/ρ` (m²/s²) at the cell centre;
//! - `u(i,j,k)`, `v(i,j,k)`, `w(i,j,k)` (m/s): normal velocity on the cell's right (+x), upper
//!   (+y) and back (+z) face.
//!
//! `y` is up: the top wall is `y_max` (the lid's face).
//!
//! # Cells and faces
//! Cells are [`CellKind::Fluid`], [`CellKind::Solid`] (the ghost layer always; obstacles from
//! [`MacGrid::mark_solid`]) or [`CellKind::Prescribed`]: velocity and pressure given from outside
//! before every step (Dirichlet values; in the mixed model the row above the shortened mesh, filled
//! from the SPH nodes, eq. 9). A face between two non-solid cells of which at least one is fluid is
//! an unknown of the momentum equation; a face with a solid side is a wall (normal velocity 0); a
//! face between two prescribed cells is given (the average of the two cells' prescribed
//! velocities); a face between two solid cells is a ghost, whose value the wall condition decides.
//!
//! # One step ([`MacGrid::step`])
//! 1. prescribed cells' values are written into the fields;
//! 2. `F = u + dt·(ν Δu − (u²)_x − (uv)_y − (uw)_z + g_x)` (likewise `G`, `H`), advection blended
//!    between central and donor-cell differences by `γ`, ghost values from the wall condition
//!    taken per stencil (so one-cell-thin obstacles are handled too);
//! 3. `Δp = (F_x + G_y + H_z)/dt` in the fluid cells: homogeneous Neumann at walls, Dirichlet at
//!    prescribed cells; red-black SOR, MIC(0)-PCG or multigrid-preconditioned CG
//!    ([`PoissonSolver`]), all to `‖r‖₂ ≤ tol·‖b‖₂`, warm-started from the previous pressure. A group
//!    of connected fluid cells touching no prescribed cell is singular (pressure defined up to a
//!    constant): its right-hand side is made compatible by removing its mean, and its pressure
//!    has zero mean;
//! 4. `u = F − dt·∂p/∂x` on the unknown faces;
//! 5. ghost values are refreshed (velocity mirrors, hydrostatic pressure extrapolation into the
//!    solid cells next to the fluid) so that [`MacGrid::velocity_at`] and
//!    [`MacGrid::pressure_at`] are right up to the walls.
//!
//! With the exact relation `div u = −(dt/h²)·r` cell by cell (`r` the residual of the scaled
//! Poisson system), the divergence left after the projection obeys
//! `max |div u| ≤ tol·(dt/h²)·‖b‖₂`, which is `tol·‖div F‖₂` (l2 over the fluid cells) in a
//! closed domain ([`MacStepStats::rhs_l2`]).
//!
//! Why one file of some 750 lines: the grid's fields and its cell and face bookkeeping, which
//! every part of the step reads, are defined here. Momentum, the projection, the linear system and
//! its solvers, impulses and interpolation have files of their own.

mod impulse;
pub(crate) mod interp;
mod momentum;
mod multigrid;
mod params;
mod poisson;
mod projection;
mod saved;
mod system;
mod topology;

pub use params::{MacParamError, MacParams, PoissonSolver, WallKind, WallOverrides};
pub use saved::GridState;

use crate::geometry::Aabb;
use glam::DVec3;
use poisson::Poisson;
use rayon::prelude::*;
use std::fmt;
use std::time::Instant;

/// What a cell of the grid is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CellKind {
    /// An unknown of the flow.
    Fluid,
    /// A wall or obstacle; the ghost layer around the grid is always solid.
    Solid,
    /// Velocity and pressure given from outside every step (Dirichlet).
    Prescribed,
}

/// Face types, one byte per face and per component.
pub(crate) const GHOST: u8 = 0;
pub(crate) const WALL: u8 = 1;
pub(crate) const FLUID: u8 = 2;
pub(crate) const GIVEN: u8 = 3;

/// Errors of the grid's constructors.
#[derive(Clone, Debug, PartialEq)]
pub enum MacError {
    /// A `[mac]` field out of range.
    Param(MacParamError),
    /// The domain, cell size or viscosity cannot make a grid.
    Grid(String),
}

impl fmt::Display for MacError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MacError::Param(e) => e.fmt(f),
            MacError::Grid(m) => write!(f, "MAC grid: {m}"),
        }
    }
}

impl std::error::Error for MacError {}

impl From<MacParamError> for MacError {
    fn from(e: MacParamError) -> Self {
        MacError::Param(e)
    }
}

/// What one [`MacGrid::step`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MacStepStats {
    /// Time step, s.
    pub dt: f64,
    /// Donor-cell weight used in this step.
    pub gamma: f64,
    /// Iterations of the pressure solver (SOR: full red-black sweeps; PCG: CG iterations).
    pub poisson_iterations: usize,
    /// Final relative residual `‖b − A p‖₂ / ‖b‖₂` (0 when `b = 0`).
    pub poisson_residual: f64,
    /// Whether the solver reached `tolerance` within `max_iterations`.
    pub poisson_converged: bool,
    /// `max |div u|` over the fluid cells after the projection, 1/s.
    pub max_divergence: f64,
    /// `‖div(F, G, H)‖₂` over the fluid cells before the projection (root of the sum of squares,
    /// not a mean), 1/s.
    pub divergence_before_l2: f64,
    /// The Poisson right-hand side's norm in divergence units, `(dt/h²)·‖b‖₂`, 1/s: equal to
    /// the compatible part of `divergence_before_l2` when no cell is prescribed (prescribed
    /// neighbours add their pressure to `b`). Since `div u = −(dt/h²)·r` cell by cell, the
    /// projection guarantees `max_divergence ≤ poisson_residual · rhs_l2 ≤ tolerance · rhs_l2`.
    pub rhs_l2: f64,
    /// Largest face velocity component after the step, m/s.
    pub max_velocity: f64,
    /// Wall-clock seconds in the momentum stage (prescribed values, γ, F, G, H).
    pub time_momentum: f64,
    /// Wall-clock seconds in the Poisson stage (right-hand side and solve).
    pub time_poisson: f64,
    /// Wall-clock seconds in the projection stage (velocity update, ghosts, divergence).
    pub time_projection: f64,
}

/// What a prescribed cell gives the grid ([`MacGrid::set_prescribed`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Prescription {
    /// Velocity at the cell's centre, m/s. A face between two prescribed cells takes the average
    /// of theirs.
    pub vel: DVec3,
    /// Kinematic pressure `p/ρ` at the centre, m²/s².
    pub p: f64,
    /// Under a velocity interface ([`MacGrid::set_velocity_interface`]): component `a` is the
    /// normal velocity on the cell's lower face along axis `a` (its −x, −y, −z faces), m/s, used
    /// where the cell beyond that face is fluid.
    pub lower: DVec3,
    /// The same on the cell's upper faces (+x, +y, +z).
    pub upper: DVec3,
}

impl Prescription {
    /// Centre values only: every face of the cell takes the centre velocity.
    pub fn uniform(vel: DVec3, p: f64) -> Self {
        Self {
            vel,
            p,
            lower: vel,
            upper: vel,
        }
    }
}

/// A prescribed cell and its given values.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct PrescribedCell {
    pub n: usize,
    pub value: Prescription,
}

/// Ghost face refreshed for interpolation: mirror of the listed unknown/given faces.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct GhostFace {
    pub n: u32,
    pub cnt: u8,
    /// (neighbour face, free slip, wall tangential velocity)
    pub nb: [(u32, bool, f64); 4],
}

/// Solid cell next to non-solid cells; its pressure is extrapolated from them.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct GhostCell {
    pub n: u32,
    pub cnt: u8,
    /// (neighbour cell, offset solid − neighbour in cells along axis: axis index, sign)
    pub nb: [(u32, u8, i8); 6],
}

/// The MAC staggered grid and its solver state. See the module documentation.
///
/// Typical use, pure MAC (`mode = "mac"`): `MacGrid::new(domain, &params, nu)`, optionally
/// [`MacGrid::mark_solid`] per obstacle, markers from [`MacGrid::seed_markers`]; then per step
/// `dt = min(grid.stable_dt(), …)`, `grid.step(dt, gravity)`, `grid.advect_markers(&mut x, dt)`.
/// Mixed model: [`MacGrid::set_prescribed_row`] once (or when the interface moves), and before
/// every step [`MacGrid::fill_prescribed`] from the SPH nodes (eq. 9); sample
/// [`MacGrid::velocity_at`] before and after the step for eq. 10.
pub struct MacGrid {
    pub(crate) n: [usize; 3],
    pub(crate) s: [usize; 3],
    pub(crate) h: f64,
    pub(crate) origin: DVec3,
    pub(crate) nu: f64,
    pub(crate) params: MacParams,
    pub(crate) kind: Vec<CellKind>,
    pub(crate) obstacle: Vec<bool>,
    pub(crate) face: [Vec<u8>; 3],
    pub(crate) vel: [Vec<f64>; 3],
    pub(crate) fvel: [Vec<f64>; 3],
    pub(crate) p: Vec<f64>,
    pub(crate) prescribed: Vec<PrescribedCell>,
    /// Per cell: its entry in `prescribed`, or `u32::MAX` (rebuilt with the topology).
    pub(crate) prescribed_slot: Vec<u32>,
    pub(crate) ghost_faces: [Vec<GhostFace>; 3],
    pub(crate) ghost_cells: Vec<GhostCell>,
    pub(crate) poisson: Poisson,
    pub(crate) topology_dirty: bool,
    /// Prescribed cells impose their velocity (given faces, Neumann pressure) instead of their
    /// pressure; see [`MacGrid::set_velocity_interface`].
    pub(crate) velocity_interface: bool,
    pub(crate) body_accel: DVec3,
    /// Per connected fluid region: a sum and a count (the velocity interface's scratch).
    pub(crate) region_acc: Vec<[f64; 2]>,
    time: f64,
    steps: u64,
}

impl fmt::Debug for MacGrid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let count = |k: CellKind| self.kind.iter().filter(|&&c| c == k).count();
        f.debug_struct("MacGrid")
            .field("dims", &self.n)
            .field("cell_size", &self.h)
            .field("origin", &self.origin)
            .field("nu", &self.nu)
            .field("fluid_cells", &count(CellKind::Fluid))
            .field("prescribed_cells", &count(CellKind::Prescribed))
            .field("time", &self.time)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

impl MacGrid {
    /// A grid filling `domain` with cubic cells of `params.cell_size` (default: the domain's
    /// shortest side / 32), all fluid inside solid walls, at rest, `p = 0`. `nu` is the kinematic
    /// viscosity, m²/s.
    ///
    /// The cell counts are `round(size / h)` (at least 1) per axis, so the grid spans
    /// `domain.min + h·(nx, ny, nz)`, which differs from `domain.max` by at most `h/2` when the
    /// domain is not a whole number of cells ([`MacGrid::bounds`] gives the exact box).
    pub fn new(domain: Aabb, params: &MacParams, nu: f64) -> Result<Self, MacError> {
        params.validate()?;
        let size = domain.size().as_dvec3();
        if !size.is_finite() || size.min_element() <= 0.0 {
            return Err(MacError::Grid(format!(
                "the domain must have a positive size, got {size}"
            )));
        }
        let h = params.cell_size.unwrap_or(size.min_element() / 32.0);
        let count = |l: f64| ((l / h).round() as usize).max(1);
        let dims = [count(size.x), count(size.y), count(size.z)];
        Self::with_dims(domain.min.as_dvec3(), h, dims, params, nu)
    }

    /// A grid of `dims` interior cells of edge `h` (m) whose lower corner is `origin`;
    /// `params.cell_size` is ignored. Memory: about 130 bytes per cell with the multigrid solver
    /// (128³: ~280 MB).
    pub fn with_dims(
        origin: DVec3,
        h: f64,
        dims: [usize; 3],
        params: &MacParams,
        nu: f64,
    ) -> Result<Self, MacError> {
        params.validate()?;
        if !(h.is_finite() && h > 0.0) {
            return Err(MacError::Grid(format!(
                "the cell size must be positive, got {h}"
            )));
        }
        if !(nu.is_finite() && nu >= 0.0) {
            return Err(MacError::Grid(format!(
                "the kinematic viscosity must be finite and ≥ 0, got {nu}"
            )));
        }
        if dims.contains(&0) {
            return Err(MacError::Grid(format!(
                "every axis needs at least one cell, got {dims:?}"
            )));
        }
        let cells: u128 = dims.iter().map(|&d| d as u128 + 2).product();
        if cells > (1u128 << 27) {
            return Err(MacError::Grid(format!(
                "{}×{}×{} cells is too many (at most 2^27 with ghosts, ~130 bytes each); \
                 enlarge cell_size",
                dims[0], dims[1], dims[2]
            )));
        }
        let sx = dims[0] + 2;
        let sy = dims[1] + 2;
        let sz = dims[2] + 2;
        let len = sx * sy * sz;
        let s = [1, sx, sx * sy];
        let mut kind = vec![CellKind::Solid; len];
        for k in 1..=dims[2] {
            for j in 1..=dims[1] {
                for i in 1..=dims[0] {
                    kind[i + s[1] * j + s[2] * k] = CellKind::Fluid;
                }
            }
        }
        let zeros = || vec![0.0; len];
        let mut grid = Self {
            n: dims,
            s,
            h,
            origin,
            nu,
            params: params.clone(),
            kind,
            obstacle: vec![false; len],
            face: [vec![GHOST; len], vec![GHOST; len], vec![GHOST; len]],
            vel: [zeros(), zeros(), zeros()],
            fvel: [zeros(), zeros(), zeros()],
            p: zeros(),
            prescribed: Vec::new(),
            prescribed_slot: Vec::new(),
            ghost_faces: [Vec::new(), Vec::new(), Vec::new()],
            ghost_cells: Vec::new(),
            poisson: Poisson::new(dims, s, len),
            topology_dirty: true,
            velocity_interface: false,
            body_accel: DVec3::ZERO,
            region_acc: Vec::new(),
            time: 0.0,
            steps: 0,
        };
        grid.ensure_topology();
        Ok(grid)
    }

    // ---------------------------------------------------------------- geometry and access

    /// Interior cell counts `[nx, ny, nz]`.
    pub fn dims(&self) -> [usize; 3] {
        self.n
    }
    /// Cell edge, m.
    pub fn cell_size(&self) -> f64 {
        self.h
    }
    /// `1 / cell_size`, 1/m: interpolation takes index-space coordinates by a multiply.
    #[inline]
    pub(crate) fn inv_h(&self) -> f64 {
        1.0 / self.h
    }
    /// Lower corner of the interior, m.
    pub fn origin(&self) -> DVec3 {
        self.origin
    }
    /// The box the interior cells cover, m.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let n = DVec3::new(self.n[0] as f64, self.n[1] as f64, self.n[2] as f64);
        (self.origin, self.origin + self.h * n)
    }
    /// Kinematic viscosity, m²/s.
    pub fn viscosity(&self) -> f64 {
        self.nu
    }
    /// The parameters the grid was built with.
    pub fn params(&self) -> &MacParams {
        &self.params
    }
    /// Changes the pressure solver, its tolerance, ω or iteration cap between steps.
    pub fn set_solver(
        &mut self,
        solver: PoissonSolver,
        tolerance: f64,
        omega: f64,
        max_iterations: usize,
    ) -> Result<(), MacParamError> {
        let mut p = self.params.clone();
        p.poisson = solver;
        p.tolerance = tolerance;
        p.sor_omega = omega;
        p.max_iterations = max_iterations;
        p.validate()?;
        self.params = p;
        Ok(())
    }
    /// Simulated time, s, and number of steps taken.
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Flat index of cell (or face) `(i, j, k)`, ghost layer included (`0 ≤ i ≤ nx + 1`).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        debug_assert!(i <= self.n[0] + 1 && j <= self.n[1] + 1 && k <= self.n[2] + 1);
        i + self.s[1] * j + self.s[2] * k
    }
    /// Centre of cell `(i, j, k)`, m.
    pub fn cell_center(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + self.h * (DVec3::new(i as f64, j as f64, k as f64) - DVec3::splat(0.5))
    }
    /// Centre of the `axis` face (0 u, 1 v, 2 w) of cell `(i, j, k)`, m.
    pub fn face_center(&self, axis: usize, i: usize, j: usize, k: usize) -> DVec3 {
        let mut c = self.cell_center(i, j, k);
        c[axis] += 0.5 * self.h;
        c
    }
    /// Interior cell containing `x`, or `None` outside the interior.
    pub fn cell_of(&self, x: DVec3) -> Option<[usize; 3]> {
        let r = (x - self.origin) / self.h;
        let mut c = [0usize; 3];
        for a in 0..3 {
            if r[a].is_nan() || r[a] < 0.0 {
                return None;
            }
            let i = r[a] as usize + 1; // r ≥ 0: the cast is the floor
            if i > self.n[a] {
                return None;
            }
            c[a] = i;
        }
        Some(c)
    }
    /// Kind of cell `(i, j, k)` (ghost layer included: always solid).
    pub fn cell_kind(&self, i: usize, j: usize, k: usize) -> CellKind {
        self.kind[self.index(i, j, k)]
    }
    /// Velocity component `axis` (0 u, 1 v, 2 w) on all faces, flat ([`MacGrid::index`]).
    pub fn velocity(&self, axis: usize) -> &[f64] {
        &self.vel[axis]
    }
    /// Mutable face velocities, e.g. for initial conditions. Wall faces must stay 0 and are reset
    /// at the next topology change; ghost faces are overwritten by every step.
    pub fn velocity_mut(&mut self, axis: usize) -> &mut [f64] {
        &mut self.vel[axis]
    }
    /// Kinematic pressure `p/ρ` at cell centres, m²/s², flat.
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }
    /// Mutable pressure, e.g. to reset the solvers' initial guess (the previous step's pressure).
    pub fn pressure_mut(&mut self) -> &mut [f64] {
        &mut self.p
    }
    /// Pressure at cell `(i, j, k)`.
    pub fn pressure_cell(&self, i: usize, j: usize, k: usize) -> f64 {
        self.p[self.index(i, j, k)]
    }

    /// Sets every unknown face's velocity from `f(face centre)`; wall faces stay 0, ghosts are
    /// refreshed. Use for initial conditions (the first step projects the field).
    pub fn set_velocity_field(&mut self, f: impl Fn(DVec3) -> DVec3) {
        self.ensure_topology();
        for a in 0..3 {
            for k in 1..=self.n[2] {
                for j in 1..=self.n[1] {
                    for i in 1..=self.n[0] {
                        let n = self.index(i, j, k);
                        if self.face[a][n] == FLUID {
                            self.vel[a][n] = f(self.face_center(a, i, j, k))[a];
                        }
                    }
                }
            }
        }
        self.fill_ghosts();
    }

    // ---------------------------------------------------------------- cell flags

    /// Marks every interior cell whose centre lies in `b` as a solid obstacle; returns how many
    /// cells changed. Obstacle faces use `params.wall`.
    pub fn mark_solid(&mut self, b: &Aabb) -> usize {
        let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
        self.mark_solid_where(|c| c.cmpge(lo).all() && c.cmple(hi).all())
    }

    /// Marks every interior cell whose centre `inside` holds as a solid obstacle; returns how
    /// many cells changed.
    pub fn mark_solid_where(&mut self, inside: impl Fn(glam::DVec3) -> bool) -> usize {
        let mut changed = 0;
        for k in 1..=self.n[2] {
            for j in 1..=self.n[1] {
                for i in 1..=self.n[0] {
                    let c = self.cell_center(i, j, k);
                    if inside(c) {
                        let n = self.index(i, j, k);
                        self.obstacle[n] = true;
                        if self.kind[n] != CellKind::Solid {
                            self.kind[n] = CellKind::Solid;
                            changed += 1;
                        }
                    }
                }
            }
        }
        if changed > 0 {
            self.topology_dirty = true;
        }
        changed
    }

    /// Sets the kind of interior cell `(i, j, k)`. Panics on a ghost-layer cell.
    pub fn set_cell_kind(&mut self, i: usize, j: usize, k: usize, kind: CellKind) {
        assert!(
            (1..=self.n[0]).contains(&i)
                && (1..=self.n[1]).contains(&j)
                && (1..=self.n[2]).contains(&k),
            "cell ({i}, {j}, {k}) is not an interior cell"
        );
        let n = self.index(i, j, k);
        self.obstacle[n] = kind == CellKind::Solid;
        if self.kind[n] != kind {
            self.kind[n] = kind;
            self.topology_dirty = true;
        }
    }

    /// Makes row `j` (`1 ≤ j ≤ ny`) the top of a shortened mesh (the mixed model's interface,
    /// eq. 9): rows below are fluid (obstacles stay solid); row `j` is prescribed and holds the
    /// Dirichlet pressure and the given horizontal velocities; row `j + 1`, when inside the grid,
    /// is prescribed too, only so that the vertical velocity on row `j`'s upper faces is given
    /// (the average of the two rows' velocities) rather than a wall's 0; rows above are solid
    /// (outside the mesh). Call it again with another `j` to move the interface. Prescribed
    /// values start at rest with `p = 0`; set them with [`MacGrid::set_prescribed_cell`] or
    /// [`MacGrid::fill_prescribed`] before every step.
    pub fn set_prescribed_row(&mut self, j: usize) {
        assert!(
            (1..=self.n[1]).contains(&j),
            "row {j} is not an interior row"
        );
        for k in 1..=self.n[2] {
            for i in 1..=self.n[0] {
                self.stack_column(i, k, j, j + 1);
            }
        }
    }

    /// Column `(i, k)`: fluid under row `j`, prescribed from `j` to `top`, solid above `top`;
    /// obstacles stay solid.
    fn stack_column(&mut self, i: usize, k: usize, j: usize, top: usize) {
        for jj in 1..=self.n[1] {
            let n = self.index(i, jj, k);
            let want = if self.obstacle[n] || jj > top {
                CellKind::Solid
            } else if jj >= j {
                CellKind::Prescribed
            } else {
                CellKind::Fluid
            };
            if self.kind[n] != want {
                self.kind[n] = want;
                self.topology_dirty = true;
            }
        }
    }

    /// Makes cell `(i, j, k)` the lowest prescribed cell of column `(i, k)` (1-based): the
    /// column's cells below are fluid, those from `j` to the top of the mesh prescribed
    /// (obstacles stay solid). The mixed model's band moves a column's top with this when it
    /// follows the surface. New prescribed cells keep the values of their list entry if they
    /// had one, else rest and `p = 0`: set them before the next step.
    pub fn set_column_top(&mut self, i: usize, k: usize, j: usize) {
        assert!(
            (1..=self.n[0]).contains(&i)
                && (1..=self.n[1]).contains(&j)
                && (1..=self.n[2]).contains(&k),
            "cell ({i}, {j}, {k}) is not an interior cell"
        );
        self.stack_column(i, k, j, self.n[1]);
    }

    /// What the prescribed cells impose on the fluid cells beside them.
    ///
    /// `false` (the default): their pressure, as a Dirichlet value of the pressure equation; the
    /// normal velocity on a face between a fluid and a prescribed cell is an unknown.
    ///
    /// `true`: their velocity. A face between a fluid and a prescribed cell is given, with the
    /// prescribed cell's normal velocity on that face ([`Prescription::lower`] and
    /// [`Prescription::upper`]), less the mean normal velocity over all such faces
    /// (so the net flux into the fluid is zero and the fluid stays divergence-free); the pressure
    /// equation is homogeneous Neumann there, as at a wall, so the fluid's pressure is defined up
    /// to a constant; that constant is set from the prescribed pressures: after the solve, the
    /// fluid's pressure is shifted so that, averaged over those faces, the fluid cell's pressure
    /// extrapolated hydrostatically (with the step's body acceleration) to the prescribed cell's
    /// centre equals the prescribed pressure. Both are done per connected fluid region, each over
    /// its own interface faces. The mixed model uses it: the SPH band above gives the grid the velocity
    /// of the interface and the level of its pressure.
    pub fn set_velocity_interface(&mut self, on: bool) {
        if self.velocity_interface != on {
            self.velocity_interface = on;
            self.topology_dirty = true;
        }
    }

    /// Whether the prescribed cells impose their velocity ([`MacGrid::set_velocity_interface`]).
    pub fn velocity_interface(&self) -> bool {
        self.velocity_interface
    }

    /// The prescribed cells `(i, j, k)`, in index order.
    pub fn prescribed_cells(&mut self) -> Vec<[usize; 3]> {
        self.ensure_topology();
        self.prescribed.iter().map(|c| self.coords(c.n)).collect()
    }

    /// Gives prescribed cell `(i, j, k)` its values for the coming steps: the centre velocity
    /// and kinematic pressure, and under a velocity interface the normal velocity on each of its
    /// faces that borders a fluid cell. Panics if the cell is not prescribed.
    pub fn set_prescribed(&mut self, i: usize, j: usize, k: usize, value: Prescription) {
        self.ensure_topology();
        let n = self.index(i, j, k);
        let at = match self.prescribed_slot[n] {
            u32::MAX => panic!("cell ({i}, {j}, {k}) is not prescribed"),
            at => at as usize,
        };
        self.prescribed[at].value = value;
    }

    /// Gives prescribed cell `(i, j, k)` its centre velocity (m/s) and kinematic pressure
    /// (m²/s²), every face taking the centre velocity ([`Prescription::uniform`]). The faces
    /// between two prescribed cells take the average of the two cells' velocities (the paper's
    /// "averaged onto the staggered positions"). Panics if the cell is not prescribed.
    pub fn set_prescribed_cell(&mut self, i: usize, j: usize, k: usize, vel: DVec3, p: f64) {
        self.set_prescribed(i, j, k, Prescription::uniform(vel, p));
    }

    /// Sets every prescribed cell from `f(cell centre) = (velocity, kinematic pressure)`.
    pub fn fill_prescribed(&mut self, f: impl Fn(DVec3) -> (DVec3, f64)) {
        self.ensure_topology();
        for at in 0..self.prescribed.len() {
            let [i, j, k] = self.coords(self.prescribed[at].n);
            let (v, p) = f(self.cell_center(i, j, k));
            self.prescribed[at].value = Prescription::uniform(v, p);
        }
    }

    pub(crate) fn coords(&self, n: usize) -> [usize; 3] {
        [
            n % self.s[1],
            (n / self.s[1]) % (self.n[1] + 2),
            n / self.s[2],
        ]
    }

    // ---------------------------------------------------------------- time step

    /// Largest stable time step (GDN98 §3.3): `cfl · min(h/|u|max, h/|v|max, h/|w|max, h²/(6ν))`,
    /// the lid's speed counted among the velocities. `f64::INFINITY` when the fluid is at rest
    /// and ν = 0: the caller then bounds the step (output interval, body-force limit, SPH).
    pub fn stable_dt(&self) -> f64 {
        let umax = self.velocity_scale();
        let mut dt = f64::INFINITY;
        for a in 0..3 {
            if umax[a] > 0.0 {
                dt = dt.min(self.h / umax[a]);
            }
        }
        if self.nu > 0.0 {
            dt = dt.min(self.h * self.h / (6.0 * self.nu));
        }
        self.params.cfl * dt
    }

    /// Per-component maximum speeds for the CFL condition: faces and lid, m/s.
    fn velocity_scale(&self) -> DVec3 {
        let lid = DVec3::from_array(self.params.lid_velocity).abs();
        self.max_velocity_components().max(lid)
    }

    /// `max |u|`, `max |v|`, `max |w|` over the unknown and given faces, m/s.
    pub fn max_velocity_components(&self) -> DVec3 {
        let mut m = DVec3::ZERO;
        for a in 0..3 {
            let (vel, face) = (&self.vel[a], &self.face[a]);
            m[a] = vel
                .par_iter()
                .zip(face.par_iter())
                .map(|(&u, &f)| if f >= FLUID { u.abs() } else { 0.0 })
                .reduce(|| 0.0, f64::max);
        }
        m
    }

    /// Advances the flow by `dt` (s) under the body acceleration `body_accel` (m/s², e.g.
    /// gravity). Uses the prescribed values set before the call.
    pub fn step(&mut self, dt: f64, body_accel: DVec3) -> MacStepStats {
        assert!(
            dt.is_finite() && dt > 0.0,
            "time step must be positive, got {dt}"
        );
        self.ensure_topology();
        self.body_accel = body_accel;
        let t0 = Instant::now();
        self.apply_prescribed();
        let gamma = match self.params.gamma {
            Some(g) => g,
            None => {
                let umax = self.velocity_scale().max_element();
                (umax * dt / self.h).min(1.0)
            }
        };
        self.compute_fgh(dt, gamma, body_accel);
        let t1 = Instant::now();
        let div_l2 = self.build_rhs(dt);
        let report = self.solve_pressure();
        let t2 = Instant::now();
        self.project(dt);
        self.fill_ghosts();
        let max_div = self.max_divergence();
        let t3 = Instant::now();
        self.time += dt;
        self.steps += 1;
        MacStepStats {
            dt,
            gamma,
            poisson_iterations: report.iterations,
            poisson_residual: report.residual,
            poisson_converged: report.converged,
            max_divergence: max_div,
            divergence_before_l2: div_l2,
            rhs_l2: report.rhs_norm * dt / (self.h * self.h),
            max_velocity: self.max_velocity_components().max_element(),
            time_momentum: (t1 - t0).as_secs_f64(),
            time_poisson: (t2 - t1).as_secs_f64(),
            time_projection: (t3 - t2).as_secs_f64(),
        }
    }

    /// Writes the prescribed cells' pressure and their given faces' velocities into the fields.
    fn apply_prescribed(&mut self) {
        for c in &self.prescribed {
            self.p[c.n] = c.value.p;
        }
        for a in 0..3 {
            let sa = self.s[a];
            for c in &self.prescribed {
                // The face on the +a side of c is given when the cell beyond is prescribed too.
                if self.face[a][c.n] == GIVEN {
                    let other = self
                        .prescribed
                        .binary_search_by_key(&(c.n + sa), |q| q.n)
                        .map(|at| self.prescribed[at].value.vel[a])
                        .unwrap_or(c.value.vel[a]);
                    self.vel[a][c.n] = 0.5 * (c.value.vel[a] + other);
                }
            }
        }
        if self.velocity_interface {
            self.apply_interface_velocities();
        }
    }
}
