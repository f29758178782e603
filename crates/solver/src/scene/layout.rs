//! Where the layers and the shortened MAC mesh sit (figure 3 of the paper), derived once from
//! the scene and checked before any step runs.
//!
//! From the surface down, by height `y`:
//! - SPH: `y ≥ l`;
//! - MIXA: `l − 2h ≤ y < l`;
//! - MIXB: `l − 4h ≤ y < l − 2h`;
//! - MAC: `y < l − 4h`.
//!
//! The MAC mesh spans the container's floor and side walls and stops at the top of row
//! `j + 1` (rows counted from 1 at the floor). Rows `j` and `j + 1` are prescribed (eq. 9): the
//! centres of row `j` are the fixed nodes that take `u, v, w, p` from SPH interpolation. The paper
//! asks that every particle within `2h` of a node be SPH-treated (SPH or MIXA); here row `j` is
//! the lowest row whose centre is at least `2h` above `l`, so the nodes see pure SPH particles
//! only. The stricter choice keeps the MIXA particles, whose velocity is blended towards the
//! grid's, out of the values the grid is given. The grid takes the interface's normal velocity
//! at the centres of row `j`'s lower faces, half a cell under the nodes ([`crate::coupling::nodes`]); their
//! supports may reach up to half a cell further down, into the top of MIXA, where the kernel's
//! weights are smallest. Why the nodes and not the faces, and why not nearer `l`: docs/model.md
//! (Nodes).
//! Rows below `j` are fluid and hold the MAC bulk, the MIXB and MIXA bands and the bottom of the
//! SPH band. This is the layout of every column while the band is flat; a band that follows the
//! surface ([`crate::coupling::band`]) shifts a column's limit, bands and node row down together, whole
//! cells at a time, so the same rules hold column by column.

use glam::{DVec3, Vec3};

use crate::observe::Layers;
use crate::particles::ParticleClass;
use crate::scene::{FollowParams, Mode, SceneSpec};
use crate::solid::Declared;

/// How far, in cells, a node row's centre may fall short of `2h` above the limit and still count
/// as that high: above single precision's rounding of a height of a few metres (about 10⁻⁵ of a
/// 0.02 m cell), far below any difference a scene gives on purpose (2 µm at 0.02 m).
const ROW_SLACK: f64 = 1e-4;

/// The layer heights and the mesh of a mixed run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    /// Initial free surface: the top of the highest box block standing on the floor, metres.
    pub surface: f32,
    /// The SPH/MIXA limit `l`, metres.
    pub limit: f32,
    /// Smoothing length `h`, metres (the bands are `2h` high).
    pub h: f32,
    /// MAC cell edge, metres.
    pub cell: f64,
    /// Lower corner of the mesh (the container's), metres.
    pub origin: DVec3,
    /// Interior cells of the mesh, `[nx, j + 1, nz]`.
    pub dims: [usize; 3],
    /// The prescribed row `j` (1-based; row `j + 1` is prescribed too) of a column at `l`.
    pub row: usize,
    /// How the band follows the surface (`[mixed.follow]`), if it does.
    pub follow: Option<FollowParams>,
    /// How many whole cells a column's limit may drop below `l` (0 without `follow`).
    pub max_drop: usize,
    /// The thin band (`[mixed] thickness`): every column's limit this far under its own free
    /// surface, metres. `l` is then the highest limit a column may rise to.
    pub thickness: Option<f32>,
    /// The drop every column starts at, in cells (0 but for the thin band).
    pub start_drop: usize,
    /// Below this speed the liquid is calm enough for the grid to take a released column back,
    /// m/s ([`crate::coupling::band`], `[mixed] calm_speed`).
    pub calm_speed: f32,
}

/// A scene whose mixed layout cannot be built: the field at fault and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutError {
    /// Dotted field path in the scene file, e.g. `mixed.depth`.
    pub field: String,
    pub message: String,
}

