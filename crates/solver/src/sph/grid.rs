//! The paper's "storage matrix": a uniform grid of cubic cells over the domain, of edge
//! `2h/r` for a reach of `r` cells ([`CELLS_PER_SUPPORT`] in the world's grids).
//! Built every step by a parallel counting sort of particle indices by cell, into flat
//! arrays (`cell_start`, `sorted`) — the only neighbour storage there is. The neighbours of a
//! particle in cell `(x, y, z)` lie in the `(2r + 1)³` cells around it; because cells are
//! numbered with `x` fastest, the cells `(x−r..x+r, y', z')` are one contiguous run of `sorted`,
//! so a neighbour query reads `(2r + 1)²` contiguous runs.
//!
//! Why half-support cells: the candidates a query reads fill a cube of edge `(2r + 1)·2h/r`
//! around the particle, of which the support's sphere is `4π/3 / ((2r + 1)/r)³`: 15.5 % for
//! `r = 1`, 26.8 % for `r = 2`, so the pass tests 42 % fewer candidates that are not neighbours.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use crate::geometry::Aabb;

/// Cells per kernel support in the world's grids (the reach of a neighbour query, in cells).
pub const CELLS_PER_SUPPORT: i32 = 2;

/// Cell layout shared by every grid of a world (fluid, boundary, gauges).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct CellLayout {
    /// Lower corner of cell (0, 0, 0), metres.
    pub origin: Vec3,
    /// Cell edge, metres (the kernel support `2h` over `reach`).
    pub cell: f32,
    inv_cell: f32,
    /// Cell counts per axis.
    pub dims: IVec3,
    /// How many cells a support spans: every point within the support of a point of cell `c`
    /// lies in the cells within `reach` of `c` along each axis.
    pub reach: i32,
}

impl CellLayout {
    /// Cells of edge `cell` covering `domain` (every point of `domain` falls in a cell), for a
    /// support of one cell.
    pub fn covering(domain: Aabb, cell: f32) -> Self {
        Self::with_cell(domain, cell, 1)
    }

    /// Cells of edge `support / reach` covering `domain`, widened by a few ulps so that rounding
    /// in [`CellLayout::coords`] never puts two points less than `support` apart more than
    /// `reach` cells apart.
    pub fn covering_support(domain: Aabb, support: f32, reach: i32) -> Self {
        let reach = reach.max(1);
        Self::with_cell(
            domain,
            support / reach as f32 * (1.0 + 8.0 * f32::EPSILON),
            reach,
        )
    }

    fn with_cell(domain: Aabb, cell: f32, reach: i32) -> Self {
        let size = domain.size();
        let dims = ((size / cell).floor().as_ivec3() + IVec3::ONE).max(IVec3::ONE);
        Self {
            origin: domain.min,
            cell,
            inv_cell: 1.0 / cell,
            dims,
            reach,
        }
    }

    pub fn n_cells(&self) -> usize {
        (self.dims.x as usize) * (self.dims.y as usize) * (self.dims.z as usize)
    }

    /// Integer cell coordinates of `p`, clamped into the grid.
    #[inline(always)]
    pub fn coords(&self, p: Vec3) -> IVec3 {
        // Truncation differs from the floor only on (−1, 0), which the clamp sends to 0 either
        // way (no libm `floorf` call on baseline x86-64); NaN maps to 0 through `as`.
        let c = (p - self.origin) * self.inv_cell;
        IVec3::new(c.x as i32, c.y as i32, c.z as i32).clamp(IVec3::ZERO, self.dims - IVec3::ONE)
    }

    #[inline(always)]
    pub fn linear(&self, c: IVec3) -> usize {
        (c.x + self.dims.x * (c.y + self.dims.y * c.z)) as usize
    }

    #[inline(always)]
    pub fn key(&self, p: Vec3) -> u32 {
        self.linear(self.coords(p)) as u32
    }
}

/// Particles sorted by cell.
#[derive(Clone, Debug)]
pub struct NeighbourGrid {
    pub layout: CellLayout,
    /// `cell_start[c] .. cell_start[c + 1]` is the range of `sorted` in cell `c`.
    pub cell_start: Vec<u32>,
    /// Particle indices ordered by cell (stable within a cell).
    pub sorted: Vec<u32>,
    keys: Vec<u32>,
    chunk_counts: Vec<u32>,
}

impl NeighbourGrid {
    pub fn new(layout: CellLayout) -> Self {
        Self {
            layout,
            cell_start: vec![0; layout.n_cells() + 1],
            sorted: Vec::new(),
            keys: Vec::new(),
            chunk_counts: Vec::new(),
        }
    }

