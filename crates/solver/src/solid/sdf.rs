//! A signed distance field on a regular grid, read by trilinear interpolation.
//!
//! `φ(x) = Σ_corners w_c·φ_c` over the grid cell holding `x` (weights the products of the
//! fractional coordinates), its gradient the derivative of the same interpolant. Sampled once
//! from the exact shape, it answers a particle's "how far inside, which way out" in constant time
//! whatever the mesh (Bender et al. 2019 build their volume maps the same way). Interpolation of
//! an exact distance is exact on flat faces; it rounds convex edges and corners by under a cell,
//! outward (a convex function's interpolant lies above it), so a point outside never reads
//! inside.

use glam::{IVec3, Vec3};
use rayon::prelude::*;

use super::Shape;
use crate::geometry::Aabb;

/// The most nodes a solid's field may have (64 MB of `f32`): a solid that large against the
/// particle spacing is refused by the scene check.
pub const MAX_NODES: f64 = (1u64 << 24) as f64;

#[derive(Clone, Debug)]
pub struct Sdf {
    origin: Vec3,
    cell: f32,
    dims: IVec3,
    values: Vec<f32>,
}

impl Sdf {
    fn grid(bounds: Aabb, cell: f32, pad: f32) -> (Vec3, IVec3) {
        let origin = bounds.min - Vec3::splat(pad);
        let dims = ((bounds.size() + Vec3::splat(2.0 * pad)) / cell)
            .ceil()
            .as_ivec3()
            + 1;
        (origin, dims.max(IVec3::splat(2)))
    }

    /// How many nodes the field of a shape with `bounds` has at `cell` with `pad`.
    pub fn nodes(bounds: Aabb, cell: f32, pad: f32) -> f64 {
        let (_, d) = Self::grid(bounds, cell, pad);
        d.x as f64 * d.y as f64 * d.z as f64
    }

    /// Sample `shape`'s exact signed distance over `bounds` grown by `pad`, every `cell` metres.
    pub fn build(shape: &Shape, bounds: Aabb, cell: f32, pad: f32) -> Sdf {
        let (origin, dims) = Self::grid(bounds, cell, pad);
        let (nx, ny) = (dims.x as usize, dims.y as usize);
        let mut values = vec![0.0f32; nx * ny * dims.z as usize];
        values
            .par_chunks_mut(nx)
            .enumerate()
            .for_each(|(row, out)| {
                let (j, k) = (row % ny, row / ny);
                for (i, v) in out.iter_mut().enumerate() {
                    let p = origin + Vec3::new(i as f32, j as f32, k as f32) * cell;
                    *v = shape.signed_distance(p);
                }
            });
        Sdf {
            origin,
            cell,
            dims,
            values,
        }
    }

    #[inline]
    fn at(&self, i: i32, j: i32, k: i32) -> f32 {
        self.values[(i + self.dims.x * (j + self.dims.y * k)) as usize]
    }

    /// The cell holding `p` and the fractional position in it; `None` outside the grid.
    #[inline]
    fn locate(&self, p: Vec3) -> Option<(IVec3, Vec3)> {
        let g = (p - self.origin) / self.cell;
        let c = g.floor();
        let i = c.as_ivec3();
        if !g.is_finite() || i.cmplt(IVec3::ZERO).any() || i.cmpge(self.dims - 1).any() {
            return None;
        }
        Some((i, g - c))
    }

    /// True when `p` lies in the grid, where [`Sdf::distance`] reads the field.
    #[inline]
    pub fn covers(&self, p: Vec3) -> bool {
        self.locate(p).is_some()
    }

    /// The interpolated signed distance at `p`, metres; outside the grid (further than its
    /// pad from the shape) the distance to the grid's box, which is smaller than the shape's.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        self.distance_and_gradient(p).0
    }

    /// The interpolated distance and its gradient at `p`.
    #[inline]
    pub fn distance_and_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let Some((i, f)) = self.locate(p) else {
            let hi = self.origin + (self.dims - 1).as_vec3() * self.cell;
            let out = (self.origin - p).max(p - hi).max(Vec3::ZERO);
            return (out.length().max(self.cell), Vec3::ZERO);
        };
        let c = |a: i32, b: i32, d: i32| self.at(i.x + a, i.y + b, i.z + d);
        let (c000, c100, c010, c110) = (c(0, 0, 0), c(1, 0, 0), c(0, 1, 0), c(1, 1, 0));
        let (c001, c101, c011, c111) = (c(0, 0, 1), c(1, 0, 1), c(0, 1, 1), c(1, 1, 1));
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        // Along x, then y, then z; the gradient by the same products differentiated.
        let (x00, x10) = (lerp(c000, c100, f.x), lerp(c010, c110, f.x));
        let (x01, x11) = (lerp(c001, c101, f.x), lerp(c011, c111, f.x));
        let (y0, y1) = (lerp(x00, x10, f.y), lerp(x01, x11, f.y));
        let d = lerp(y0, y1, f.z);
        let dx = {
            let e0 = lerp(c100 - c000, c110 - c010, f.y);
            let e1 = lerp(c101 - c001, c111 - c011, f.y);
            lerp(e0, e1, f.z)
        };
        let dy = lerp(x10 - x00, x11 - x01, f.z);
        let dz = y1 - y0;
        (d, Vec3::new(dx, dy, dz) / self.cell)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Form, Placement};
    use super::*;
    use glam::Quat;

    #[test]
    fn a_tilted_box_reads_its_exact_distance_on_its_faces_and_points_out() {
        let shape = Shape::Posed {
            form: Form::Cuboid {
                center: Vec3::ZERO,
                half: Vec3::new(0.2, 0.05, 0.1),
            },
            placement: Placement {
                pivot: Vec3::ZERO,
                translate: Vec3::new(0.5, 0.5, 0.5),
                rotation: Quat::from_rotation_z(0.5),
            },
        };
        let f = Sdf::build(&shape, shape.bounds(), 0.005, 0.03);
        let up = Quat::from_rotation_z(0.5) * Vec3::Y;
        for off in [-0.04f32, -0.01, 0.0, 0.01, 0.02] {
            let p =
                Vec3::splat(0.5) + up * (0.05 + off) + Quat::from_rotation_z(0.5) * Vec3::X * 0.03;
            let (d, g) = f.distance_and_gradient(p);
            assert!((d - off).abs() < 1e-4, "offset {off}: {d}");
            assert!((g.normalize() - up).length() < 1e-3, "{g}");
        }
        assert!(f.distance(Vec3::splat(5.0)) > 1.0);
    }
}