fn fail<T>(field: &str, message: String) -> Result<T, LayoutError> {
    Err(LayoutError {
        field: field.to_string(),
        message,
    })
}

/// The initial free surface: the top of the highest `box` block whose bottom lies on the
/// container's floor (within half a particle spacing). `None` without such a block.
pub fn initial_surface(spec: &SceneSpec) -> Option<f32> {
    let floor = spec.container.min[1];
    let s = spec.particles.spacing;
    spec.blocks
        .iter()
        .filter_map(|b| b.box_.as_ref())
        .filter(|bx| bx.min[1] <= floor + 0.5 * s)
        .map(|bx| bx.max[1])
        .reduce(f32::max)
}

/// Whether `n` is within 10⁻³ of a whole number (and at least 1).
fn whole(n: f64) -> Option<usize> {
    let r = n.round();
    ((n - r).abs() <= 1e-3 * r.max(1.0) && r >= 1.0).then_some(r as usize)
}

/// The MAC cell edge of a mixed run: `[mac] cell_size`, or else the edge closest to 2.5 particle
/// spacings, between 2 and 3, that divides the container's `x` and `z` sides into whole cells.
pub fn mixed_cell_size(spec: &SceneSpec) -> Result<f64, LayoutError> {
    let c = spec.container.aabb();
    let (lx, lz) = (c.size().x as f64, c.size().z as f64);
    let s = spec.particles.spacing as f64;
    if let Some(cell) = spec.mac.cell_size {
        if whole(lx / cell).is_none() || whole(lz / cell).is_none() {
            return fail(
                "mac.cell_size",
                format!(
                    "{cell} m does not divide the container's x and z sides ({lx} m, {lz} m) \
                     into whole cells; the MAC mesh must meet the side walls"
                ),
            );
        }
        return Ok(cell);
    }
    let lo = (lx / (3.0 * s)).ceil().max(1.0) as usize;
    let hi = (lx / (2.0 * s)).floor() as usize;
    let best = (lo..=hi.max(lo))
        .map(|n| lx / n as f64)
        .filter(|&cell| {
            cell >= 2.0 * s - 1e-9 && cell <= 3.0 * s + 1e-9 && whole(lz / cell).is_some()
        })
        .min_by(|a, b| (a - 2.5 * s).abs().total_cmp(&(b - 2.5 * s).abs()));
    if let Some(cell) = best {
        return Ok(cell);
    }
    fail(
        "mac.cell_size",
        format!(
            "no cell edge between 2 and 3 particle spacings ({} m, {} m) divides the container's \
             x and z sides ({lx} m, {lz} m); give `[mac] cell_size`",
            2.0 * s,
            3.0 * s
        ),
    )
}

