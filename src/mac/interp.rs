//! Interpolation of the staggered fields and marker particles.

use super::{CellKind, MacGrid};
use glam::{DVec3, Vec3};
use rayon::prelude::*;

impl MacGrid {
    /// Trilinear interpolation of a cell-sized field at index-space coordinate `f` (cell or face
    /// `(i, j, k)` sits at `f = (i, j, k)`), clamped to the array.
    #[inline]
    fn trilinear(&self, field: &[f64], f: DVec3) -> f64 {
        let mut i0 = [0usize; 3];
        let mut t = [0.0; 3];
        for b in 0..3 {
            let x = f[b].clamp(0.0, (self.n[b] + 1) as f64);
            // `x ≥ 0` (or NaN, which `as` maps to 0 as well): the cast is the floor, without
            // the libm call `floor` is on baseline x86-64.
            let i = (x as usize).min(self.n[b]);
            i0[b] = i;
            t[b] = x - i as f64;
        }
        let (s1, s2) = (self.s[1], self.s[2]);
        let c = i0[0] + s1 * i0[1] + s2 * i0[2];
        let lx = |c: usize| field[c] + t[0] * (field[c + 1] - field[c]);
        let y0 = lx(c) + t[1] * (lx(c + s1) - lx(c));
        let y1 = lx(c + s2) + t[1] * (lx(c + s2 + s1) - lx(c + s2));
        y0 + t[2] * (y1 - y0)
    }

    /// Velocity at `x` (m), m/s: each component interpolated trilinearly from its own faces,
    /// ghost faces included, so the wall condition holds at the walls (a no-slip wall gives its
    /// own velocity). Points outside the grid are clamped to its ghost layer.
    pub fn velocity_at(&self, x: DVec3) -> DVec3 {
        let r = (x - self.origin) / self.h;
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
        let r = (x - self.origin) / self.h;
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