    /// Sort the particles at `positions` for which `include(i)` holds (all when `None`).
    /// Parallel counting sort: each chunk counts its particles per cell, an exclusive scan
    /// over (cell, chunk) gives every chunk its own slots, then chunks scatter in parallel.
    /// The result is the same for any number of threads.
    pub fn build(&mut self, positions: &[Vec3], include: Option<&[bool]>) {
        let n = positions.len();
        let n_cells = self.layout.n_cells();
        let layout = self.layout;
        const EXCLUDED: u32 = u32::MAX;
        self.keys.resize(n, 0);
        self.keys
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(i, k)| {
                *k = match include {
                    Some(inc) if !inc[i] => EXCLUDED,
                    _ => layout.key(positions[i]),
                };
            });

        let chunk = n
            .div_ceil(rayon::current_num_threads().max(1) * 2)
            .max(4096);
        let n_chunks = n.div_ceil(chunk).max(1);
        self.chunk_counts.clear();
        self.chunk_counts.resize(n_chunks * n_cells, 0);
        let keys = &self.keys;
        self.chunk_counts
            .par_chunks_mut(n_cells)
            .enumerate()
            .for_each(|(ci, counts)| {
                let lo = ci * chunk;
                let hi = (lo + chunk).min(n);
                for &k in &keys[lo.min(n)..hi] {
                    if k != EXCLUDED {
                        counts[k as usize] += 1;
                    }
                }
            });
        // Exclusive scan in (cell, chunk) order: chunk_counts becomes each chunk's first slot.
        let mut total = 0u32;
        for c in 0..n_cells {
            self.cell_start[c] = total;
            for ci in 0..n_chunks {
                let slot = &mut self.chunk_counts[ci * n_cells + c];
                let count = *slot;
                *slot = total;
                total += count;
            }
        }
        self.cell_start[n_cells] = total;
        self.sorted.clear();
        self.sorted.resize(total as usize, 0);

        // Each chunk writes only into the slots reserved for it above, which are disjoint.
        let sorted_ptr = SyncPtr(self.sorted.as_mut_ptr());
        self.chunk_counts
            .par_chunks_mut(n_cells)
            .enumerate()
            .for_each(|(ci, cursor)| {
                let ptr = &sorted_ptr;
                let lo = ci * chunk;
                let hi = (lo + chunk).min(n);
                let lo = lo.min(n);
                for (i, &k) in (lo..hi).zip(&keys[lo..hi]) {
                    if k != EXCLUDED {
                        let slot = &mut cursor[k as usize];
                        // SAFETY: slot indices are unique across chunks and < total.
                        unsafe { *ptr.0.add(*slot as usize) = i as u32 };
                        *slot += 1;
                    }
                }
            });
    }

    /// Number of particles sorted into the grid.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// The (at most `(2r + 1)²`) contiguous ranges of `sorted` that cover the cells within the
    /// reach `r` of `c`.
    #[inline(always)]
    pub fn runs_around(&self, c: IVec3, f: impl FnMut(std::ops::Range<usize>)) {
        let r = IVec3::splat(self.layout.reach);
        self.runs_in(c - r, c + r, f)
    }

    /// The contiguous ranges of `sorted` (one per row along x) that cover the cells from `lo` to
    /// `hi`, both included, clipped to the grid.
    #[inline(always)]
    pub fn runs_in(&self, lo: IVec3, hi: IVec3, mut f: impl FnMut(std::ops::Range<usize>)) {
        let d = self.layout.dims;
        let x0 = lo.x.max(0);
        let x1 = hi.x.min(d.x - 1);
        if x0 > x1 {
            return;
        }
        for z in lo.z.max(0)..=hi.z.min(d.z - 1) {
            for y in lo.y.max(0)..=hi.y.min(d.y - 1) {
                let row = (d.x * (y + d.y * z)) as usize;
                let lo = self.cell_start[row + x0 as usize] as usize;
                let hi = self.cell_start[row + x1 as usize + 1] as usize;
                if hi > lo {
                    f(lo..hi);
                }
            }
        }
    }

    /// Call `f(j)` for every sorted particle `j` within the reach of `p`'s cell
    /// (a superset of those within `2h`; the caller tests the distance).
    #[inline]
    pub fn for_each_candidate(&self, p: Vec3, mut f: impl FnMut(u32)) {
        self.runs_around(self.layout.coords(p), |r| {
            for &j in &self.sorted[r] {
                f(j);
            }
        });
    }
}

struct SyncPtr(*mut u32);
// SAFETY: used only for disjoint writes, see `build`.
unsafe impl Sync for SyncPtr {}
unsafe impl Send for SyncPtr {}
