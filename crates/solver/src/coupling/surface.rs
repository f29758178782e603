//! The free surface's height over each column of MAC cells, from the particles, for the thin
//! band ([`super::band::Band::follow_surface`]).
//!
//! `s(i, k) = max { y_j : j in the column's pool } + Δ/2`, with `Δ` the particle spacing, where
//! the pool is the column's liquid connected to the floor: its cells (the MAC mesh's, extended up
//! to the container's top), counted from the floor, up to the first run of cells spanning `2h`
//! that each hold fewer than a quarter of a full cell's particles, and the first of those cells'
//! own particles (the top layer of a surface inside it). Above that, a gap: a drop before its
//! impact, spray, a raised cube, all SPH. Obstacles' cells are passed over (a pool resting on an
//! obstacle continues above it); where one stands over the gap (a vessel over dry ground), the
//! pool is read again from its top. A gap thinner than the
//! kernel's support is no gap to SPH; and where a cell holds two particles or so (cells of 1.25
//! spacings), a single cell that happens to hold none in the middle of a pool read as its surface
//! and, once the band released columns on the reading, released a coarse drop's pool at 0.2 m
//! under its surface.
//!
//! Why the highest particle, not the column's volume: a cell 2.5 spacings wide holds 2 or 3
//! lattice columns of particles along each axis, so the particles per unit height of a column
//! vary by up to 2.25× from column to column; the highest particle does not depend on how many
//! there are. Every particle is counted, markers too (the grid moves them), so the height is
//! that of all the liquid, whatever its class.
//!
//! The same pass reads the pool's fastest particle per column: the band takes a released column
//! back only where the liquid is calm.

use glam::Vec3;

use crate::mac::{CellKind, MacGrid};
use crate::scene::layout::Layout;

/// The per-column surface heights and their scratch.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SurfaceHeights {
    /// Per column (`i + nx·k`, 0-based): the free surface's height, metres.
    pub heights: Vec<f32>,
    /// Per column: the fastest particle of its pool, m/s.
    pub speeds: Vec<f32>,
    /// Per cell (`j + rows·column`): particles, the highest particle's height and the fastest
    /// particle's squared speed.
    count: Vec<u32>,
    top: Vec<f32>,
    fast: Vec<f32>,
    /// Per cell: an obstacle's (counts as full).
    solid: Vec<bool>,
    nx: usize,
    nz: usize,
    rows: usize,
    origin: Vec3,
    inv_cell: f32,
    /// A cell with fewer particles than this is sparse.
    sparse: u32,
    /// Sparse cells in a row that end the pool: as many as span `2h`.
    gap: usize,
    half_spacing: f32,
}

impl SurfaceHeights {
    /// The columns of `layout`'s mesh, up to the container's top `top` (metres); particles of
    /// spacing `spacing`.
    pub fn new(layout: &Layout, grid: &MacGrid, top: f32, spacing: f32) -> Self {
        let mut me = Self::unobstructed(layout, top, spacing);
        let (nx, rows) = (me.nx, me.rows);
        for k in 0..me.nz {
            for i in 0..nx {
                for j in 0..layout.dims[1] {
                    me.solid[j + rows * (i + nx * k)] =
                        grid.cell_kind(i + 1, j + 1, k + 1) == CellKind::Solid;
                }
            }
        }
        me
    }

    /// [`SurfaceHeights::new`] without obstacles.
    fn unobstructed(layout: &Layout, top: f32, spacing: f32) -> Self {
        let [nx, mesh_rows, nz] = layout.dims;
        let cell = layout.cell as f32;
        let origin = layout.origin.as_vec3();
        let rows = (((top - origin.y) / cell).ceil() as usize).max(mesh_rows);
        let full = (cell / spacing).powi(3);
        Self {
            heights: vec![layout.surface; nx * nz],
            speeds: vec![0.0; nx * nz],
            count: vec![0; nx * nz * rows],
            top: vec![f32::MIN; nx * nz * rows],
            fast: vec![0.0; nx * nz * rows],
            solid: vec![false; nx * nz * rows],
            nx,
            nz,
            rows,
            origin,
            inv_cell: 1.0 / cell,
            sparse: ((0.25 * full).round() as u32).max(1),
            gap: ((2.0 * layout.h / cell - 1e-4).ceil() as usize).max(1),
            half_spacing: 0.5 * spacing,
        }
    }

