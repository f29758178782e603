//! The SPH band's lower edge, per column of MAC cells: fixed at `l` (the paper), or following
//! the free surface down where it comes near the grid (`[mixed.follow]`).
//!
//! Why. With a fixed limit, a crater or a deep trough that reaches the nodes leaves the grid's
//! top rows under air: the grid has no free surface and takes the interface's velocity from
//! SPH nodes that are no longer in liquid, so the crater floor gets no rebound (on the drop at
//! the paper's split the pure-SPH crater bottoms out at 0.155 m, at the limit, and the mixed
//! crater went 0.07 m deeper). Following the surface keeps a layer of SPH liquid under every
//! node, at the cost of the few columns that drop.
//!
//! How. Each column `(i, k)` of the mesh has a drop `m` in whole cells, `0 ≤ m ≤ max_drop`:
//! its limit is `l − m·cell`, its node row `j − m` and every cell from there up is prescribed
//! (the column's grid top drops with its limit, so the layout's rules hold in every column).
//! At the top of a step, from the nodes' liquid fractions of the step before:
//! - a column drops one cell when the fraction at its nodes is below `lower_below`;
//! - a dropped column rises one cell when the fraction at the cell above its nodes has stayed at
//!   or above `raise_above` for `hold` seconds;
//! - then every column is lowered until it is at most one cell above any of its four
//!   neighbours, so the grid's top is a staircase of single steps.
//!
//! A particle's limit is the lowest limit of the columns whose nodes it may be a neighbour of:
//! those whose centre is within `2h` of it on both horizontal axes. So every particle within
//! `2h` of a node is SPH-treated, in dropped columns and beside them, as the layout requires.
//! The lookup is a lattice of [`SUB`] × [`SUB`] squares per column, each holding the deepest drop
//! within reach of any point in it (so the reach is widened by at most `cell/SUB`), rebuilt when
//! a column moves: one load per particle.

use glam::Vec3;

use crate::particles::ParticleClass;
use crate::scene::layout::Layout;

/// Squares of the reach lattice per column and axis.
pub const SUB: usize = 8;

/// The per-column drops of the band and the state of their rules.
#[derive(Clone, Debug)]
pub struct Band {
    layout: Layout,
    /// Columns along x and z.
    nx: usize,
    nz: usize,
    /// Per column (`i + nx·k`, 0-based): the drop in cells.
    drop: Vec<u8>,
    /// Per column: seconds the rising test has held.
    held: Vec<f32>,
    /// Scratch for the next drops.
    next: Vec<u8>,
    /// The deepest drop now (0: the band is flat at `l`).
    deepest: u8,
    /// Columns changed in the last update.
    pub changed: Vec<usize>,
    cell: f32,
    inv_cell: f32,
    origin_x: f32,
    origin_z: f32,
    /// The reach `2h` in cells.
    reach: f32,
    /// Per square of the reach lattice (`a + SUB·nx·b`): the deepest drop within reach.
    reach_drop: Vec<u8>,
    /// Scratch of the lattice's rebuild: the deepest drop within reach along x alone.
    along_x: Vec<u8>,
}

impl Band {
    pub fn new(layout: Layout) -> Self {
        let [nx, _, nz] = layout.dims;
        let cell = layout.cell as f32;
        let start = layout.start_drop as u8;
        let mut me = Self {
            layout,
            nx,
            nz,
            drop: vec![start; nx * nz],
            held: vec![0.0; nx * nz],
            next: vec![start; nx * nz],
            deepest: start,
            changed: Vec::new(),
            cell,
            inv_cell: 1.0 / cell,
            origin_x: layout.origin.x as f32,
            origin_z: layout.origin.z as f32,
            reach: 2.0 * layout.h / cell,
            reach_drop: vec![0; SUB * SUB * nx * nz],
            along_x: vec![0; SUB * nx * nz],
        };
        if start > 0 {
            me.rebuild_reach();
        }
        me
    }

    /// The columns `lo..=hi` within reach of some point of square `a` (of `SUB·n` along an axis).
    fn reach_span(&self, a: usize, n: usize) -> (usize, usize) {
        // Column-centre coordinates: column i's centre is at i.
        let f0 = a as f32 / SUB as f32 - 0.5;
        let f1 = (a + 1) as f32 / SUB as f32 - 0.5;
        let lo = (f0 - self.reach).ceil().max(0.0) as usize;
        let hi = ((f1 + self.reach).floor().max(0.0) as usize).min(n - 1);
        (lo.min(hi), hi)
    }

