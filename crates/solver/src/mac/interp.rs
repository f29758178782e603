//! Interpolation of the staggered fields and marker particles.

use super::{CellKind, MacGrid};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// Cell and weight along one axis for the index-space coordinate `f` of an axis with `n`
/// interior cells: `f` clamped to `[0, n + 1]`, its floor (at most `n`) and the remainder.
/// A NaN coordinate gives cell 0, weight 0.
#[inline(always)]
pub(crate) fn axis_cell(f: f64, n: usize) -> (usize, f64) {
    // `max` and `min` rather than `clamp`: no assertion on the bounds, and `max` maps NaN to 0.
    let x = f.max(0.0).min((n + 1) as f64);
    // `x ≥ 0`: the cast is the floor (without the libm call `floor` is on baseline x86-64);
    // through `i64`, the plain conversion instruction.
    let i = (x as i64 as usize).min(n);
    (i, x - i as f64)
}

/// Trilinear interpolation of a cell-sized field (ghost layer included, `(n0+2)·(n1+2)·(n2+2)`
/// values, strides `1, s1, s2`) from cell `(i, j, k)` with weights `(tx, ty, tz)`.
///
/// # Safety
/// `field` holds `s2·(n2 + 2)` values, `s1 = n0 + 2`, `s2 = s1·(n1 + 2)`, and each index is at
/// most its axis's `n` (as [`axis_cell`] gives): the farthest value read, `c + 1 + s1 + s2`, is
/// then at most `(n0 + 1) + s1·(n1 + 1) + s2·(n2 + 1) = len − 1`.
#[inline(always)]
pub(crate) unsafe fn trilinear_cells(
    field: &[f64],
    (s1, s2): (usize, usize),
    (i, tx): (usize, f64),
    (j, ty): (usize, f64),
    (k, tz): (usize, f64),
) -> f64 {
    let c = i + s1 * j + s2 * k;
    debug_assert!(
        c + 1 + s1 + s2 < field.len(),
        "interpolation cell out of the field"
    );
    // SAFETY: every index below is at most `c + 1 + s1 + s2`, in bounds by the contract.
    let at = |m: usize| unsafe { *field.get_unchecked(m) };
    let lx = |m: usize| at(m) + tx * (at(m + 1) - at(m));
    let y0 = lx(c) + ty * (lx(c + s1) - lx(c));
    let y1 = lx(c + s2) + ty * (lx(c + s2 + s1) - lx(c + s2));
    y0 + tz * (y1 - y0)
}

impl MacGrid {
    /// Trilinear interpolation of a cell-sized field at index-space coordinate `f` (cell or face
    /// `(i, j, k)` sits at `f = (i, j, k)`), clamped to the array.
    #[inline]
    fn trilinear(&self, field: &[f64], f: DVec3) -> f64 {
        let n = self.n;
        debug_assert_eq!(field.len(), self.kind.len(), "not a cell-sized field");
        // SAFETY: the callers pass `self.p` or `self.vel[a]`, allocated cell-sized with the grid
        // and only ever lent out as slices (never resized); the grid's strides; `axis_cell`
        // indices.
        unsafe {
            trilinear_cells(
                field,
                (self.s[1], self.s[2]),
                axis_cell(f.x, n[0]),
                axis_cell(f.y, n[1]),
                axis_cell(f.z, n[2]),
            )
        }
    }

    /// Velocity at `x` (m), m/s: each component interpolated trilinearly from its own faces,
    /// ghost faces included, so the wall condition holds at the walls (a no-slip wall gives its
    /// own velocity). Points outside the grid are clamped to its ghost layer.
    pub fn velocity_at(&self, x: DVec3) -> DVec3 {
        let r = (x - self.origin) * self.inv_h();
        let mut v = DVec3::ZERO;
        for a in 0..3 {
            let mut f = r + DVec3::splat(0.5);
            f[a] = r[a];
            v[a] = self.trilinear(&self.vel[a], f);
        }
        v
    }

    /// Kinematic pressure `p/ρ` at `x` (m), m²/s², trilinear from the cell centres; next to walls
    /// the solid cells hold the hydrostatic extrapolation of their fluid neighbours.
    pub fn pressure_at(&self, x: DVec3) -> f64 {
        let r = (x - self.origin) * self.inv_h();
        self.trilinear(&self.p, r + DVec3::splat(0.5))
    }

