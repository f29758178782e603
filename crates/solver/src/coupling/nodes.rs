//! Grid ← particles (eq. 9): the fixed nodes of the shortened mesh's prescribed cells take
//! `u, v, w, p` by SPH interpolation; the grid averages the velocities onto its staggered faces
//! and sets the level of its pressure from theirs (see the module [`super`] on why not a
//! Dirichlet value). SPH carries `p`, the grid `p/ρ0`.
//!
//! The faces between the grid's fluid and a node's cell are the grid's interface condition:
//! there the grid takes the normal velocity SPH interpolates at the face's own centre, half a
//! cell from the node (the staggered position itself, not the node's value). Under an impact the
//! vertical velocity changes by about 40 % over that half cell; taken at the node, it was imposed
//! too fast on the faces below, and the drop's crater went about 10 mm deeper than pure SPH's
//! (`crates/solver/tests/mixed_interface.rs` pins where the interface velocity is taken).
//!
//! The nodes are the centres of a column's prescribed cells from its node row up to the layout's
//! row `j` (one row when the band is flat at `l`; lower when it follows the surface; every row of
//! a released column, [`super::band`]). They never move: every cell of rows `1..=j` is made one at
//! construction; a node is interpolated while its cell is prescribed and it can reach the grid's
//! fluid (a fluid cell among its 26 neighbours, which the grid's stencils read through it) or is
//! one of the two rows the band's rules read, and its neighbour cells in the SPH grid (those that
//! meet its and its interface faces' supports) are found when the band changes which of its faces
//! border fluid, not every step. They take no part in the SPH sums.
//! Row `j + 1` (there only so that the grid has given faces above row `j`) copies the velocity
//! of the node below and its pressure less `g·h`: under a velocity interface none of its values
//! reaches the fluid cells.

use glam::{DVec3, IVec3, Vec3, Vec3A};
use rayon::prelude::*;

use super::band::Band;
use crate::kernel::Kernel;
use crate::mac::{CellKind, MacGrid, Prescription};
use crate::sph::boundary::Boundary;
use crate::sph::grid::{CellLayout, NeighbourGrid};
use crate::sph::Gathered;

/// One node: a cell of the grid that is prescribed while its column's node row is at or under it.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Node {
    /// The cell `(i, j, k)` (1-based, as the grid counts).
    pub cell: [usize; 3],
    /// Its centre, metres.
    pub x: Vec3,
    /// An obstacle's cell: never prescribed, never interpolated.
    solid: bool,
}

/// The nodes and their last values.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Nodes {
    /// Per column (`i + nx·k`, 0-based), rows `1 ..= j` bottom up.
    pub nodes: Vec<Node>,
    /// Rows per column (`j`).
    per_column: usize,
    /// The layout's row `j`.
    row: usize,
    /// Columns along x.
    nx: usize,
    /// Per node: its cell is prescribed now (the column's node row is at or under it).
    pub active: Vec<bool>,
    /// Per node: active and interpolated each step (it can reach the grid's fluid, or its row
    /// is one the band's rules read); the other active nodes keep their values.
    interpolated: Vec<bool>,
    /// Per active node: its faces that border a fluid cell (the interface), bit `2a` for the
    /// lower face along axis `a`, bit `2a + 1` for the upper one.
    pub exposed: Vec<u8>,
    /// Per column: row `j + 1`'s cell, when it is prescribed (not an obstacle).
    above: Vec<Option<[usize; 3]>>,
    /// Per node: interpolated velocity (m/s) and kinematic pressure `p/ρ0` (m²/s²) at the
    /// centre, and the normal velocities at its exposed faces' centres.
    pub values: Vec<Prescription>,
    /// Per active node: the first and last SPH cells that meet its support or one of its
    /// exposed faces'.
    cells: Vec<[IVec3; 2]>,
    /// The SPH neighbour grid's cells (fixed for the run).
    layout: CellLayout,
    /// The kernel support `2h`, metres.
    support: f32,
    /// The MAC cell edge, metres.
    cell: f32,
    /// Per node: the liquid fraction `φ_q = Σ V_j W_qj` over the SPH-treated particles plus the
    /// walls' share (1 in the bulk, also next to a wall; below 1 where the surface comes near).
    pub fraction: Vec<f32>,
    /// Per node: the walls' share `Σ_b (ψ_b/ρ0) W_qb` of the fraction (the walls do not move).
    wall_fraction: Vec<f32>,
    /// Per node: steps since its cell became prescribed, up to [`EASE_STEPS`].
    age: Vec<u8>,
    /// Whether `values` hold a first interpolation.
    started: bool,
}