impl Layout {
    /// The layout of `spec` in mixed mode, or the field that prevents it.
    pub fn from_spec(spec: &SceneSpec) -> Result<Layout, LayoutError> {
        let Some(mixed) = &spec.mixed else {
            return fail(
                "mode",
                "mode \"mixed\" needs a `[mixed]` table giving the SPH/MIXA limit: \
                 `limit = <height, m>` or `depth = <metres below the initial free surface>`"
                    .into(),
            );
        };
        let Some(surface) = initial_surface(spec) else {
            return fail(
                "mixed",
                "the mixed model needs liquid at rest on the floor (a `box` block standing on \
                 the container's floor): its top is the initial free surface under which the MAC \
                 bulk lies"
                    .into(),
            );
        };
        if let Some(t) = mixed.thickness {
            return Self::thin(spec, surface, t);
        }
        let (limit, field) = match (mixed.limit, mixed.depth) {
            (Some(_), Some(_)) => {
                return fail(
                    "mixed.depth",
                    "give either `limit` or `depth`, not both".into(),
                )
            }
            (None, None) => {
                return fail(
                    "mixed",
                    "give the SPH/MIXA limit: `limit = <height, m>` or `depth = <metres below \
                     the initial free surface>`"
                        .into(),
                )
            }
            (Some(l), None) => (l, "mixed.limit"),
            (None, Some(d)) => {
                if !(d.is_finite() && d > 0.0) {
                    return fail(
                        "mixed.depth",
                        format!("must be a positive depth in metres, got {d}"),
                    );
                }
                (surface - d, "mixed.depth")
            }
        };
        if !limit.is_finite() {
            return fail(field, format!("the limit must be finite, got {limit}"));
        }
        let h = spec.particles.h();
        let cell = mixed_cell_size(spec)?;
        let c = spec.container.aabb();
        let floor = c.min.y;
        if limit >= surface {
            return fail(
                field,
                format!(
                    "the SPH/MIXA limit l = {limit} m must lie below the initial free surface \
                     ({surface} m)"
                ),
            );
        }
        if limit - 4.0 * h <= floor {
            return fail(
                field,
                format!(
                    "the limit l = {limit} m leaves no room for the MIXA and MIXB bands (4h = {} m) \
                     above the floor ({floor} m): raise it above {} m",
                    4.0 * h,
                    floor + 4.0 * h
                ),
            );
        }
        check_cell(cell, h)?;
        // Row j: the lowest whose centre is at least 2h above l, so that a node's kernel holds
        // pure SPH particles only (see the module documentation). A centre that lies 2h above
        // l but for the rounding of `l` and `h` in single precision counts as at least 2h
        // above it (`ROW_SLACK`), or the nodes of a limit a whole number of cells under the
        // surface would sit a needless row nearer it.
        let rel = (limit + 2.0 * h - floor) as f64 / cell;
        let row = ((rel + 0.5 - ROW_SLACK).ceil() as usize).max(2);
        let node = floor as f64 + (row as f64 - 0.5) * cell;
        if node + 2.0 * h as f64 > surface as f64 + 1e-6 {
            return fail(
                field,
                format!(
                    "the mesh's nodes (row {row} at y = {node:.4} m, the lowest cell centres 2h \
                     above the limit) need 2h = {} m of liquid above them for the SPH \
                     interpolation (eq. 9), but the surface is at {surface} m: lower the limit \
                     to at most {:.4} m (or use a smaller `mac.cell_size`)",
                    2.0 * h,
                    limit as f64 - (node + 2.0 * h as f64 - surface as f64)
                ),
            );
        }
        let height = (row + 1) as f64 * cell;
        if height > c.size().y as f64 + 1e-6 {
            return fail(
                field,
                format!(
                    "the MAC mesh ({} rows of {cell} m) would be taller than the container",
                    row + 1
                ),
            );
        }
        let max_drop = match &mixed.follow {
            None => 0,
            Some(f) => follow_drop(f, limit, h, cell, floor, row)?,
        };
        let [nx, nz] = columns(&c, cell);
        Ok(Layout {
            surface,
            limit,
            h,
            cell,
            origin: c.min.as_dvec3(),
            dims: [nx, row + 1, nz],
            row,
            follow: mixed.follow,
            max_drop,
            thickness: None,
            start_drop: 0,
            calm_speed: calm_speed(spec, surface)?,
        })
    }

