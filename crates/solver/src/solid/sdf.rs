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

    /// Sample `shape`'s signed distance over `bounds` grown by `pad`, every `cell` metres: exact
    /// where it is within `band = max(pad, cell)` of the surface (the band every reader of the field uses: the
    /// guard, the boundary shell, the seeding's clearance), `±band` beyond, its sign carried in
    /// from the band (a flood over the nodes' six neighbours: two neighbours a cell apart with a
    /// surface between them are both within a cell of it, so a node beyond `band ≥ cell` shares
    /// its neighbour's side). Beyond the band the field's magnitude is a lower bound of the
    /// distance's, and its gradient zero (the guard asks the exact shape there).
    pub fn build(shape: &Shape, bounds: Aabb, cell: f32, pad: f32) -> Sdf {
        let (origin, dims) = Self::grid(bounds, cell, pad);
        let band = pad.max(cell);
        let (nx, ny) = (dims.x as usize, dims.y as usize);
        let mut values = vec![f32::NAN; nx * ny * dims.z as usize];
        values
            .par_chunks_mut(nx)
            .enumerate()
            .for_each(|(row, out)| {
                let (j, k) = (row % ny, row / ny);
                for (i, v) in out.iter_mut().enumerate() {
                    let p = origin + Vec3::new(i as f32, j as f32, k as f32) * cell;
                    *v = shape.signed_distance_within(p, band).unwrap_or(f32::NAN);
                }
            });
        let index = |i: i32, j: i32, k: i32| (i + dims.x * (j + dims.y * k)) as usize;
        let mut queue: std::collections::VecDeque<IVec3> = (0..values.len())
            .filter(|&n| !values[n].is_nan())
            .map(|n| {
                let n = n as i32;
                IVec3::new(n % dims.x, (n / dims.x) % dims.y, n / (dims.x * dims.y))
            })
            .collect();
        while let Some(a) = queue.pop_front() {
            let side = values[index(a.x, a.y, a.z)].signum();
            for step in crate::geometry::FACE_NEIGHBOURS {
                let b = a + step;
                if b.cmplt(IVec3::ZERO).any() || b.cmpge(dims).any() {
                    continue;
                }
                let n = index(b.x, b.y, b.z);
                if values[n].is_nan() {
                    values[n] = side * band;
                    queue.push_back(b);
                }
            }
        }
        // A grid with no node near the surface (none: the grid holds the shape) reads outside.
        for v in values.iter_mut().filter(|v| v.is_nan()) {
            *v = band;
        }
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

    /// The grid's cell edge, metres.
    pub fn cell(&self) -> f32 {
        self.cell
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
    use std::sync::Arc;

    /// At every node of a turned cube mesh's field: the exact distance within the band, beyond
    /// it `±pad` on the exact side (a lower bound).
    #[test]
    fn a_mesh_field_is_exact_in_its_band_and_a_lower_bound_of_the_right_sign_beyond() {
        let cube = Arc::new(super::super::box_surface(&Aabb::new(
            Vec3::ZERO,
            Vec3::splat(0.2),
        )));
        let shape = Shape::Posed {
            form: Form::mesh(cube).unwrap(),
            placement: Placement {
                pivot: Vec3::ZERO,
                translate: Vec3::splat(0.3),
                rotation: Quat::from_euler(glam::EulerRot::XYZ, 0.3, 0.5, 0.7),
            },
        };
        let (cell, pad) = (0.01, 0.025);
        let f = Sdf::build(&shape, shape.bounds(), cell, pad);
        let (mut inside, mut band) = (0, 0);
        for k in 0..f.dims.z {
            for j in 0..f.dims.y {
                for i in 0..f.dims.x {
                    let p = f.origin + Vec3::new(i as f32, j as f32, k as f32) * cell;
                    let (exact, read) = (shape.signed_distance(p), f.at(i, j, k));
                    if exact.abs() <= pad {
                        assert!((read - exact).abs() < 1e-6, "{p}: {read} against {exact}");
                        band += 1;
                    } else {
                        assert_eq!(read, pad * exact.signum(), "{p}: {read} against {exact}");
                    }
                    inside += (exact < -pad) as usize;
                }
            }
        }
        assert!(
            inside > 100 && band > 1000,
            "{inside} deep nodes, {band} in the band"
        );
    }

    /// Exact within the band (`pad` = 0.03 m), a lower bound of the same sign beyond it.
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
        for off in [-0.02f32, -0.01, 0.0, 0.01, 0.02] {
            let p =
                Vec3::splat(0.5) + up * (0.05 + off) + Quat::from_rotation_z(0.5) * Vec3::X * 0.03;
            let (d, g) = f.distance_and_gradient(p);
            assert!((d - off).abs() < 1e-4, "offset {off}: {d}");
            assert!((g.normalize() - up).length() < 1e-3, "{g}");
        }
        assert!(f.distance(Vec3::splat(5.0)) > 1.0);
        let deep = Vec3::splat(0.5) + up * 0.01;
        let d = f.distance(deep);
        assert!((-0.04..=-0.03 + 1e-6).contains(&d), "0.04 m deep: {d}");
    }
}
