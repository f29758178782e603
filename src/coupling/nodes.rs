//! Grid ← particles (eq. 9): the fixed nodes of the shortened mesh's two prescribed rows take
//! `u, v, w, p` by SPH interpolation; the grid averages the velocities onto its staggered faces
//! (the faces between its fluid and the prescribed rows are its interface condition) and sets the
//! level of its pressure from theirs (see the module [`super`] on why not a Dirichlet value).
//! SPH carries `p`, the grid `p/ρ0`.
//!
//! The nodes are the centres of the lower prescribed row's cells. They never move: their
//! neighbour cells in the SPH grid are found once, at construction; they take no part in the SPH
//! sums. The upper prescribed row (there only so that the grid has given faces above the lower
//! one) copies the velocity of the node below and its pressure less `g·h`: under a velocity
//! interface none of its values reaches the fluid cells.

use glam::{DVec3, IVec3, Vec3, Vec3A};
use rayon::prelude::*;

use crate::mac::MacGrid;
use crate::particles::Particles;
use crate::sph::boundary::Boundary;
use crate::sph::grid::{CellLayout, NeighbourGrid};
use crate::sph::kernel::Kernel;

/// One node: a prescribed cell of the grid.
#[derive(Clone, Copy, Debug)]
pub struct Node {
    /// The prescribed cell `(i, j, k)`.
    pub cell: [usize; 3],
    /// Its centre, metres.
    pub x: Vec3,
    /// The SPH neighbour-grid cell holding it (its 27 cells around are the candidates).
    coords: IVec3,
}

/// The nodes and their last values.
#[derive(Clone, Debug)]
pub struct Nodes {
    /// The lower prescribed row's cells, interpolated.
    pub nodes: Vec<Node>,
    /// Per node: the upper prescribed row's cell above it.
    above: Vec<Option<[usize; 3]>>,
    /// Per node: interpolated velocity (m/s) and kinematic pressure `p/ρ0` (m²/s²).
    pub values: Vec<(DVec3, f64)>,
    /// Per node: the liquid fraction `φ_q = Σ V_j W_qj` over the SPH-treated particles plus the
    /// walls' share (1 in the bulk, also next to a wall; below 1 where the surface comes near).
    pub fraction: Vec<f32>,
    /// Per node: the walls' share `Σ_b (ψ_b/ρ0) W_qb` of the fraction (the walls do not move).
    wall_fraction: Vec<f32>,
    /// Whether `values` hold a first interpolation.
    started: bool,
}

impl Nodes {
    /// The nodes of the prescribed row `row` of `grid`, located in the SPH cell layout, with the
    /// walls' share of their liquid fraction.
    pub fn new(
        grid: &mut MacGrid,
        row: usize,
        layout: &CellLayout,
        boundary: &Boundary,
        kernel: &Kernel,
        rho0: f32,
    ) -> Self {
        let cells = grid.prescribed_cells();
        let nodes: Vec<Node> = cells
            .iter()
            .copied()
            .filter(|c| c[1] == row)
            .map(|c| {
                let x = grid.cell_center(c[0], c[1], c[2]).as_vec3();
                Node {
                    cell: c,
                    x,
                    coords: layout.coords(x),
                }
            })
            .collect();
        let n = nodes.len();
        let above = nodes
            .iter()
            .map(|nd| {
                let up = [nd.cell[0], nd.cell[1] + 1, nd.cell[2]];
                cells.contains(&up).then_some(up)
            })
            .collect();
        let wall_fraction = nodes
            .iter()
            .map(|nd| {
                let mut f = 0.0f32;
                boundary
                    .grid
                    .runs_around(boundary.grid.layout.coords(nd.x), |run| {
                        for b in &boundary.packed[run] {
                            let r2 = (nd.x - Vec3::from(b.truncate())).length_squared();
                            if r2 < kernel.support2 {
                                f += b.w / rho0 * kernel.w(r2.sqrt());
                            }
                        }
                    });
                f
            })
            .collect();
        Self {
            nodes,
            above,
            values: vec![(DVec3::ZERO, 0.0); n],
            fraction: vec![0.0; n],
            wall_fraction,
            started: false,
        }
    }

    /// Eq. 9, Shepard-normalised: `A_q = Σ V_j A_j W_qj / Σ V_j W_qj` over the SPH-treated
    /// particles within `2h` (`V_j = m_j/ρ_j`), for `A ∈ {u, v, w, p/ρ0}`; then the values go to
    /// the grid's prescribed cells.
    ///
    /// Where a wave or a crater brings the surface near a node, few particles are left in its
    /// support and their average is no longer the liquid's state there (on the coarse drop, one
    /// splash particle's 2 m/s became the interface velocity and pumped energy into the bulk).
    /// So a node's new value is `φ·A_q + (1 − φ)·A_q^old` with `φ` its liquid fraction (clamped
    /// to 1): a covered node takes the SPH value, an exposed one keeps its last value until
    /// liquid returns.
    pub fn update(
        &mut self,
        kernel: &Kernel,
        sph_grid: &NeighbourGrid,
        p: &Particles,
        rho0: f32,
        grid: &mut MacGrid,
        body_accel: DVec3,
    ) {
        let k = *kernel;
        let inv_rho0 = 1.0 / rho0;
        let started = self.started;
        self.nodes
            .par_iter()
            .zip(self.values.par_iter_mut().zip(self.fraction.par_iter_mut()))
            .zip(self.wall_fraction.par_iter())
            .with_min_len(16)
            .for_each(|((node, (val, frac)), &wall)| {
                let xq = Vec3A::from(node.x);
                let (mut sw, mut sv, mut sp) = (0.0f32, Vec3A::ZERO, 0.0f32);
                sph_grid.runs_around(node.coords, |run| {
                    for &j in &sph_grid.sorted[run] {
                        let j = j as usize;
                        if !p.class[j].is_sph_treated() {
                            continue;
                        }
                        let r2 = (xq - Vec3A::from(p.x[j])).length_squared();
                        if r2 >= k.support2 {
                            continue;
                        }
                        let w = p.mass[j] / p.rho[j] * k.w(r2.sqrt());
                        sw += w;
                        sv += Vec3A::from(p.v[j]) * w;
                        sp += p.p[j] * w;
                    }
                });
                let phi = (sw + wall).min(1.0);
                *frac = sw + wall;
                if sw > 0.0 {
                    let new = (Vec3::from(sv / sw).as_dvec3(), (sp / sw * inv_rho0) as f64);
                    let w = if started { phi as f64 } else { 1.0 };
                    *val = (val.0 + (new.0 - val.0) * w, val.1 + (new.1 - val.1) * w);
                }
            });
        self.started = true;
        let step_up = body_accel.y * grid.cell_size();
        for ((node, &(v, pk)), up) in self.nodes.iter().zip(&self.values).zip(&self.above) {
            let [i, j, kk] = node.cell;
            grid.set_prescribed_cell(i, j, kk, v, pk);
            if let Some([i, j, kk]) = *up {
                grid.set_prescribed_cell(i, j, kk, v, pk + step_up);
            }
        }
    }
}