/// Steps over which a node whose cell has just become prescribed moves from the grid's state to
/// the SPH values: its blend weight is `φ·min(1, (age + 1)/EASE_STEPS)`. Taken at once, the
/// difference between the two, over one step, is an impulse the projection turns into pressure
/// (`p ~ ρ·Δv·L/dt`): on the coarse cubes a column released in the pool raised the grid's
/// pressure at the floor from 3 to 12 kPa in one step, and the MIXB particles that took it
/// started an acoustic shock through the SPH band.
pub const EASE_STEPS: u8 = 20;

impl Nodes {
    /// Every cell of `grid` that `band` can make a node, with the walls' share of its liquid
    /// fraction; those of the band's present node rows active, located in the SPH cell layout.
    pub fn new(
        grid: &mut MacGrid,
        band: &Band,
        layout: &CellLayout,
        boundary: &Boundary,
        kernel: &Kernel,
        rho0: f32,
    ) -> Self {
        let lay = band.layout();
        let (nx, nz) = band.columns();
        let per_column = lay.row;
        let lowest = 1;
        let mut nodes = Vec::with_capacity(nx * nz * per_column);
        let mut above = Vec::with_capacity(nx * nz);
        for k in 1..=nz {
            for i in 1..=nx {
                for j in lowest..=lay.row {
                    let x = grid.cell_center(i, j, k).as_vec3();
                    nodes.push(Node {
                        cell: [i, j, k],
                        x,
                        solid: grid.cell_kind(i, j, k) == CellKind::Solid,
                    });
                }
                let up = lay.row + 1;
                above
                    .push((grid.cell_kind(i, up, k) == CellKind::Prescribed).then_some([i, up, k]));
            }
        }
        let wall_fraction = nodes
            .iter()
            .map(|nd| {
                let mut f = 0.0f32;
                boundary
                    .grid
                    .runs_around(boundary.grid.layout.coords(nd.x), |run| {
                        for b in &boundary.packed[run] {
                            let r2 = (nd.x - b.truncate()).length_squared();
                            if r2 < kernel.support2 {
                                f += b.w / rho0 * kernel.w(r2.sqrt());
                            }
                        }
                    });
                f
            })
            .collect();
        let n = nodes.len();
        let mut me = Self {
            nodes,
            per_column,
            row: lay.row,
            nx,
            active: vec![false; n],
            interpolated: vec![false; n],
            exposed: vec![0; n],
            above,
            values: vec![Prescription::uniform(DVec3::ZERO, 0.0); n],
            cells: vec![[IVec3::ZERO; 2]; n],
            layout: *layout,
            support: kernel.support,
            cell: grid.cell_size() as f32,
            fraction: vec![1.0; n],
            wall_fraction,
            age: vec![EASE_STEPS; n],
            started: false,
        };
        me.set_active(band, grid);
        me
    }

    /// The node of column `(i, k)` (0-based) at grid row `j`.
    #[inline]
    fn index(&self, i: usize, k: usize, j: usize) -> usize {
        (i + self.nx * k) * self.per_column + (j + self.per_column - 1 - self.row)
    }

    /// The liquid fraction of the last update at column `(i, k)` (0-based), grid row `j`; 1 for
    /// an obstacle's cell (never a reason to move the band).
    pub fn fraction_at(&self, i: usize, k: usize, j: usize) -> f32 {
        let q = self.index(i, k, j);
        if self.nodes[q].solid {
            1.0
        } else {
            self.fraction[q]
        }
    }

    /// Whether the nodes have been interpolated once.
    pub fn started(&self) -> bool {
        self.started
    }

    /// Which nodes are prescribed under the band's present rows, and which of their faces
    /// border the grid's fluid (the grid's cells already flagged for those rows).
    fn set_active(&mut self, band: &Band, grid: &MacGrid) {
        let (nx, _) = band.columns();
        for (q, nd) in self.nodes.iter().enumerate() {
            let (i, k) = (nd.cell[0] - 1, nd.cell[2] - 1);
            debug_assert_eq!(i + nx * k, q / self.per_column);
            let was = (self.active[q], self.exposed[q]);
            let node_row = band.node_row(i, k);
            self.active[q] = !nd.solid && nd.cell[1] >= node_row;
            self.exposed[q] = 0;
            self.interpolated[q] = self.active[q]
                && ((!band.is_released(i, k) && nd.cell[1] <= node_row + 1)
                    || fluid_around(grid, nd.cell));
            if self.interpolated[q] {
                for a in 0..3 {
                    let mut c = nd.cell;
                    c[a] -= 1;
                    if grid.cell_kind(c[0], c[1], c[2]) == CellKind::Fluid {
                        self.exposed[q] |= 1 << (2 * a);
                    }
                    c[a] += 2;
                    if grid.cell_kind(c[0], c[1], c[2]) == CellKind::Fluid {
                        self.exposed[q] |= 1 << (2 * a + 1);
                    }
                }
                let (mut lo, mut hi) = (nd.x, nd.x);
                for bit in 0..6 {
                    if self.exposed[q] & (1 << bit) != 0 {
                        let f = self.face_point(nd.x, bit);
                        (lo, hi) = (lo.min(f), hi.max(f));
                    }
                }
                let reach = Vec3::splat(self.support);
                self.cells[q] = [
                    self.layout.coords(lo - reach),
                    self.layout.coords(hi + reach),
                ];
                // A face a neighbour column's rise has just exposed starts from the node's
                // centre velocity (a node that has just become active starts from the grid's).
                if was.0 {
                    let fresh = self.exposed[q] & !was.1;
                    let v = &mut self.values[q];
                    for a in 0..3 {
                        if fresh & (1 << (2 * a)) != 0 {
                            v.lower[a] = v.vel[a];
                        }
                        if fresh & (1 << (2 * a + 1)) != 0 {
                            v.upper[a] = v.vel[a];
                        }
                    }
                }
            }
        }
    }