    /// The thin band's layout: the node rows of every column exactly `2h` above its limit, the
    /// columns starting at the lowest node row whose limit leaves at least `thickness` of liquid
    /// above it, with room above that row for the limit to rise by about `thickness` (as far as
    /// the container allows) and room below it down to the floor.
    fn thin(spec: &SceneSpec, surface: f32, t: f32) -> Result<Layout, LayoutError> {
        let mixed = spec.mixed.as_ref().expect("a mixed table");
        let field = "mixed.thickness";
        if mixed.limit.is_some() || mixed.depth.is_some() {
            return fail(
                field,
                "give `thickness` (the band rides the surface) or `limit`/`depth` (it is fixed), \
                 not both"
                    .into(),
            );
        }
        if mixed.follow.is_some() {
            return fail(
                field,
                "`thickness` makes the band follow the surface everywhere: drop `[mixed.follow]`"
                    .into(),
            );
        }
        let h = spec.particles.h();
        if !(t.is_finite() && t >= 3.0 * h * (1.0 - 1e-4)) {
            return fail(
                field,
                format!(
                    "must be at least 3h = {} m (the nodes 2h above the limit and h under the \
                     surface), got {t}",
                    3.0 * h
                ),
            );
        }
        let cell = mixed_cell_size(spec)?;
        check_cell(cell, h)?;
        let c = spec.container.aabb();
        let floor = c.min.y as f64;
        let two_h = 2.0 * h as f64;
        // Node row j has its centre at floor + (j − ½)·cell and its limit 2h under that.
        let centre = |j: usize| floor + (j as f64 - 0.5) * cell;
        let start = ((surface as f64 - t as f64 + two_h - floor) / cell + 0.5 + ROW_SLACK).floor();
        let lowest_ok = |j: usize| j >= 2 && centre(j) - 3.0 * two_h > floor;
        if start < 0.0 || !lowest_ok(start as usize) {
            return fail(
                field,
                format!(
                    "{t} m under the surface ({surface} m) leaves no room for the MIXA and MIXB \
                     bands (4h = {} m) and a row of grid above the floor ({floor} m)",
                    2.0 * two_h
                ),
            );
        }
        let start = start as usize;
        let rows_fit = ((c.size().y as f64 / cell) + 1e-6).floor() as usize;
        // Row j + 1 is prescribed too: the top node row is at most rows_fit − 1.
        let rise = ((t as f64 / cell).round() as usize).max(1);
        let row = (start + rise).min(rows_fit.saturating_sub(1));
        if row < start {
            return fail(
                field,
                format!(
                    "the MAC mesh ({} rows of {cell} m) would be taller than the container",
                    start + 1
                ),
            );
        }
        let limit = (centre(row) - two_h) as f32;
        let max_drop = deepest_drop(limit, h, cell, floor as f32, row);
        let [nx, nz] = columns(&c, cell);
        Ok(Layout {
            surface,
            limit,
            h,
            cell,
            origin: c.min.as_dvec3(),
            dims: [nx, row + 1, nz],
            row,
            follow: Some(FollowParams {
                max_drop: None,
                ..FollowParams::thin()
            }),
            max_drop,
            thickness: Some(t),
            start_drop: (row - start).min(max_drop),
            calm_speed: calm_speed(spec, surface)?,
        })
    }

    /// The class of a particle at height `y` under the SPH/MIXA limit `limit` (`l`, or a
    /// column's own limit when the band follows the surface).
    #[inline(always)]
    pub fn class_under(&self, y: f32, limit: f32) -> ParticleClass {
        if y >= limit {
            ParticleClass::Sph
        } else if y >= limit - 2.0 * self.h {
            ParticleClass::MixA
        } else if y >= limit - 4.0 * self.h {
            ParticleClass::MixB
        } else {
            ParticleClass::Mac
        }
    }

    /// The MIXA blend weight `β = (limit − y)/(2h)`, clamped to `[0, 1]` (eq. 11).
    #[inline(always)]
    pub fn beta_under(&self, y: f32, limit: f32) -> f32 {
        ((limit - y) / (2.0 * self.h)).clamp(0.0, 1.0)
    }

    /// Height of the node row `j` (the lowest prescribed row's centres), metres.
    pub fn node_height(&self) -> f64 {
        self.origin.y + (self.row as f64 - 0.5) * self.cell
    }

