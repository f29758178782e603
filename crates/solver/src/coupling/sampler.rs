//! The grid's velocity interpolation for the coupling's per-particle loops: the same values as
//! [`MacGrid::velocity_at`] (each component trilinear from its own staggered faces, ghost faces
//! included, clamped to the ghost layer), with the index work of the three components shared.

use glam::DVec3;

use crate::mac::interp::{axis_cell, trilinear_cells};
use crate::mac::MacGrid;

/// Borrowed view of a grid's face velocities.
#[derive(Clone, Copy)]
pub struct Sampler<'a> {
    vel: [&'a [f64]; 3],
    origin: DVec3,
    inv_h: f64,
    n: [usize; 3],
    strides: (usize, usize),
}

impl<'a> Sampler<'a> {
    pub fn new(g: &'a MacGrid) -> Self {
        let n = g.dims();
        let s1 = n[0] + 2;
        let len = s1 * (n[1] + 2) * (n[2] + 2);
        assert!(
            (0..3).all(|a| g.velocity(a).len() == len),
            "face velocities are not cell-sized"
        );
        Self {
            vel: [g.velocity(0), g.velocity(1), g.velocity(2)],
            origin: g.origin(),
            inv_h: g.inv_h(),
            n,
            strides: (s1, s1 * (n[1] + 2)),
        }
    }

    /// Velocity at `x` (m), m/s; equal to [`MacGrid::velocity_at`].
    #[inline]
    pub fn velocity(&self, x: DVec3) -> DVec3 {
        let r = (x - self.origin) * self.inv_h;
        // Per axis: cell and weight in face-aligned (`r`) and centre-aligned (`r + ½`) coordinates.
        let n = self.n;
        let (fx, fy, fz) = (
            axis_cell(r.x, n[0]),
            axis_cell(r.y, n[1]),
            axis_cell(r.z, n[2]),
        );
        let (cx, cy, cz) = (
            axis_cell(r.x + 0.5, n[0]),
            axis_cell(r.y + 0.5, n[1]),
            axis_cell(r.z + 0.5, n[2]),
        );
        let s = self.strides;
        // SAFETY: the fields are cell-sized (checked in `new`), the strides the grid's, the
        // indices from `axis_cell`.
        unsafe {
            DVec3::new(
                trilinear_cells(self.vel[0], s, fx, cy, cz),
                trilinear_cells(self.vel[1], s, cx, fy, cz),
                trilinear_cells(self.vel[2], s, cx, cy, fz),
            )
        }
    }
}