    /// The centre of face `bit` (as in [`Nodes::exposed`]) of a node centred at `x`.
    #[inline]
    fn face_point(&self, x: Vec3, bit: usize) -> Vec3 {
        let mut f = x;
        let half = 0.5 * self.cell;
        f[bit / 2] += if bit.is_multiple_of(2) { -half } else { half };
        f
    }

    /// After [`Band::update`] moved some columns: the nodes whose cells become prescribed start
    /// from the grid's state there (velocity and kinematic pressure at the centre), so the
    /// interface condition does not jump; then the grid's columns are re-flagged.
    pub fn follow(&mut self, band: &Band, grid: &mut MacGrid) {
        if band.changed.is_empty() {
            return;
        }
        let (nx, _) = band.columns();
        for &c in &band.changed {
            let (i, k) = (c % nx, c / nx);
            let from = band.node_row(i, k);
            for j in from..=self.row {
                let q = self.index(i, k, j);
                if !self.active[q] && !self.nodes[q].solid {
                    let x = self.nodes[q].x;
                    let mut value = Prescription::uniform(
                        grid.velocity_at(x.as_dvec3()),
                        grid.pressure_at(x.as_dvec3()),
                    );
                    for a in 0..3 {
                        value.lower[a] = grid.velocity_at(self.face_point(x, 2 * a).as_dvec3())[a];
                        value.upper[a] =
                            grid.velocity_at(self.face_point(x, 2 * a + 1).as_dvec3())[a];
                    }
                    self.values[q] = value;
                    self.age[q] = 0;
                }
            }
            grid.set_column_top(i + 1, k + 1, from);
        }
        self.set_active(band, grid);
    }

