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
//! Where the liquid itself leaves (a column collapsing, the empty tank beside it, a pool
//! draining) a column is *released*: the grid holds no liquid there, every cell of the column is
//! prescribed from SPH, and every particle in it is SPH. The grid has no free surface of its
//! own; without this, a column with no liquid over it kept fluid cells of liquid that is not
//! there, at rest under a prescribed top, and the grid held a collapsing column up (on
//! `scenes/collapse.toml` the flow out through the column's foot was 0.1 m/s against pure SPH's
//! 1.3 m/s, and the run kept 84 % of its potential energy at 0.6 s against 40 %). The rule, in
//! every layout, is read from the surface over each column ([`super::surface`]): `S`, the lowest
//! of the column's own and its released neighbours' (of its eight):
//! - a held column is released at once when `S` falls below the deepest its nodes may lie (its
//!   node row at the deepest drop the layout allows, `l`'s for a fixed limit): there its nodes'
//!   kernels would be less than half in liquid however the band moved;
//! - a held column beside a released one is released while the run gains energy
//!   ([`crate::budget::EnergyBudget::rising`]): the velocity interface gains energy when much
//!   liquid crosses it sideways (see `docs/model.md`), and nothing else in a run may, so a
//!   moving bulk goes to SPH from its free edge inward, a column a step, until the gain stops;
//! - a released column is taken back, at its deepest limit, once `S` has stood a cell over its
//!   deepest nodes for [`RETAKE_HOLD`] seconds with the liquid over it and its neighbours calm.
//!
//! Held neighbours differ by at most a cell, so the prescribed cells of a lower one beside a
//! column's fluid are its own node row, under its own surface; a released neighbour's
//! prescribed cells stand beside every fluid row, so its surface counts too. Beside a released
//! column the layers run sideways: a particle's depth below the SPH region is the least of its
//! depth under its columns' limit and its horizontal distance beyond the released columns'
//! reach, and MIXA and MIXB are the first `2h` and the next `2h` of that depth, so the SPH
//! particles at a released column's side have MIXB neighbours as they have below the limit.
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

/// A column's drop when it is released: the grid holds no liquid in it, all its cells are
/// prescribed and all its particles are SPH (the limit is below the floor).
pub const RELEASED: u8 = u8::MAX;

/// Seconds the surface must stand a cell above what a released column needs before the grid
/// takes it back: a sloshing surface passing by is not a pool.
pub const RETAKE_HOLD: f32 = 0.05;

/// What the band's rules read at the top of a step, per column (`i + nx·k`, 0-based).
#[derive(Clone, Copy)]
pub struct Readings<'a> {
    /// The free surface's height over the column, metres ([`super::surface`]).
    pub surface: &'a [f32],
    /// The fastest particle of the column's pool, m/s.
    pub liquid_speed: &'a [f32],
    /// Whether the run has been gaining energy ([`crate::budget::EnergyBudget::rising`]).
    pub energy_rising: bool,
}

/// No released column within the lateral bands' reach of a square.
const NONE: u32 = u32::MAX;

/// The per-column drops of the band and the state of their rules.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Band {
    layout: Layout,
    /// Columns along x and z.
    nx: usize,
    nz: usize,
    /// Per column (`i + nx·k`, 0-based): the drop in cells, or [`RELEASED`].
    drop: Vec<u8>,
    /// Per column: seconds the rising test has held.
    held: Vec<f32>,
    /// Scratch for the next drops.
    next: Vec<u8>,
    /// The deepest drop of a held column now (0: the held columns are flat at `l`).
    deepest: u8,
    /// Columns released now.
    released: usize,
    /// Per column: the lowest surface over it and its released neighbours, metres (scratch).
    low: Vec<f32>,
    /// Per column: the lowest surface over it and its eight neighbours, metres (scratch).
    lowest_around: Vec<f32>,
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
    /// Per square: the released column nearest its centre, if one lies within the lateral
    /// bands' reach (`2h + 4h`), else [`NONE`].
    near_released: Vec<u32>,
    /// Scratch of its rebuild, per square along x and column row: the nearest released column
    /// of that row and its distance along x, metres.
    near_x: Vec<(u32, f32)>,
}