    /// The layer boundaries and the mesh's box, for frames.
    pub fn layers(&self) -> Layers {
        let n = DVec3::new(
            self.dims[0] as f64,
            self.dims[1] as f64,
            self.dims[2] as f64,
        );
        Layers {
            sph_mixa: self.limit,
            mixa_mixb: self.limit - 2.0 * self.h,
            mixb_mac: self.limit - 4.0 * self.h,
            grid_bounds: crate::geometry::Aabb::new(
                self.origin.as_vec3(),
                (self.origin + n * self.cell).as_vec3(),
            ),
            dropped: Vec::new(),
        }
    }
}

/// The fraction of `sqrt(2 g H)` under which the liquid counts as calm by default.
pub const CALM_FRACTION: f32 = 0.1;

/// `[mixed] calm_speed`, or its default `CALM_FRACTION·sqrt(2 g H)` (`g` the declared gravity's
/// magnitude, 9.81 m/s² without one; `H` the initial surface's height above the floor).
fn calm_speed(spec: &SceneSpec, surface: f32) -> Result<f32, LayoutError> {
    let given = spec.mixed.as_ref().and_then(|m| m.calm_speed);
    if let Some(v) = given {
        if !(v.is_finite() && v > 0.0) {
            return fail(
                "mixed.calm_speed",
                format!("must be a positive speed in m/s, got {v}"),
            );
        }
        return Ok(v);
    }
    let g = spec
        .effects
        .gravity
        .as_ref()
        .map_or(9.81, |g| Vec3::from(g.acceleration).length())
        .max(f32::MIN_POSITIVE);
    let height = (surface - spec.container.min[1]).max(0.0);
    Ok(CALM_FRACTION * (2.0 * g * height).sqrt())
}

/// The MAC cell must fit in the MIXB band: larger than `4h`, the band would reach into the
/// prescribed rows.
fn check_cell(cell: f64, h: f32) -> Result<(), LayoutError> {
    if cell > 4.0 * h as f64 + 1e-9 {
        return fail(
            "mac.cell_size",
            format!(
                "{cell} m is larger than 4h = {} m: the MIXB band would reach into the \
                 prescribed rows",
                4.0 * h
            ),
        );
    }
    Ok(())
}

/// The mesh's columns along x and z (the cell divides both sides, checked before).
fn columns(c: &crate::geometry::Aabb, cell: f64) -> [usize; 2] {
    [
        whole(c.size().x as f64 / cell).unwrap_or(1),
        whole(c.size().z as f64 / cell).unwrap_or(1),
    ]
}

/// How many whole cells a column may drop under the limit `limit` of node row `row`: the lowest
/// limit must leave the MIXA and MIXB bands above the floor, and the lowest node row at least
/// one fluid row under it.
fn deepest_drop(limit: f32, h: f32, cell: f64, floor: f32, row: usize) -> usize {
    let room = ((limit - 4.0 * h - floor) as f64 / cell - 1e-6)
        .floor()
        .max(0.0) as usize;
    room.min(row.saturating_sub(2))
}

