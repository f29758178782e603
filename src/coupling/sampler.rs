//! The grid's velocity interpolation for the coupling's per-particle loops: the same values as
//! [`MacGrid::velocity_at`] (each component trilinear from its own staggered faces, ghost faces
//! included, clamped to the ghost layer), with the index work of the three components shared.

use glam::DVec3;

use crate::mac::MacGrid;

/// Borrowed view of a grid's face velocities.
#[derive(Clone, Copy)]
pub struct Sampler<'a> {
    vel: [&'a [f64]; 3],
    origin: DVec3,
    h: f64,
    n: [usize; 3],
    s1: usize,
    s2: usize,
}

impl<'a> Sampler<'a> {
    pub fn new(g: &'a MacGrid) -> Self {
        let n = g.dims();
        let s1 = n[0] + 2;
        Self {
            vel: [g.velocity(0), g.velocity(1), g.velocity(2)],
            origin: g.origin(),
            h: g.cell_size(),
            n,
            s1,
            s2: s1 * (n[1] + 2),
        }
    }

    /// Velocity at `x` (m), m/s; equal to [`MacGrid::velocity_at`].
    #[inline]
    pub fn velocity(&self, x: DVec3) -> DVec3 {
        let r = (x - self.origin) / self.h;
        // Per axis: cell and weight in face-aligned (`r`) and centre-aligned (`r + ½`) coordinates.
        let mut face = [(0usize, 0.0f64); 3];
        let mut cent = [(0usize, 0.0f64); 3];
        for b in 0..3 {
            let hi = (self.n[b] + 1) as f64;
            // Clamped to `≥ 0` (NaN casts to 0 too): the cast is the floor, without the libm
            // call `floor` is on baseline x86-64.
            let f = r[b].clamp(0.0, hi);
            let i = (f as usize).min(self.n[b]);
            face[b] = (i, f - i as f64);
            let f = (r[b] + 0.5).clamp(0.0, hi);
            let i = (f as usize).min(self.n[b]);
            cent[b] = (i, f - i as f64);
        }
        DVec3::new(
            self.trilinear(self.vel[0], face[0], cent[1], cent[2]),
            self.trilinear(self.vel[1], cent[0], face[1], cent[2]),
            self.trilinear(self.vel[2], cent[0], cent[1], face[2]),
        )
    }

    #[inline(always)]
    fn trilinear(
        &self,
        field: &[f64],
        (i, tx): (usize, f64),
        (j, ty): (usize, f64),
        (k, tz): (usize, f64),
    ) -> f64 {
        let (s1, s2) = (self.s1, self.s2);
        let c = i + s1 * j + s2 * k;
        let lx = |c: usize| field[c] + tx * (field[c + 1] - field[c]);
        let y0 = lx(c) + ty * (lx(c + s1) - lx(c));
        let y1 = lx(c + s2) + ty * (lx(c + s2 + s1) - lx(c + s2));
        y0 + tz * (y1 - y0)
    }
}