    /// Rebuilds the reach lattice from the drops: along x, then along z.
    fn rebuild_reach(&mut self) {
        let (nx, nz) = (self.nx, self.nz);
        let (ax, az) = (SUB * nx, SUB * nz);
        let mut along_x = std::mem::take(&mut self.along_x);
        for a in 0..ax {
            let (lo, hi) = self.reach_span(a, nx);
            for k in 0..nz {
                let row = &self.drop[k * nx..(k + 1) * nx];
                along_x[a + ax * k] = row[lo..=hi].iter().copied().max().unwrap_or(0);
            }
        }
        for b in 0..az {
            let (lo, hi) = self.reach_span(b, nz);
            for a in 0..ax {
                self.reach_drop[a + ax * b] =
                    (lo..=hi).map(|k| along_x[a + ax * k]).max().unwrap_or(0);
            }
        }
        self.along_x = along_x;
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Columns along x and z.
    pub fn columns(&self) -> (usize, usize) {
        (self.nx, self.nz)
    }

    /// The drop of column `(i, k)` (0-based), in cells.
    pub fn drop_of(&self, i: usize, k: usize) -> usize {
        self.drop[i + self.nx * k] as usize
    }

    /// The limit of column `(i, k)` (0-based), metres.
    pub fn column_limit(&self, i: usize, k: usize) -> f32 {
        self.layout.limit - self.drop_of(i, k) as f32 * self.cell
    }

    /// The node row (1-based grid row) of column `(i, k)` (0-based).
    pub fn node_row(&self, i: usize, k: usize) -> usize {
        self.layout.row - self.drop_of(i, k)
    }

    /// The deepest drop now, in cells.
    pub fn deepest(&self) -> usize {
        self.deepest as usize
    }

    /// Columns dropped below `l` now.
    pub fn dropped_columns(&self) -> usize {
        self.drop.iter().filter(|&&m| m > 0).count()
    }

    /// The columns dropped below `l` (every column for the thin band, whose limits all ride the
    /// surface): footprint `[x_min, z_min, x_max, z_max]` and limit, metres.
    pub fn dropped(&self) -> Vec<([f32; 4], f32)> {
        let all = self.layout.thickness.is_some();
        let mut out = Vec::new();
        for k in 0..self.nz {
            for i in 0..self.nx {
                if all || self.drop_of(i, k) > 0 {
                    let (x0, z0) = (
                        self.origin_x + i as f32 * self.cell,
                        self.origin_z + k as f32 * self.cell,
                    );
                    out.push((
                        [x0, z0, x0 + self.cell, z0 + self.cell],
                        self.column_limit(i, k),
                    ));
                }
            }
        }
        out
    }

    /// The SPH/MIXA limit for a particle at `x`, metres: the lowest limit of the columns whose
    /// centre lies within `2h` of `x` on both horizontal axes.
    #[inline(always)]
    pub fn limit_at(&self, x: Vec3) -> f32 {
        if self.deepest == 0 {
            return self.layout.limit;
        }
        let square = |u: f32, n: usize| {
            ((u * self.inv_cell * SUB as f32).max(0.0) as usize).min(SUB * n - 1)
        };
        let a = square(x.x - self.origin_x, self.nx);
        let b = square(x.z - self.origin_z, self.nz);
        let m = self.reach_drop[a + SUB * self.nx * b];
        self.layout.limit - m as f32 * self.cell
    }

    /// The class of a particle at `x`.
    #[inline(always)]
    pub fn class_of(&self, x: Vec3) -> ParticleClass {
        // Every column's limit is at or under `l`: above it, SPH whatever the band (the same
        // answer, without the lattice's lookup, for about half the particles).
        if x.y >= self.layout.limit {
            return ParticleClass::Sph;
        }
        self.layout.class_under(x.y, self.limit_at(x))
    }

    /// The MIXA blend weight `β = (l − y)/(2h)` at `x`, clamped to `[0, 1]` (eq. 11).
    #[inline(always)]
    pub fn beta(&self, x: Vec3) -> f32 {
        self.layout.beta_under(x.y, self.limit_at(x))
    }

    /// Applies the rules to the liquid fractions `fraction(i, k, row)` (0-based column, 1-based
    /// grid row, a prescribed cell of the column) of the last node update, `dt` seconds after
    /// the last call. The columns that changed are left in [`Band::changed`].
    pub fn update(&mut self, dt: f32, fraction: impl Fn(usize, usize, usize) -> f32) {
        self.changed.clear();
        let Some(f) = self.layout.follow else {
            return;
        };
        let max = self.layout.max_drop as u8;
        let row = self.layout.row;
        for k in 0..self.nz {
            for i in 0..self.nx {
                let c = i + self.nx * k;
                let m = self.drop[c];
                let j = row - m as usize;
                let mut want = m;
                if m < max && fraction(i, k, j) < f.lower_below {
                    want = m + 1;
                    self.held[c] = 0.0;
                } else if m > 0 && fraction(i, k, j + 1) >= f.raise_above {
                    self.held[c] += dt;
                    if self.held[c] >= f.hold {
                        want = m - 1;
                        self.held[c] = 0.0;
                    }
                } else {
                    self.held[c] = 0.0;
                }
                self.next[c] = want;
            }
        }
        self.settle();
    }

    /// The thin band (`[mixed] thickness = t`): each column's limit towards `t` under its free
    /// surface `heights[i + nx·k]` (metres). A column drops as soon as its limit lies above
    /// `surface − t`, at once to the first cell under it, and rises one cell after its limit has
    /// lain more than a cell below it for `hold` seconds: the limit stays between
    /// `surface − t − cell` and `surface − t` while the surface rises less than a cell per
    /// `hold`, and never above `surface − t`, so the nodes (`2h` above the limit) stay at least
    /// `t − 2h` under it.
    pub fn follow_surface(&mut self, dt: f32, heights: &[f32]) {
        self.changed.clear();
        let (Some(t), Some(f)) = (self.layout.thickness, self.layout.follow) else {
            return;
        };
        let max = self.layout.max_drop as u8;
        for c in 0..self.drop.len() {
            let m = self.drop[c];
            // The drop that puts the limit exactly `t` under the surface, in cells.
            let want = (self.layout.limit - (heights[c] - t)) * self.inv_cell;
            let mut next = m;
            if want > m as f32 && m < max {
                // As deep as the surface asks at once: a neck that breaks under a raised blob
                // drops the surface by several cells in a step.
                next = want.ceil().min(max as f32) as u8;
                self.held[c] = 0.0;
            } else if m > 0 && want < m as f32 - 1.0 {
                self.held[c] += dt;
                if self.held[c] >= f.hold {
                    next = m - 1;
                    self.held[c] = 0.0;
                }
            } else {
                self.held[c] = 0.0;
            }
            self.next[c] = next;
        }
        self.settle();
    }

    /// Lowers the proposed drops until no column is more than one cell above a neighbour, then
    /// makes them the band's.
    fn settle(&mut self) {
        // No column more than one cell above a neighbour: lower until none is.
        loop {
            let mut moved = false;
            for k in 0..self.nz {
                for i in 0..self.nx {
                    let c = i + self.nx * k;
                    let mut need = self.next[c];
                    let mut see = |n: usize| need = need.max(self.next[n].saturating_sub(1));
                    if i > 0 {
                        see(c - 1);
                    }
                    if i + 1 < self.nx {
                        see(c + 1);
                    }
                    if k > 0 {
                        see(c - self.nx);
                    }
                    if k + 1 < self.nz {
                        see(c + self.nx);
                    }
                    if need != self.next[c] {
                        self.next[c] = need;
                        moved = true;
                    }
                }
            }
            if !moved {
                break;
            }
        }
        for c in 0..self.drop.len() {
            if self.next[c] != self.drop[c] {
                self.changed.push(c);
                if self.next[c] > self.drop[c] {
                    self.held[c] = 0.0;
                }
                self.drop[c] = self.next[c];
            }
        }
        self.deepest = self.drop.iter().copied().max().unwrap_or(0);
        if !self.changed.is_empty() {
            self.rebuild_reach();
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::scene::FollowParams;

    /// 6 × 6 columns of 0.025 m, h = 0.012 m (reach 2h = 0.96 cell), l = 0.15 m, row 7.
    fn band(max_drop: usize) -> Band {
        Band::new(Layout {
            surface: 0.27,
            limit: 0.15,
            h: 0.012,
            cell: 0.025,
            origin: DVec3::ZERO,
            dims: [6, 8, 6],
            row: 7,
            follow: Some(FollowParams {
                hold: 0.01,
                ..FollowParams::default()
            }),
            max_drop,
            thickness: None,
            start_drop: 0,
        })
    }

    fn centre(i: usize, k: usize, y: f32) -> Vec3 {
        Vec3::new((i as f32 + 0.5) * 0.025, y, (k as f32 + 0.5) * 0.025)
    }

    #[test]
    fn an_exposed_column_drops_and_its_neighbours_follow_within_one_cell() {
        let mut b = band(3);
        // Column (2, 2)'s nodes are exposed whatever their row; the others are covered.
        for _ in 0..3 {
            b.update(1e-3, |i, k, _| if (i, k) == (2, 2) { 0.3 } else { 1.0 });
        }
        assert_eq!(b.drop_of(2, 2), 3);
        for (i, k) in [(1, 2), (3, 2), (2, 1), (2, 3)] {
            assert_eq!(b.drop_of(i, k), 2, "face neighbour ({i}, {k})");
        }
        assert_eq!(b.drop_of(1, 1), 1, "diagonal neighbour");
        assert_eq!(b.drop_of(5, 5), 0);
        for k in 0..6 {
            for i in 0..5 {
                assert!(b.drop_of(i, k).abs_diff(b.drop_of(i + 1, k)) <= 1);
                assert!(b.drop_of(k, i).abs_diff(b.drop_of(k, i + 1)) <= 1);
            }
        }
        assert_eq!(b.node_row(2, 2), 4);
        assert!((b.column_limit(2, 2) - (0.15 - 0.075)).abs() < 1e-6);
    }

    #[test]
    fn a_particle_takes_the_lowest_limit_of_the_nodes_within_2h() {
        let mut b = band(1);
        b.update(1e-3, |i, k, _| if (i, k) == (2, 2) { 0.3 } else { 1.0 });
        assert_eq!(b.drop_of(2, 2), 1);
        assert_eq!(b.drop_of(3, 2), 0);
        let low = 0.15 - 0.025;
        // In the dropped column, and in its neighbour within 2h of its centre.
        assert_eq!(b.limit_at(centre(2, 2, 0.1)), low);
        let near = centre(2, 2, 0.1) + Vec3::new(0.9 * 0.024, 0.0, 0.0);
        assert_eq!(b.limit_at(near), low);
        // Beyond 2h of that centre, in the neighbour column: the flat limit.
        let far = centre(2, 2, 0.1) + Vec3::new(1.1 * 0.024, 0.0, 0.0);
        assert_eq!(b.limit_at(far), 0.15);
        assert_eq!(
            b.class_of(Vec3::new(near.x, low + 0.001, near.z)),
            ParticleClass::Sph
        );
        assert_eq!(
            b.class_of(Vec3::new(far.x, low + 0.001, far.z)),
            ParticleClass::MixA
        );
        assert!((b.beta(Vec3::new(far.x, 0.15 - 0.012, far.z)) - 0.5).abs() < 1e-5);
    }

    /// The deepest drop among the columns whose centre is within `r` cells of `x` on both axes.
    fn exact_drop(b: &Band, x: Vec3, r: f32) -> usize {
        let (fx, fz) = (x.x / 0.025 - 0.5, x.z / 0.025 - 0.5);
        let mut m = 0;
        for k in 0..6 {
            for i in 0..6 {
                if (fx - i as f32).abs() <= r && (fz - k as f32).abs() <= r {
                    m = m.max(b.drop_of(i, k));
                }
            }
        }
        m
    }

    #[test]
    fn the_reach_lattice_is_the_exact_reach_widened_by_at_most_a_square() {
        let mut b = band(3);
        for _ in 0..3 {
            b.update(1e-3, |i, k, _| {
                if (i, k) == (1, 4) || (i, k) == (4, 1) {
                    0.3
                } else {
                    1.0
                }
            });
        }
        assert_eq!(b.deepest(), 3);
        let r = 0.024 / 0.025;
        let n = 300;
        for kz in 0..n {
            for kx in 0..n {
                let x = Vec3::new(
                    (kx as f32 + 0.5) / n as f32 * 0.15,
                    0.0,
                    (kz as f32 + 0.5) / n as f32 * 0.15,
                );
                let got = ((0.15 - b.limit_at(x)) / 0.025).round() as usize;
                assert!(got >= exact_drop(&b, x, r), "{x:?}: too shallow");
                assert!(
                    got <= exact_drop(&b, x, r + 1.0 / SUB as f32),
                    "{x:?}: too deep"
                );
            }
        }
    }

    #[test]
    fn a_covered_column_rises_only_after_the_hold() {
        let mut b = band(2);
        b.update(1e-3, |_, _, _| 0.3);
        b.update(1e-3, |_, _, _| 0.3);
        assert_eq!(b.deepest(), 2);
        // Covered again: 0.01 s of hold at 4 ms a step rises on the third update.
        for n in 1..=2 {
            b.update(4e-3, |_, _, _| 1.0);
            assert_eq!(b.deepest(), 2, "update {n}");
        }
        b.update(4e-3, |_, _, _| 1.0);
        assert_eq!(b.deepest(), 1);
        assert_eq!(b.changed.len(), 36);
        // Covered but not enough above the nodes: holds at the drop it has.
        for _ in 0..10 {
            b.update(4e-3, |_, _, j| if j == 7 { 0.95 } else { 1.0 });
        }
        assert_eq!(b.deepest(), 1);
        assert!(b.changed.is_empty());
    }

    #[test]
    fn a_flat_band_never_moves() {
        let mut b = Band::new(Layout {
            follow: None,
            ..*band(0).layout()
        });
        b.update(1e-3, |_, _, _| 0.0);
        assert_eq!(b.deepest(), 0);
        assert_eq!(b.limit_at(centre(1, 1, 0.0)), 0.15);
    }
}