    /// Eq. 9, Shepard-normalised: `A_q = Σ V_j A_j W_qj / Σ V_j W_qj` over the SPH-treated
    /// particles within `2h` (`V_j = m_j/ρ_j`), for `A ∈ {u, v, w, p/ρ0}` at the node, and for the
    /// normal velocity at the centre of each exposed face; then the values go to the grid's
    /// prescribed cells.
    ///
    /// Where a wave or a crater brings the surface near a node, few particles are left in its
    /// support and their average is no longer the liquid's state there (on the coarse drop, one
    /// splash particle's 2 m/s became the interface velocity and pumped energy into the bulk).
    /// So a node's new values are `φ·A_q + (1 − φ)·A_q^old` with `φ` its liquid fraction (clamped
    /// to 1): a covered node takes the SPH values, an exposed one keeps its last values until
    /// liquid returns.
    pub fn update(
        &mut self,
        kernel: &Kernel,
        sph_grid: &NeighbourGrid,
        p: Gathered,
        rho0: f32,
        grid: &mut MacGrid,
        body_accel: DVec3,
    ) {
        let k = *kernel;
        let inv_rho0 = 1.0 / rho0;
        let started = self.started;
        let mut values = std::mem::take(&mut self.values);
        let mut fraction = std::mem::take(&mut self.fraction);
        debug_assert_eq!(sph_grid.layout.dims, self.layout.dims);
        let me = &*self;
        // A face centre lies half a cell from its node.
        let reach2 = (k.support + 0.5 * self.cell).powi(2);
        values
            .par_iter_mut()
            .zip(fraction.par_iter_mut())
            .enumerate()
            .with_min_len(16)
            .for_each(|(q, (val, frac))| {
                if !me.interpolated[q] {
                    return;
                }
                let node = &me.nodes[q];
                let xq = Vec3A::from(node.x);
                // The exposed faces.
                let mut faces = [FacePoint::default(); 6];
                let mut nf = 0;
                for bit in 0..6 {
                    if me.exposed[q] & (1 << bit) != 0 {
                        faces[nf] = FacePoint::new(bit, me.face_point(node.x, bit));
                        nf += 1;
                    }
                }
                let faces = &mut faces[..nf];
                let (mut sw, mut sv, mut sp) = (0.0f32, Vec3A::ZERO, 0.0f32);
                let [lo, hi] = me.cells[q];
                sph_grid.runs_in(lo, hi, |run| {
                    for j in run {
                        if !p.treated[j] {
                            continue;
                        }
                        let pj = p.pos[j];
                        let xj = Vec3A::from_vec4(pj);
                        let r2 = (xq - xj).length_squared();
                        if r2 >= reach2 {
                            continue; // beyond the node's and its faces' supports
                        }
                        let (vj, rho_j) = (p.vel[j], p.rho[j]);
                        let v = Vec3A::from_vec4(vj);
                        let vol = vj.w / rho_j;
                        for f in faces.iter_mut() {
                            let rf2 = (f.x - xj).length_squared();
                            if rf2 < k.support2 {
                                f.add(vol * k.w(rf2.sqrt()), v);
                            }
                        }
                        if r2 < k.support2 {
                            let w = vol * k.w(r2.sqrt());
                            sw += w;
                            sv += v * w;
                            // `p = (p/ρ²)·ρ²`.
                            sp += pj.w * rho_j * rho_j * w;
                        }
                    }
                });
                let phi = (sw + me.wall_fraction[q]).min(1.0);
                *frac = sw + me.wall_fraction[q];
                let ease = (me.age[q] as f64 + 1.0) / EASE_STEPS as f64;
                let w = if started {
                    phi as f64 * ease.min(1.0)
                } else {
                    1.0
                };
                let blend = |old: f64, new: f64| old + (new - old) * w;
                if sw > 0.0 {
                    let v = Vec3::from(sv / sw).as_dvec3();
                    val.vel = DVec3::new(
                        blend(val.vel.x, v.x),
                        blend(val.vel.y, v.y),
                        blend(val.vel.z, v.z),
                    );
                    val.p = blend(val.p, (sp / sw * inv_rho0) as f64);
                }
                for f in faces.iter() {
                    if f.sw > 0.0 {
                        let a = f.bit / 2;
                        let side = if f.bit % 2 == 0 {
                            &mut val.lower
                        } else {
                            &mut val.upper
                        };
                        side[a] = blend(side[a], (f.sv / f.sw) as f64);
                    }
                }
            });
        self.values = values;
        self.fraction = fraction;
        for a in self.age.iter_mut() {
            *a = (*a + 1).min(EASE_STEPS);
        }
        self.started = true;
        let step_up = body_accel.y * grid.cell_size();
        for (q, (node, value)) in self.nodes.iter().zip(&self.values).enumerate() {
            if !self.active[q] {
                continue;
            }
            let [i, j, kk] = node.cell;
            grid.set_prescribed(i, j, kk, *value);
            if j == self.row {
                if let Some([i, j, kk]) = self.above[q / self.per_column] {
                    grid.set_prescribed_cell(i, j, kk, value.vel, value.p + step_up);
                }
            }
        }
    }
}

/// Whether one of the 26 cells around `cell` (1-based) is the grid's fluid.
fn fluid_around(grid: &MacGrid, cell: [usize; 3]) -> bool {
    let [n0, n1, n2] = grid.dims();
    for k in cell[2] - 1..=(cell[2] + 1).min(n2) {
        for j in cell[1] - 1..=(cell[1] + 1).min(n1) {
            for i in cell[0] - 1..=(cell[0] + 1).min(n0) {
                if grid.cell_kind(i, j, k) == CellKind::Fluid {
                    return true;
                }
            }
        }
    }
    false
}

/// An exposed face's centre and its interpolation sums (eq. 9 for the normal velocity).
#[derive(Clone, Copy, Default)]
struct FacePoint {
    /// The face, as a bit of [`Nodes::exposed`]: axis `bit / 2`, the upper face when odd.
    bit: usize,
    x: Vec3A,
    /// `Σ V_j W` and `Σ V_j (v_j·n) W` over its SPH-treated neighbours.
    sw: f32,
    sv: f32,
}

impl FacePoint {
    fn new(bit: usize, x: Vec3) -> Self {
        Self {
            bit,
            x: Vec3A::from(x),
            sw: 0.0,
            sv: 0.0,
        }
    }

    /// A neighbour of weight `w` and velocity `v`.
    #[inline(always)]
    fn add(&mut self, w: f32, v: Vec3A) {
        self.sw += w;
        self.sv += v[self.bit / 2] * w;
    }
}