/// Checks `[mixed.follow]` against the layout and returns how many whole cells a column may
/// drop.
fn follow_drop(
    f: &FollowParams,
    limit: f32,
    h: f32,
    cell: f64,
    floor: f32,
    row: usize,
) -> Result<usize, LayoutError> {
    let field = |name: &str| format!("mixed.follow.{name}");
    if !(f.lower_below.is_finite() && f.lower_below > 0.0 && f.lower_below < 1.0) {
        return fail(
            &field("lower_below"),
            format!(
                "must be a liquid fraction between 0 and 1 (exclusive), got {}",
                f.lower_below
            ),
        );
    }
    if !(f.raise_above.is_finite() && f.raise_above > f.lower_below && f.raise_above <= 1.2) {
        return fail(
            &field("raise_above"),
            format!(
                "must lie above `lower_below` ({}) and at most 1.2, got {}: a column would \
                 drop and rise again at once",
                f.lower_below, f.raise_above
            ),
        );
    }
    if !(f.hold.is_finite() && (0.0..=1e3).contains(&f.hold)) {
        return fail(
            &field("hold"),
            format!(
                "must be a time in seconds between 0 and 1000, got {}",
                f.hold
            ),
        );
    }
    let fit = deepest_drop(limit, h, cell, floor, row);
    // Without `max_drop`, as far as fits: at a coarse resolution that may be nothing, and the
    // band stays at `l` (`macsph check` says so).
    let Some(max_drop) = f.max_drop else {
        return Ok(fit);
    };
    if !(max_drop.is_finite() && max_drop > 0.0) {
        return fail(
            &field("max_drop"),
            format!("must be a positive depth in metres, got {max_drop}"),
        );
    }
    let cells = (max_drop as f64 / cell + 1e-6).floor() as usize;
    if cells == 0 {
        return fail(
            &field("max_drop"),
            format!(
                "{max_drop} m is less than one MAC cell ({cell} m): the band follows the surface \
                 in whole cells"
            ),
        );
    }
    if cells > fit {
        return fail(
            &field("max_drop"),
            format!(
                "{max_drop} m ({cells} cells) would take the lowest limit's bands or nodes to the \
                 floor; at most {} m ({fit} cells) fits under l = {limit} m",
                fit as f64 * cell
            ),
        );
    }
    Ok(cells)
}

/// Checks the mode-specific requirements of a scene: `mac` (closed, completely filled domain;
/// whole cells) and `mixed` (the layout). Returns the field at fault.
pub fn check_mode(spec: &SceneSpec, solids: &[Declared]) -> Result<(), LayoutError> {
    match spec.mode {
        Mode::Sph => Ok(()),
        Mode::Mixed => Layout::from_spec(spec).map(|_| ()),
        Mode::Mac => check_filled(spec, solids),
    }
}

/// `mode = "mac"` runs closed, completely filled domains (no free surface): every point of the
/// particle lattice in the container's fluid region must lie in a block, and the cell edge must
/// divide the container into whole cells (so markers and walls meet the mesh).
fn check_filled(spec: &SceneSpec, solids: &[Declared]) -> Result<(), LayoutError> {
    let c = spec.container.aabb();
    let size = c.size();
    let cell = spec
        .mac
        .cell_size
        .unwrap_or(size.min_element() as f64 / 32.0);
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        if whole(size[a] as f64 / cell).is_none() {
            return fail(
                "mac.cell_size",
                format!(
                    "cell edge {cell} m does not divide the container's {name} side ({} m) into \
                     whole cells; mode \"mac\" needs the mesh to fill the container",
                    size[a]
                ),
            );
        }
    }
    let s = spec.particles.spacing;
    let n = (size / s).round().as_ivec3().max(glam::IVec3::ONE);
    let blocks: Vec<_> = spec
        .blocks
        .iter()
        .map(|b| (b.box_.map(|bx| bx.aabb()), b.sphere))
        .collect();
    let mut empty = 0usize;
    let mut total = 0usize;
    let mut first = None;
    for kz in 0..n.z {
        for ky in 0..n.y {
            for kx in 0..n.x {
                let x = c.min + (Vec3::new(kx as f32, ky as f32, kz as f32) + 0.5) * s;
                if solids.iter().any(|so| so.shape.contains(x)) {
                    continue;
                }
                total += 1;
                let filled = blocks.iter().any(|(bx, sp)| match (bx, sp) {
                    (Some(bx), _) => bx.contains(x),
                    (None, Some(sp)) => (x - Vec3::from(sp.center)).length() <= sp.radius,
                    _ => false,
                });
                if !filled {
                    empty += 1;
                    first.get_or_insert(x);
                }
            }
        }
    }
    if empty > 0 {
        return fail(
            "mode",
            format!(
                "mode \"mac\" is for closed, completely filled domains (no free surface), but \
                 {empty} of {total} lattice points of the container lie in no block (the first at \
                 {:?}); make the blocks fill the container",
                first.map(|p| p.to_array()).unwrap_or_default()
            ),
        );
    }
    Ok(())
}