    /// Measures the heights and speeds from the particles at `x` moving at `v`.
    pub fn measure(&mut self, x: &[Vec3], v: &[Vec3]) {
        self.count.fill(0);
        self.top.fill(f32::MIN);
        self.fast.fill(0.0);
        let (nx, nz, rows) = (self.nx, self.nz, self.rows);
        let cellof = |u: f32, n: usize| ((u * self.inv_cell).max(0.0) as usize).min(n - 1);
        for (p, u) in x.iter().zip(v) {
            let d = *p - self.origin;
            let c = cellof(d.x, nx) + nx * cellof(d.z, nz);
            let q = cellof(d.y, rows) + rows * c;
            self.count[q] += 1;
            self.top[q] = self.top[q].max(p.y);
            self.fast[q] = self.fast[q].max(u.length_squared());
        }
        for c in 0..nx * nz {
            let base = rows * c;
            let (mut highest, mut fast) = (f32::MIN, 0.0f32);
            // The sparse cells met since the last full one (past the first), their highest
            // particle and fastest squared speed: part of the pool if a full cell follows.
            let (mut run, mut run_top, mut run_fast) = (0usize, f32::MIN, 0.0f32);
            let mut j = 0;
            while j < rows {
                let q = base + j;
                j += 1;
                if self.solid[q] {
                    continue;
                }
                if self.count[q] >= self.sparse {
                    highest = highest.max(self.top[q]).max(run_top);
                    fast = fast.max(self.fast[q]).max(run_fast);
                    (run, run_top, run_fast) = (0, f32::MIN, 0.0);
                    continue;
                }
                if run == 0 {
                    // The top layer of a surface inside its cell.
                    highest = highest.max(self.top[q]);
                    fast = fast.max(self.fast[q]);
                } else {
                    run_top = run_top.max(self.top[q]);
                    run_fast = run_fast.max(self.fast[q]);
                }
                run += 1;
                if run >= self.gap {
                    // The pool ends; a solid standing higher (a vessel over dry ground) holds
                    // a pool of its own: read on from it, else stop.
                    match (j..rows).find(|&r| self.solid[base + r]) {
                        Some(r) => {
                            (run, run_top, run_fast) = (0, f32::MIN, 0.0);
                            j = r;
                        }
                        None => break,
                    }
                }
            }
            self.speeds[c] = fast.sqrt();
            self.heights[c] = if highest == f32::MIN {
                // A dry column: the surface at the floor.
                self.origin.y
            } else {
                highest + self.half_spacing
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Heights measured without a grid: no obstacle.
    fn heights(layout: &Layout, top: f32, spacing: f32, x: &[Vec3]) -> Vec<f32> {
        let mut s = SurfaceHeights::unobstructed(layout, top, spacing);
        s.measure(x, &vec![Vec3::ZERO; x.len()]);
        s.heights
    }

    fn layout() -> Layout {
        Layout {
            surface: 0.2,
            limit: 0.1,
            h: 0.012,
            cell: 0.025,
            origin: glam::DVec3::ZERO,
            dims: [4, 6, 4],
            row: 5,
            follow: None,
            max_drop: 0,
            thickness: None,
            start_drop: 0,
            calm_speed: 0.1,
        }
    }

    /// A lattice of spacing 0.01 m over `[0, 0.1]²` up to `surface(x, z)`, and `extra` points.
    fn pool(surface: impl Fn(f32, f32) -> f32, extra: &[Vec3]) -> Vec<Vec3> {
        let mut x = Vec::new();
        for kz in 0..10 {
            for kx in 0..10 {
                let (px, pz) = ((kx as f32 + 0.5) * 0.01, (kz as f32 + 0.5) * 0.01);
                let mut y = 0.005;
                while y < surface(px, pz) {
                    x.push(Vec3::new(px, y, pz));
                    y += 0.01;
                }
            }
        }
        x.extend_from_slice(extra);
        x
    }

    #[test]
    fn a_column_reads_its_own_highest_particle_and_not_what_floats_above_a_gap() {
        let floating = [
            Vec3::new(0.01, 0.4, 0.01),
            Vec3::new(0.012, 0.41, 0.012),
            Vec3::new(0.015, 0.405, 0.01),
        ];
        let x = pool(|px, _| if px < 0.05 { 0.15 } else { 0.08 }, &floating);
        let s = heights(&layout(), 0.5, 0.01, &x);
        // Columns 0 and 1 along x reach 0.145 + 0.005; 2 and 3 reach 0.075 + 0.005.
        for k in 0..4 {
            for i in 0..4 {
                let want = if i < 2 { 0.15 } else { 0.08 };
                assert!(
                    (s[i + 4 * k] - want).abs() < 1e-5,
                    "column ({i}, {k}): {} against {want}",
                    s[i + 4 * k]
                );
            }
        }
    }

    #[test]
    fn a_dry_column_reads_the_floor() {
        let x = pool(|px, _| if px < 0.05 { 0.1 } else { 0.0 }, &[]);
        let s = heights(&layout(), 0.5, 0.01, &x);
        assert_eq!(s[3], 0.0);
        assert!((s[0] - 0.1).abs() < 1e-5);
    }

    #[test]
    fn a_sparse_cell_thinner_than_the_kernel_does_not_end_the_pool() {
        // Column 0's cells of row 3 (0.075–0.1 m) emptied in a pool 0.2 m deep.
        let x: Vec<Vec3> = pool(|_, _| 0.2, &[])
            .into_iter()
            .filter(|p| !(p.x < 0.025 && p.z < 0.025 && (0.075..0.1).contains(&p.y)))
            .collect();
        // 2h = 0.048 m spans two cells: one empty cell is no gap.
        let wide = Layout {
            h: 0.024,
            ..layout()
        };
        assert!((heights(&wide, 0.5, 0.01, &x)[0] - 0.2).abs() < 1e-5);
        // 2h = 0.024 m fits in one cell: the empty cell is a gap, the pool ends under it.
        let s = heights(&layout(), 0.5, 0.01, &x);
        assert!((s[0] - 0.08).abs() < 1e-5, "{}", s[0]);
        assert!((s[1] - 0.2).abs() < 1e-5);
    }
}