    /// Markers on a regular `per_axis³` sub-lattice of every fluid cell (cell-centred within the
    /// cell), in cell index order: a deterministic seeding of the MAC-class particles.
    pub fn seed_markers(&self, per_axis: usize) -> Vec<Vec3> {
        let m = per_axis.max(1);
        let mut out = Vec::new();
        for k in 1..=self.n[2] {
            for j in 1..=self.n[1] {
                for i in 1..=self.n[0] {
                    if self.kind[self.index(i, j, k)] != CellKind::Fluid {
                        continue;
                    }
                    let lo = self.origin
                        + self.h * DVec3::new(i as f64 - 1.0, j as f64 - 1.0, k as f64 - 1.0);
                    for c in 0..m {
                        for b in 0..m {
                            for a in 0..m {
                                let f = (DVec3::new(a as f64, b as f64, c as f64) + 0.5) / m as f64;
                                out.push((lo + self.h * f).as_vec3());
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// Whether `x` lies in a non-solid interior cell (fluid or prescribed).
    pub fn is_open(&self, x: DVec3) -> bool {
        match self.cell_of(x) {
            Some([i, j, k]) => self.kind[self.index(i, j, k)] != CellKind::Solid,
            None => false,
        }
    }

    /// Moves marker particles by `dt` (s) through the current velocity field.
    ///
    /// Second order in time (explicit midpoint, RK2), substepped so that no substep moves more
    /// than about one cell. Markers never enter a solid cell nor leave the grid: a substep whose
    /// end lies in a solid cell is retried axis by axis (x, then y, then z), each axis either
    /// taking its full move or being clamped to `10⁻³·h` inside the marker's current cell, so a
    /// marker slides along a wall instead of crossing it. Markers may enter prescribed cells (the
    /// interface rows of the mixed model, where the coupling takes over). A marker that starts in
    /// a solid cell or outside the grid is left where it is. Positions are `f32`: a result that
    /// rounds into a wall is pulled `10⁻³·h` inside its cell, and if even that fails the marker
    /// keeps its old position.
    pub fn advect_markers(&self, x: &mut [Vec3], dt: f64) {
        x.par_iter_mut().for_each(|m| {
            let x0 = m.as_dvec3();
            if !self.is_open(x0) {
                return;
            }
            let v0 = self.velocity_at(x0);
            let reach = (v0.abs().max_element() * dt / self.h).max(0.0);
            let nsub = if reach.is_finite() {
                (reach.ceil() as usize).clamp(1, 64)
            } else {
                1
            };
            let sdt = dt / nsub as f64;
            let mut cur = x0;
            for _ in 0..nsub {
                let v1 = self.velocity_at(cur);
                let v2 = self.velocity_at(cur + 0.5 * sdt * v1);
                let target = cur + sdt * v2;
                if !target.is_finite() {
                    break;
                }
                cur = if self.is_open(target) {
                    target
                } else {
                    self.slide(cur, target)
                };
            }
            let mut out = cur.as_vec3();
            if !self.is_open(out.as_dvec3()) {
                // Single-precision rounding put a marker hugging a wall across it: pull it
                // 10⁻³·h inside its cell.
                if let Some(c) = self.cell_of(cur) {
                    let eps = 1e-3 * self.h;
                    for a in 0..3 {
                        let lo = self.origin[a] + (c[a] as f64 - 1.0) * self.h;
                        cur[a] = cur[a].clamp(lo + eps, lo + self.h - eps);
                        out = cur.as_vec3();
                        if self.is_open(out.as_dvec3()) {
                            break;
                        }
                    }
                }
            }
            if self.is_open(out.as_dvec3()) {
                *m = out;
            }
        });
    }

    /// From open `from` towards `to`: per axis, the full move if it ends in an open cell, else
    /// the move clamped inside the current cell.
    fn slide(&self, from: DVec3, to: DVec3) -> DVec3 {
        let eps = 1e-3 * self.h;
        let mut cur = from;
        for a in 0..3 {
            let mut t = cur;
            t[a] = to[a];
            if self.is_open(t) {
                cur = t;
                continue;
            }
            if let Some(c) = self.cell_of(cur) {
                let lo = self.origin[a] + (c[a] as f64 - 1.0) * self.h;
                t[a] = to[a].clamp(lo + eps, lo + self.h - eps);
                if self.is_open(t) {
                    cur = t;
                }
            }
        }
        cur
    }
}