impl Band {
    pub fn new(layout: Layout) -> Self {
        let [nx, _, nz] = layout.dims;
        let cell = layout.cell as f32;
        let start = layout.start_drop as u8;
        let squares = SUB * SUB * nx * nz;
        let mut me = Self {
            layout,
            nx,
            nz,
            drop: vec![start; nx * nz],
            held: vec![0.0; nx * nz],
            next: vec![start; nx * nz],
            deepest: start,
            released: 0,
            low: vec![layout.surface; nx * nz],
            lowest_around: vec![layout.surface; nx * nz],
            changed: Vec::new(),
            cell,
            inv_cell: 1.0 / cell,
            origin_x: layout.origin.x as f32,
            origin_z: layout.origin.z as f32,
            reach: 2.0 * layout.h / cell,
            reach_drop: vec![0; squares],
            along_x: vec![0; SUB * nx * nz],
            near_released: vec![NONE; squares],
            near_x: vec![(NONE, 0.0); SUB * nx * nz],
        };
        if start > 0 {
            me.rebuild_reach(false);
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

    /// Rebuilds the reach lattice from the drops: along x, then along z; and, when a column was
    /// released or taken back, the lateral bands' nearest released columns.
    fn rebuild_reach(&mut self, releases_moved: bool) {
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
        if releases_moved {
            self.rebuild_near_released();
        }
    }

    /// Per square, the released column whose centre is nearest the square's centre (the larger
    /// of the distances along x and z), if within `2h + 4h`: first the nearest along x in every
    /// column row, then across the rows.
    fn rebuild_near_released(&mut self) {
        let (nx, nz) = (self.nx, self.nz);
        let (ax, az) = (SUB * nx, SUB * nz);
        if self.released == 0 {
            self.near_released.fill(NONE);
            return;
        }
        let cell = self.cell;
        let square = cell / SUB as f32;
        // Centre of square `a` and of column `i` along an axis, in metres from the origin.
        let sq = |a: usize| (a as f32 + 0.5) * square;
        let col = |i: usize| (i as f32 + 0.5) * cell;
        // `2h + 4h` (the reach is `2h` in cells), and a square for the square's own width.
        let far = 3.0 * self.reach * cell + square;
        for k in 0..nz {
            let row = &self.drop[k * nx..(k + 1) * nx];
            // Per column of the row, the nearest released column at or before it, then the
            // nearest at or after it: a square's nearest is one of its column's two.
            let mut before = NONE;
            for (i, &m) in row.iter().enumerate() {
                if m == RELEASED {
                    before = i as u32;
                }
                self.near_x[SUB * i + ax * k].0 = before;
            }
            let mut after = NONE;
            for i in (0..nx).rev() {
                if row[i] == RELEASED {
                    after = i as u32;
                }
                let before = self.near_x[SUB * i + ax * k].0;
                for a in SUB * i..SUB * (i + 1) {
                    let x = sq(a);
                    let dist = |c: u32| {
                        if c == NONE {
                            f32::INFINITY
                        } else {
                            (x - col(c as usize)).abs()
                        }
                    };
                    let (db, da) = (dist(before), dist(after));
                    self.near_x[a + ax * k] = match (db <= da, before, after) {
                        (_, NONE, NONE) => (NONE, f32::INFINITY),
                        (true, b, _) => (b + (nx * k) as u32, db),
                        (false, _, c) => (c + (nx * k) as u32, da),
                    };
                }
            }
        }
        for b in 0..az {
            let z = sq(b);
            // The rows whose centres may lie within `far` of the square's centre.
            let lo = ((z - far) / cell - 0.5).floor().max(0.0) as usize;
            let hi = (((z + far) / cell - 0.5).ceil().max(0.0) as usize).min(nz - 1);
            for a in 0..ax {
                let mut best = (NONE, far);
                for k in lo..=hi {
                    let dz = (z - col(k)).abs();
                    if dz >= best.1 {
                        continue;
                    }
                    let (c, dx) = self.near_x[a + ax * k];
                    let d = dx.max(dz);
                    if c != NONE && d < best.1 {
                        best = (c, d);
                    }
                }
                self.near_released[a + ax * b] = best.0;
            }
        }
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Columns along x and z.
    pub fn columns(&self) -> (usize, usize) {
        (self.nx, self.nz)
    }

    /// Whether column `(i, k)` (0-based) is released: no grid liquid, every particle SPH.
    pub fn is_released(&self, i: usize, k: usize) -> bool {
        self.drop[i + self.nx * k] == RELEASED
    }

    /// The drop of column `(i, k)` (0-based), in cells; a released column's is the deepest a
    /// held one may have plus one.
    pub fn drop_of(&self, i: usize, k: usize) -> usize {
        match self.drop[i + self.nx * k] {
            RELEASED => self.layout.max_drop + 1,
            m => m as usize,
        }
    }

    /// The limit of column `(i, k)` (0-based), metres; the floor for a released column.
    pub fn column_limit(&self, i: usize, k: usize) -> f32 {
        if self.is_released(i, k) {
            return self.layout.origin.y as f32;
        }
        self.layout.limit - self.drop_of(i, k) as f32 * self.cell
    }

    /// The node row (1-based grid row) of column `(i, k)` (0-based): its lowest prescribed
    /// cell; row 1 for a released column, all of whose cells are prescribed.
    pub fn node_row(&self, i: usize, k: usize) -> usize {
        if self.is_released(i, k) {
            return 1;
        }
        self.layout.row - self.drop_of(i, k)
    }

    /// The deepest drop of a held column now, in cells.
    pub fn deepest(&self) -> usize {
        self.deepest as usize
    }

    /// Held columns dropped below `l` now.
    pub fn dropped_columns(&self) -> usize {
        self.drop
            .iter()
            .filter(|&&m| m > 0 && m != RELEASED)
            .count()
    }

    /// Columns released now.
    pub fn released_columns(&self) -> usize {
        self.released
    }

    /// The columns dropped below `l` or released (every column for the thin band, whose limits
    /// all ride the surface): footprint `[x_min, z_min, x_max, z_max]` and limit (the floor for
    /// a released column), metres.
    pub fn dropped(&self) -> Vec<([f32; 4], f32)> {
        let all = self.layout.thickness.is_some();
        let mut out = Vec::new();
        for k in 0..self.nz {
            for i in 0..self.nx {
                if all || self.drop[i + self.nx * k] > 0 {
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

    /// The reach lattice's square holding `x`.
    #[inline(always)]
    fn square(&self, x: Vec3) -> usize {
        let at = |u: f32, n: usize| {
            ((u * self.inv_cell * SUB as f32).max(0.0) as usize).min(SUB * n - 1)
        };
        at(x.x - self.origin_x, self.nx) + SUB * self.nx * at(x.z - self.origin_z, self.nz)
    }

    /// The SPH/MIXA limit for a particle at `x`, metres: the lowest limit of the columns whose
    /// centre lies within `2h` of `x` on both horizontal axes (−∞ when one is released), and
    /// beside a released column no higher than `x`'s height plus its horizontal distance beyond
    /// that column's reach, so that the layers run sideways there.
    #[inline(always)]
    pub fn limit_at(&self, x: Vec3) -> f32 {
        if self.deepest == 0 && self.released == 0 {
            return self.layout.limit;
        }
        let q = self.square(x);
        let m = self.reach_drop[q];
        if m == RELEASED {
            return f32::NEG_INFINITY;
        }
        let limit = self.layout.limit - m as f32 * self.cell;
        match self.near_released[q] {
            NONE => limit,
            c => {
                let c = c as usize;
                let cx = self.origin_x + ((c % self.nx) as f32 + 0.5) * self.cell;
                let cz = self.origin_z + ((c / self.nx) as f32 + 0.5) * self.cell;
                let beyond = (x.x - cx).abs().max((x.z - cz).abs()) - self.reach * self.cell;
                limit.min(x.y + beyond.max(0.0))
            }
        }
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

    /// Applies the rules, `dt` seconds after the last call, to the surface heights
    /// `surface[i + nx·k]` (metres, [`super::surface::SurfaceHeights`]) and, for a band that
    /// follows the surface by its nodes (`[mixed.follow]`), the liquid fractions
    /// `fraction(i, k, row)` (0-based column, 1-based grid row, a prescribed cell of the column)
    /// of the last node update. The columns that changed are left in [`Band::changed`].
    ///
    /// Every layout first releases the columns that cannot be held under the surface, or stand
    /// beside a released one while the run gains energy, and takes back those the surface has
    /// covered again (see the module documentation). Then a held column moves by its layout's rule:
    /// - fixed (`limit`/`depth` alone): never;
    /// - following (`[mixed.follow]`): it drops one cell when the fraction at its nodes is below
    ///   `lower_below`; it rises one cell when the fraction at the cell above its nodes has stayed
    ///   at or above `raise_above` for `hold` seconds;
    /// - thin (`[mixed] thickness = t`), with `S` here the lowest surface over the column and its
    ///   eight neighbours: it drops as soon as its limit lies above `S − t`, at once to the first
    ///   cell under it, and rises one cell after its limit has lain more than a cell
    ///   below it for `hold` seconds: the limit stays between `S − t − cell` and `S − t` while the
    ///   surface rises less than a cell per `hold`, and never above `S − t`, so the nodes (`2h`
    ///   above the limit) stay at least `t − 2h` under it.
    ///
    /// Then every held column is lowered until it is at most one cell above any held neighbour,
    /// so the grid's top is a staircase of single steps.
    pub fn update(
        &mut self,
        dt: f32,
        read: Readings,
        fraction: impl Fn(usize, usize, usize) -> f32,
    ) {
        self.changed.clear();
        let (nx, nz) = (self.nx, self.nz);
        for k in 0..nz {
            for i in 0..nx {
                let c = i + nx * k;
                let (mut low, mut lowest) = (read.surface[c], read.surface[c]);
                for n in self.around(i, k) {
                    lowest = lowest.min(read.surface[n]);
                    if self.drop[n] == RELEASED {
                        low = low.min(read.surface[n]);
                    }
                }
                self.low[c] = low;
                self.lowest_around[c] = lowest;
            }
        }
        let lay = self.layout;
        let max = lay.max_drop as u8;
        // The deepest a held column's nodes may lie.
        let deepest_node = (lay.node_height() - lay.max_drop as f64 * lay.cell) as f32;
        let hold = lay.follow.map_or(0.0, |f| f.hold);
        for c in 0..self.drop.len() {
            let (i, k) = (c % nx, c / nx);
            let m = self.drop[c];
            let surface = self.low[c];
            let mut next = m;
            if m == RELEASED {
                if surface >= deepest_node + self.cell && self.calm_around(i, k, read.liquid_speed)
                {
                    self.held[c] += dt;
                    if self.held[c] >= RETAKE_HOLD {
                        next = max;
                    }
                } else {
                    self.held[c] = 0.0;
                }
            } else if surface < deepest_node || (read.energy_rising && self.beside_released(i, k)) {
                next = RELEASED;
            } else if let (Some(f), None) = (lay.follow, lay.thickness) {
                let j = lay.row - m as usize;
                if m < max && fraction(i, k, j) < f.lower_below {
                    next = m + 1;
                    self.held[c] = 0.0;
                } else if m > 0 && fraction(i, k, j + 1) >= f.raise_above {
                    self.held[c] += dt;
                    if self.held[c] >= f.hold {
                        next = m - 1;
                        self.held[c] = 0.0;
                    }
                } else {
                    self.held[c] = 0.0;
                }
            } else if let Some(t) = lay.thickness {
                // The drop, in cells, that puts the limit exactly `t` under the surface.
                let want = (lay.limit - (self.lowest_around[c] - t)) * self.inv_cell;
                if want > m as f32 && m < max {
                    // As deep as the surface asks at once: a neck that breaks under a raised
                    // blob drops the surface by several cells in a step.
                    next = want.ceil().min(max as f32) as u8;
                    self.held[c] = 0.0;
                } else if m > 0 && want < m as f32 - 1.0 {
                    self.held[c] += dt;
                    if self.held[c] >= hold {
                        next = m - 1;
                        self.held[c] = 0.0;
                    }
                } else {
                    self.held[c] = 0.0;
                }
            }
            self.next[c] = next;
        }
        self.settle();
    }

    /// Whether a column among `(i, k)`'s eight neighbours is released now.
    fn beside_released(&self, i: usize, k: usize) -> bool {
        self.around(i, k).any(|c| self.drop[c] == RELEASED)
    }

    /// Whether the liquid of `(i, k)` and its eight neighbours moves slower than the calm speed.
    fn calm_around(&self, i: usize, k: usize, speed: &[f32]) -> bool {
        self.around(i, k)
            .all(|c| speed[c] <= self.layout.calm_speed)
    }

    /// Column `(i, k)` and its (up to) eight neighbours.
    fn around(&self, i: usize, k: usize) -> impl Iterator<Item = usize> + '_ {
        let nx = self.nx;
        (k.saturating_sub(1)..=(k + 1).min(self.nz - 1)).flat_map(move |kk| {
            (i.saturating_sub(1)..=(i + 1).min(nx - 1)).map(move |ii| ii + nx * kk)
        })
    }

    /// Lowers the proposed drops until no held column is more than one cell above a held
    /// neighbour, then makes them the band's.
    fn settle(&mut self) {
        loop {
            let mut moved = false;
            for k in 0..self.nz {
                for i in 0..self.nx {
                    let c = i + self.nx * k;
                    if self.next[c] == RELEASED {
                        continue;
                    }
                    let mut need = self.next[c];
                    let mut see = |n: usize| {
                        if self.next[n] != RELEASED {
                            need = need.max(self.next[n].saturating_sub(1));
                        }
                    };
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
        let mut releases_moved = false;
        for c in 0..self.drop.len() {
            if self.next[c] != self.drop[c] {
                self.changed.push(c);
                releases_moved |= (self.next[c] == RELEASED) != (self.drop[c] == RELEASED);
                if self.next[c] > self.drop[c] || self.drop[c] == RELEASED {
                    self.held[c] = 0.0;
                }
                self.drop[c] = self.next[c];
            }
        }
        self.released = self.drop.iter().filter(|&&m| m == RELEASED).count();
        self.deepest = self
            .drop
            .iter()
            .copied()
            .filter(|&m| m != RELEASED)
            .max()
            .unwrap_or(0);
        if !self.changed.is_empty() {
            self.rebuild_reach(releases_moved);
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::scene::FollowParams;

    /// A surface well over every column's nodes, and liquid at rest.
    static DEEP: [f32; 36] = [0.27; 36];
    static STILL: [f32; 36] = [0.0; 36];

    fn deep() -> Readings<'static> {
        Readings {
            surface: &DEEP,
            liquid_speed: &STILL,
            energy_rising: false,
        }
    }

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
            calm_speed: 0.1,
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
            b.update(
                1e-3,
                deep(),
                |i, k, _| if (i, k) == (2, 2) { 0.3 } else { 1.0 },
            );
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
        b.update(
            1e-3,
            deep(),
            |i, k, _| if (i, k) == (2, 2) { 0.3 } else { 1.0 },
        );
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
            b.update(1e-3, deep(), |i, k, _| {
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
        b.update(1e-3, deep(), |_, _, _| 0.3);
        b.update(1e-3, deep(), |_, _, _| 0.3);
        assert_eq!(b.deepest(), 2);
        // Covered again: 0.01 s of hold at 4 ms a step rises on the third update.
        for n in 1..=2 {
            b.update(4e-3, deep(), |_, _, _| 1.0);
            assert_eq!(b.deepest(), 2, "update {n}");
        }
        b.update(4e-3, deep(), |_, _, _| 1.0);
        assert_eq!(b.deepest(), 1);
        assert_eq!(b.changed.len(), 36);
        // Covered but not enough above the nodes: holds at the drop it has.
        for _ in 0..10 {
            b.update(4e-3, deep(), |_, _, j| if j == 7 { 0.95 } else { 1.0 });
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
        b.update(1e-3, deep(), |_, _, _| 0.0);
        assert_eq!(b.deepest(), 0);
        assert_eq!(b.limit_at(centre(1, 1, 0.0)), 0.15);
    }

    /// Surface heights: `dry` columns at the floor, the others at 0.27 m.
    fn surface_with_dry(dry: &[(usize, usize)]) -> Vec<f32> {
        (0..36)
            .map(|c| {
                if dry.contains(&(c % 6, c / 6)) {
                    0.0
                } else {
                    0.27
                }
            })
            .collect()
    }

    /// A band of [`band`]`(3)` updated `updates` times over a pool with the columns `dry` dry,
    /// the liquid still and the run not gaining energy.
    fn dry_band(dry: &[(usize, usize)], updates: usize) -> Band {
        let mut b = band(3);
        let surface = surface_with_dry(dry);
        for _ in 0..updates {
            let read = Readings {
                surface: &surface,
                ..deep()
            };
            b.update(1e-3, read, |_, _, _| 1.0);
        }
        b
    }

    #[test]
    fn a_dry_column_is_released_and_its_neighbours_the_step_after_and_hold_no_grid() {
        let b = dry_band(&[(0, 0)], 1);
        assert_eq!(b.released_columns(), 1);
        assert!(b.is_released(0, 0));
        // Its neighbours' fluid would stand beside its prescribed cells, over no liquid.
        let b = dry_band(&[(0, 0)], 2);
        for k in 0..6 {
            for i in 0..6 {
                let released = i <= 1 && k <= 1;
                assert_eq!(b.is_released(i, k), released, "column ({i}, {k})");
            }
        }
        assert_eq!(b.released_columns(), 4);
        assert_eq!(
            b.node_row(1, 1),
            1,
            "every cell of a released column is prescribed"
        );
        // Over a released column, and within 2h of its centre beside it: SPH to the floor.
        assert_eq!(b.class_of(centre(1, 1, 0.001)), ParticleClass::Sph);
        assert_eq!(
            b.class_of(centre(1, 1, 0.001) + Vec3::new(0.9 * 0.024, 0.0, 0.0)),
            ParticleClass::Sph
        );
        // Held columns keep their limit where no released column is near.
        assert_eq!(b.limit_at(centre(5, 5, 0.05)), 0.15);
        assert_eq!(b.drop_of(5, 5), 0);
    }

    #[test]
    fn beside_a_released_column_the_layers_run_sideways() {
        let b = dry_band(&[(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (0, 5)], 2);
        // Columns 0 and 1 released along the x_min wall; column 2's centre lies at 0.0625 m.
        assert!(b.is_released(1, 3) && !b.is_released(2, 3));
        let (h, reach) = (0.012, 0.024);
        // Deep under the limit, by the distance beyond column 1's reach (centre 0.0375 m).
        let at = |beyond: f32| Vec3::new(0.0375 + reach + beyond, 0.02, 0.0875);
        assert_eq!(b.class_of(at(-0.001)), ParticleClass::Sph);
        assert_eq!(b.class_of(at(0.5 * 2.0 * h)), ParticleClass::MixA);
        assert!((b.beta(at(0.5 * 2.0 * h)) - 0.5).abs() < 1e-3);
        assert_eq!(b.class_of(at(1.5 * 2.0 * h)), ParticleClass::MixB);
        assert_eq!(b.class_of(at(2.5 * 2.0 * h)), ParticleClass::Mac);
        // Above the limit SPH whatever the distance.
        assert_eq!(
            b.class_of(Vec3::new(0.14, 0.151, 0.0875)),
            ParticleClass::Sph
        );
    }

    #[test]
    fn a_released_column_leaves_its_neighbours_drops_alone() {
        let b = dry_band(&[(0, 0)], 2);
        // No staircase down to a released column: its neighbours at (2, 0) hold at l.
        assert_eq!(b.drop_of(2, 0), 0);
        assert_eq!(b.deepest(), 0);
        assert_eq!(b.dropped_columns(), 0);
    }

    #[test]
    fn while_the_run_gains_energy_the_columns_beside_a_released_one_are_released_a_ring_a_step() {
        let mut b = band(3);
        let surface = surface_with_dry(&[(0, 0)]);
        let step = |b: &mut Band, energy_rising: bool| {
            let read = Readings {
                surface: &surface,
                energy_rising,
                ..deep()
            };
            b.update(1e-3, read, |_, _, _| 1.0);
        };
        step(&mut b, false);
        step(&mut b, false);
        assert_eq!(b.released_columns(), 4);
        step(&mut b, false);
        assert_eq!(b.released_columns(), 4, "no gain, no more");
        // Gaining: the ring beside the released 2 × 2 goes, then the next.
        step(&mut b, true);
        assert_eq!(b.released_columns(), 9);
        step(&mut b, true);
        assert_eq!(b.released_columns(), 16);
        assert!(!b.is_released(4, 4));
    }

    #[test]
    fn a_released_column_is_taken_back_at_its_deepest_limit_once_covered_and_calm_for_the_hold() {
        let mut b = band(3);
        let dry = surface_with_dry(&[(3, 3)]);
        b.update(
            1e-3,
            Readings {
                surface: &dry,
                ..deep()
            },
            |_, _, _| 1.0,
        );
        assert!(b.is_released(3, 3));
        // Covered again, but the liquid around is fast: it stays released.
        let fast = [0.5f32; 36];
        for _ in 0..100 {
            b.update(
                1e-3,
                Readings {
                    liquid_speed: &fast,
                    ..deep()
                },
                |_, _, _| 1.0,
            );
        }
        assert!(b.is_released(3, 3));
        // Covered and calm: taken back after RETAKE_HOLD, at the deepest drop.
        let steps = (RETAKE_HOLD / 1e-3).round() as usize;
        for _ in 0..steps * 4 / 5 {
            b.update(1e-3, deep(), |_, _, _| 1.0);
        }
        assert!(b.is_released(3, 3), "before the hold");
        for _ in 0..steps * 2 / 5 {
            b.update(1e-3, deep(), |_, _, _| 1.0);
        }
        assert!(!b.is_released(3, 3), "after the hold");
        assert_eq!(b.drop_of(3, 3), 3);
        assert_eq!(b.released_columns(), 0);
    }

    #[test]
    fn a_fixed_limit_is_released_where_the_surface_leaves_its_nodes_and_taken_back_at_l() {
        let mut b = Band::new(Layout {
            follow: None,
            ..*band(0).layout()
        });
        // Node row 7 at 0.1625 m: a surface just under it releases the columns.
        let low = [0.1624f32; 36];
        b.update(
            1e-3,
            Readings {
                surface: &low,
                ..deep()
            },
            |_, _, _| 1.0,
        );
        assert_eq!(b.released_columns(), 36);
        assert_eq!(b.limit_at(centre(2, 2, 0.05)), f32::NEG_INFINITY);
        // A cell over the nodes for the hold: back at l.
        let high = [0.1625f32 + 0.0251; 36];
        for _ in 0..(1.2 * RETAKE_HOLD / 1e-3).round() as usize {
            b.update(
                1e-3,
                Readings {
                    surface: &high,
                    ..deep()
                },
                |_, _, _| 1.0,
            );
        }
        assert_eq!(b.released_columns(), 0);
        assert_eq!(b.limit_at(centre(2, 2, 0.05)), 0.15);
    }

    #[test]
    fn the_sideways_depth_is_the_distance_beyond_the_nearest_released_reach_within_a_square() {
        // Three dry columns, scattered, released.
        let b = dry_band(&[(0, 5), (5, 0), (2, 3)], 1);
        let (cell, reach, y) = (0.025f32, 0.024f32, 0.02f32);
        let n = 240;
        for kz in 0..n {
            for kx in 0..n {
                let x = Vec3::new(
                    (kx as f32 + 0.5) / n as f32 * 0.15,
                    y,
                    (kz as f32 + 0.5) / n as f32 * 0.15,
                );
                let beyond = (0..36)
                    .filter(|&c| b.is_released(c % 6, c / 6))
                    .map(|c| {
                        let cx = ((c % 6) as f32 + 0.5) * cell;
                        let cz = ((c / 6) as f32 + 0.5) * cell;
                        (x.x - cx).abs().max((x.z - cz).abs()) - reach
                    })
                    .fold(f32::INFINITY, f32::min);
                let got = b.limit_at(x);
                if beyond < -cell / SUB as f32 {
                    assert_eq!(got, f32::NEG_INFINITY, "{x:?} within reach");
                } else if beyond > cell / SUB as f32 && beyond < 0.05 {
                    let want = 0.15f32.min(y + beyond);
                    assert!(
                        (got - want).abs() <= cell / SUB as f32 + 1e-6,
                        "{x:?}: limit {got}, the distance beyond the reach gives {want}"
                    );
                }
            }
        }
    }
}
