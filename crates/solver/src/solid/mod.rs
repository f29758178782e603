//! Static solids of any shape: axis-aligned boxes (exact, as the container's own walls), and
//! posed shapes (a rotated box, a sphere, a cylinder, a closed triangle mesh from OBJ or STL),
//! each placed by `pivot + translate + R·(scale ⊙ (p − pivot))` with `R = R_z·R_y·R_x` (the
//! scene's `rotate`, degrees: about x first, then y, then z, all about the world's axes through
//! the pivot: a mesh file's origin, the centre of a box, sphere or cylinder).
//!
//! A posed shape answers the stages' questions (inside? how deep? which way out?) from a signed
//! distance field sampled once on a grid of half the particle spacing ([`sdf::Sdf`]), so the
//! guard that keeps particles out of solids costs a trilinear lookup per particle near a
//! solid, whatever the mesh. The field is built with `parry3d`'s exact point queries (a
//! bounding volume tree and angle-weighted pseudo-normals for the sign of a mesh point,
//! Bærentzen & Aanæs 2005): a well-kept crate that rigid bodies (`rapier3d`) share.
//!
//! Boundary particles of a posed solid fill its outer shell, the kernel's reach deep, on a
//! lattice of its own frame, `(k + ½)·s` from the low corner of its local bounds, placed with
//! it (`R`, then the translation): a tilted vessel's walls are as flat as an upright one's, and a
//! face on that lattice's planes has its first layer `s/2` inside. A solid not turned whose local
//! low corner lies on the fluid's lattice samples exactly that lattice, so a box given as a mesh
//! samples the particles of the same box given by `min`/`max`.

pub mod mesh;
pub mod sdf;

use std::sync::Arc;

use glam::{Quat, Vec3};

use crate::geometry::Aabb;
pub use mesh::{MeshError, TriangleMesh};
use sdf::Sdf;

/// How a posed solid is placed: `world = pivot + translate + rotation·(local − pivot)`, with
/// `local` the shape's own coordinates (scale applied).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub pivot: Vec3,
    pub translate: Vec3,
    pub rotation: Quat,
}

impl Placement {
    /// `R_z(z)·R_y(y)·R_x(x)` from degrees `[x, y, z]`.
    pub fn rotation_from_degrees(deg: [f32; 3]) -> Quat {
        let [x, y, z] = deg.map(f32::to_radians);
        Quat::from_rotation_z(z) * Quat::from_rotation_y(y) * Quat::from_rotation_x(x)
    }
    pub fn to_world(&self, local: Vec3) -> Vec3 {
        self.pivot + self.translate + self.rotation * (local - self.pivot)
    }
    pub fn to_local(&self, world: Vec3) -> Vec3 {
        self.pivot + self.rotation.inverse() * (world - self.pivot - self.translate)
    }
}

/// The exact shape of a posed solid, in its own coordinates.
#[derive(Clone)]
pub enum Form {
    /// A box `[-half, half]` about the local point `center`.
    Cuboid {
        center: Vec3,
        half: Vec3,
    },
    Sphere {
        center: Vec3,
        radius: f32,
    },
    /// A cylinder from `from` to `to` (its axis), radius `radius`.
    Cylinder {
        from: Vec3,
        to: Vec3,
        radius: f32,
    },
    /// A closed mesh (scaled), with its query structure.
    Mesh {
        mesh: Arc<TriangleMesh>,
        query: parry3d::shape::SharedShape,
    },
}

impl std::fmt::Debug for Form {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Form::Cuboid { center, half } => write!(f, "Cuboid({center}, ±{half})"),
            Form::Sphere { center, radius } => write!(f, "Sphere({center}, {radius})"),
            Form::Cylinder { from, to, radius } => write!(f, "Cylinder({from} → {to}, {radius})"),
            Form::Mesh { mesh, .. } => write!(f, "Mesh({} triangles)", mesh.triangles.len()),
        }
    }
}

fn pv(v: Vec3) -> parry3d::math::Vector {
    parry3d::math::Vector::new(v.x, v.y, v.z)
}

impl Form {
    /// A closed mesh's query structure; its orientation gives inside and outside.
    pub fn mesh(mesh: Arc<TriangleMesh>) -> Result<Form, MeshError> {
        use parry3d::shape::TriMeshFlags;
        let query = parry3d::shape::SharedShape::trimesh_with_flags(
            mesh.vertices.iter().map(|&v| pv(v)).collect(),
            mesh.triangles.clone(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .map_err(|e| MeshError(format!("not a usable triangle mesh: {e}")))?;
        Ok(Form::Mesh { mesh, query })
    }

    /// The signed distance from the local point `p` to the surface, metres: negative inside.
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        match self {
            Form::Cuboid { center, half } => box_distance(p - *center, *half),
            Form::Sphere { center, radius } => (p - *center).length() - radius,
            Form::Cylinder { from, to, radius } => {
                let axis = *to - *from;
                let len = axis.length();
                let along = (p - *from).dot(axis) / len;
                let radial = ((p - *from) - axis * (along / len)).length();
                let d = glam::Vec2::new(radial - radius, (along - 0.5 * len).abs() - 0.5 * len);
                d.max(glam::Vec2::ZERO).length() + d.max_element().min(0.0)
            }
            Form::Mesh { query, .. } => {
                let pr = query.project_local_point(pv(p), false);
                let d = (pv(p) - pr.point).length();
                if pr.is_inside {
                    -d
                } else {
                    d
                }
            }
        }
    }

    /// [`Form::signed_distance`] where it is at most `max` in magnitude, else `None`: for a mesh
    /// the BVH prunes every branch further than `max`, so a point deep inside or far outside
    /// costs little (the plain query from a ball's centre visits every triangle).
    pub fn signed_distance_within(&self, p: Vec3, max: f32) -> Option<f32> {
        match self {
            Form::Mesh { query, .. } => {
                let pr = query.project_local_point_with_max_dist(pv(p), false, max)?;
                let d = (pv(p) - pr.point).length();
                (d <= max).then_some(if pr.is_inside { -d } else { d })
            }
            _ => Some(self.signed_distance(p)).filter(|d| d.abs() <= max),
        }
    }

    /// The smallest box holding the shape, local coordinates.
    pub fn local_bounds(&self) -> Aabb {
        match self {
            Form::Cuboid { center, half } => Aabb::new(*center - *half, *center + *half),
            Form::Sphere { center, radius } => Aabb::new(
                *center - Vec3::splat(*radius),
                *center + Vec3::splat(*radius),
            ),
            // Each end's disc reaches `r·√(1 − a_i²)` along axis `i` (`a` the unit axis).
            Form::Cylinder { from, to, radius } => {
                let reach = disc_reach(*to - *from, *radius);
                Aabb::new(from.min(*to) - reach, from.max(*to) + reach)
            }
            Form::Mesh { mesh, .. } => mesh.bounds(),
        }
    }

    /// A triangle mesh of the surface for viewers and exports, local coordinates.
    pub fn surface(&self) -> TriangleMesh {
        match self {
            Form::Cuboid { center, half } => {
                let b = Aabb::new(*center - *half, *center + *half);
                box_surface(&b)
            }
            Form::Sphere { center, radius } => {
                let (v, t) = parry3d::shape::Ball::new(*radius).to_trimesh(24, 12);
                TriangleMesh {
                    vertices: v
                        .iter()
                        .map(|p| *center + Vec3::new(p.x, p.y, p.z))
                        .collect(),
                    triangles: t,
                }
            }
            Form::Cylinder { from, to, radius } => {
                let axis = *to - *from;
                let (v, t) =
                    parry3d::shape::Cylinder::new(0.5 * axis.length(), *radius).to_trimesh(32);
                let turn = Quat::from_rotation_arc(Vec3::Y, axis.normalize());
                let mid = 0.5 * (*from + *to);
                TriangleMesh {
                    vertices: (v.iter())
                        .map(|p| mid + turn * Vec3::new(p.x, p.y, p.z))
                        .collect(),
                    triangles: t,
                }
            }
            Form::Mesh { mesh, .. } => (**mesh).clone(),
        }
    }
}

/// The signed distance from `q` to the box `[-half, half]`: exact inside and out (Quílez's
/// formula: the outside part's length plus the inside part's largest, negative, component).
#[inline]
fn box_distance(q: Vec3, half: Vec3) -> f32 {
    let d = q.abs() - half;
    d.max(Vec3::ZERO).length() + d.max_element().min(0.0)
}

/// The twelve triangles of a box, facing out.
pub fn box_surface(b: &Aabb) -> TriangleMesh {
    let quads = [
        [0, 4, 6, 2], // x min
        [1, 3, 7, 5], // x max
        [0, 1, 5, 4], // y min
        [2, 6, 7, 3], // y max
        [0, 2, 3, 1], // z min
        [4, 5, 7, 6], // z max
    ];
    TriangleMesh {
        vertices: corners(b).to_vec(),
        triangles: quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect(),
    }
}

/// A `[[solid]]` as the scene declares it: its name and placed shape.
#[derive(Clone, Debug)]
pub struct Declared {
    pub name: String,
    pub shape: Shape,
}

/// The distance field's grid for a run's particles: cells of half the spacing, reaching the
/// kernel's support plus two spacings beyond the solid (the boundary particles' shell and the
/// guard's margin lie within it).
pub fn field_grid(spacing: f32, h: f32) -> (f32, f32) {
    (0.5 * spacing, 2.0 * h + 2.0 * spacing)
}

/// A solid's shape as the scene gives it, before the run's spacing is known.
#[derive(Clone, Debug)]
pub enum Shape {
    /// An axis-aligned box, exact.
    Aabb(Aabb),
    /// Any other shape, placed.
    Posed { form: Form, placement: Placement },
}

impl Shape {
    /// The smallest axis-aligned box holding the solid, world coordinates.
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Aabb(b) => *b,
            Shape::Posed { form, placement } => {
                let hull = |points: &mut dyn Iterator<Item = Vec3>| {
                    points.fold(
                        Aabb::new(Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
                        |b, p| {
                            let w = placement.to_world(p);
                            Aabb::new(b.min.min(w), b.max.max(w))
                        },
                    )
                };
                match form {
                    Form::Cuboid { .. } => hull(&mut corners(&form.local_bounds()).into_iter()),
                    Form::Sphere { center, radius } => {
                        let c = placement.to_world(*center);
                        Aabb::new(c - Vec3::splat(*radius), c + Vec3::splat(*radius))
                    }
                    Form::Cylinder { from, to, radius } => {
                        let (a, b) = (placement.to_world(*from), placement.to_world(*to));
                        let reach = disc_reach(b - a, *radius);
                        Aabb::new(a.min(b) - reach, a.max(b) + reach)
                    }
                    Form::Mesh { mesh, .. } => hull(&mut mesh.vertices.iter().copied()),
                }
            }
        }
    }

    /// The exact signed distance to the surface at the world point `p`, metres (negative
    /// inside).
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        match self {
            Shape::Aabb(b) => box_distance(p - b.center(), 0.5 * b.size()),
            Shape::Posed { form, placement } => form.signed_distance(placement.to_local(p)),
        }
    }

    /// [`Shape::signed_distance`] where it is at most `max` in magnitude, else `None`.
    pub fn signed_distance_within(&self, p: Vec3, max: f32) -> Option<f32> {
        match self {
            Shape::Aabb(_) => Some(self.signed_distance(p)).filter(|d| d.abs() <= max),
            Shape::Posed { form, placement } => {
                form.signed_distance_within(placement.to_local(p), max)
            }
        }
    }

    /// True when the world point `p` is strictly inside (exact; for checks, not hot loops).
    pub fn contains(&self, p: Vec3) -> bool {
        match self {
            Shape::Aabb(b) => b.contains_strict(p, 0.0),
            Shape::Posed { .. } => self.bounds().contains(p) && self.signed_distance(p) < 0.0,
        }
    }

    /// The surface as triangles in world coordinates.
    pub fn surface(&self) -> TriangleMesh {
        match self {
            Shape::Aabb(b) => box_surface(b),
            Shape::Posed { form, placement } => {
                let mut m = form.surface();
                for v in &mut m.vertices {
                    *v = placement.to_world(*v);
                }
                m
            }
        }
    }
}

/// How far a disc of `radius` across `axis` reaches along each world axis: `r·√(1 − a_i²)`.
fn disc_reach(axis: Vec3, radius: f32) -> Vec3 {
    let a = axis.normalize();
    radius * (Vec3::ONE - a * a).max(Vec3::ZERO).map(f32::sqrt)
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

/// A solid of a run: its shape and, for a posed one, its distance field at the run's spacing.
#[derive(Clone, Debug)]
pub struct Solid {
    pub name: String,
    pub shape: Shape,
    reading: Reading,
    bounds: Aabb,
}

/// How a run's solid answers: a box exactly, a posed shape from its field.
#[derive(Clone, Debug)]
enum Reading {
    Exact(Aabb),
    Field(Arc<Sdf>),
}

impl Solid {
    /// The solid `name` of `shape`; a posed shape's distance field on a grid of `cell` metres
    /// reaching `pad` metres beyond it.
    pub fn new(name: String, shape: Shape, cell: f32, pad: f32) -> Solid {
        let bounds = shape.bounds();
        let reading = match &shape {
            Shape::Aabb(b) => Reading::Exact(*b),
            Shape::Posed { .. } => Reading::Field(Arc::new(Sdf::build(&shape, bounds, cell, pad))),
        };
        Solid {
            name,
            shape,
            reading,
            bounds,
        }
    }

    /// The nodes a posed shape's distance field at `cell` with `pad` would have.
    pub fn field_nodes(shape: &Shape, cell: f32, pad: f32) -> f64 {
        match shape {
            Shape::Aabb(_) => 0.0,
            Shape::Posed { .. } => Sdf::nodes(shape.bounds(), cell, pad),
        }
    }

    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The box, for a solid that is an axis-aligned box.
    pub fn exact_box(&self) -> Option<Aabb> {
        match self.reading {
            Reading::Exact(b) => Some(b),
            Reading::Field(_) => None,
        }
    }

    /// Signed distance to the surface at `p`, metres (negative inside): exact for a box, the
    /// field's trilinear reading for a posed shape.
    #[inline]
    pub fn distance(&self, p: Vec3) -> f32 {
        match &self.reading {
            Reading::Exact(b) => box_distance(p - b.center(), 0.5 * b.size()),
            Reading::Field(f) => f.distance(p),
        }
    }

    /// How far `p`, a point outside the solid, lies from it, metres, capped at `max` (a lower
    /// bound of the distance): from the exact shape (a query the BVH prunes at `max`), not from
    /// the field, whose interpolation reads high across a wall thinner than its cell.
    pub fn clearance(&self, p: Vec3, max: f32) -> f32 {
        self.shape.signed_distance_within(p, max).unwrap_or(max)
    }

    /// True when `p` is strictly inside.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        match &self.reading {
            Reading::Exact(b) => b.contains_strict(p, 0.0),
            Reading::Field(f) => self.bounds.contains(p) && f.distance(p) < 0.0,
        }
    }

    /// Whether a grid cell centred at `c` is solid: its centre in the box (faces included), or
    /// inside the shape.
    pub fn contains_cell_center(&self, c: glam::DVec3) -> bool {
        match &self.reading {
            Reading::Exact(b) => c.cmpge(b.min.as_dvec3()).all() && c.cmple(b.max.as_dvec3()).all(),
            Reading::Field(f) => f.distance(c.as_vec3()) < 0.0,
        }
    }

    /// Put `x` back `margin` outside the solid if it is closer than that (inside included),
    /// and take out the velocity into the solid; true when it did.
    #[inline]
    pub fn guard(&self, x: &mut Vec3, v: &mut Vec3, margin: f32) -> bool {
        match &self.reading {
            Reading::Exact(s) => {
                if !s.contains_strict(*x, -margin) {
                    return false;
                }
                // Leave through the nearest face.
                let below = *x - s.min;
                let above = s.max - *x;
                let (mut best, mut axis, mut up) = (f32::INFINITY, 0, false);
                for k in 0..3 {
                    if below[k] < best {
                        (best, axis, up) = (below[k], k, false);
                    }
                    if above[k] < best {
                        (best, axis, up) = (above[k], k, true);
                    }
                }
                if up {
                    x[axis] = s.max[axis] + margin;
                    v[axis] = v[axis].max(0.0);
                } else {
                    x[axis] = s.min[axis] - margin;
                    v[axis] = v[axis].min(0.0);
                }
                true
            }
            Reading::Field(f) => {
                if !self.bounds.contains_strict(*x, -margin) {
                    return false;
                }
                let (mut d, grad) = f.distance_and_gradient(*x);
                if d >= margin {
                    return false;
                }
                let mut n = grad.normalize_or_zero();
                if n == Vec3::ZERO {
                    // Deeper than the field's band (it reads a constant there): the exact shape,
                    // its gradient by central differences. Rare: a particle that far in.
                    d = self.shape.signed_distance(*x);
                    let e = 0.5 * f.cell();
                    let at = |o: Vec3| self.shape.signed_distance(*x + o);
                    n = Vec3::new(
                        at(Vec3::X * e) - at(Vec3::NEG_X * e),
                        at(Vec3::Y * e) - at(Vec3::NEG_Y * e),
                        at(Vec3::Z * e) - at(Vec3::NEG_Z * e),
                    )
                    .normalize_or_zero();
                    if n == Vec3::ZERO {
                        return false;
                    }
                }
                *x += (margin - d) * n;
                let into = v.dot(n);
                if into < 0.0 {
                    *v -= into * n;
                }
                true
            }
        }
    }

    /// Boundary particle positions: the lattice points in the solid's outer shell, at most
    /// `reach` deep, for which `keep` holds. An axis-aligned box takes the fluid's lattice
    /// (`origin + (k + ½)·s`), a posed solid a lattice of its own, `(k + ½)·s` from the low
    /// corner of its local bounds in its own frame, placed with it: a face on that lattice's
    /// planes (a vessel whose walls are whole spacings thick) has its first layer `s/2` inside,
    /// as a box's walls do, whatever the turn. (Turned about the container's corner instead,
    /// the layers fall anywhere between 0 and `s` inside, and a wall whose first layer lies
    /// deep pulls the liquid into it.)
    pub fn shell(
        &self,
        origin: Vec3,
        spacing: f32,
        reach: f32,
        keep: impl Fn(Vec3) -> bool,
    ) -> Vec<Vec3> {
        let (anchor, size, place): (Vec3, Vec3, Box<dyn Fn(Vec3) -> Vec3 + '_>) = match &self.shape
        {
            Shape::Aabb(b) => {
                let k0 = ((b.min - origin) / spacing - Vec3::splat(0.5)).floor();
                let k1 = ((b.max - origin) / spacing - Vec3::splat(0.5)).ceil();
                // The identity adds exactly: an unturned box's points are the fluid lattice's.
                (k0, k1 - k0 + Vec3::ONE, Box::new(move |q: Vec3| origin + q))
            }
            Shape::Posed { form, placement } => {
                let local = form.local_bounds();
                let size = (local.size() / spacing).ceil();
                (
                    Vec3::ZERO,
                    size,
                    Box::new(move |q: Vec3| placement.to_world(local.min + q)),
                )
            }
        };
        let n = size.as_ivec3();
        let mut pts = Vec::new();
        for kz in 0..n.z {
            for ky in 0..n.y {
                for kx in 0..n.x {
                    let k = anchor + Vec3::new(kx as f32, ky as f32, kz as f32);
                    let p = place((k + 0.5) * spacing);
                    if self.contains(p) && self.distance(p) >= -reach && keep(p) {
                        pts.push(p);
                    }
                }
            }
        }
        pts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube_mesh() -> Arc<TriangleMesh> {
        Arc::new(box_surface(&Aabb::new(Vec3::ZERO, Vec3::ONE)))
    }

    #[test]
    fn a_cube_mesh_answers_as_the_box_it_is() {
        let form = Form::mesh(cube_mesh()).unwrap();
        for (p, d) in [
            (Vec3::splat(0.5), -0.5),
            (Vec3::new(0.5, 0.5, 0.9), -0.1),
            (Vec3::new(0.5, 0.5, 1.25), 0.25),
            (Vec3::new(2.0, 0.5, 0.5), 1.0),
        ] {
            assert!(
                (form.signed_distance(p) - d).abs() < 1e-5,
                "{p}: {}",
                form.signed_distance(p)
            );
        }
        assert_eq!(cube_mesh().open_edges(), 0);
    }

    #[test]
    fn the_analytic_forms_measure_their_distances() {
        let cyl = Form::Cylinder {
            from: Vec3::ZERO,
            to: Vec3::new(0.0, 2.0, 0.0),
            radius: 0.5,
        };
        assert!((cyl.signed_distance(Vec3::new(1.0, 1.0, 0.0)) - 0.5).abs() < 1e-6);
        assert!((cyl.signed_distance(Vec3::new(0.0, 1.0, 0.0)) + 0.5).abs() < 1e-6);
        assert!((cyl.signed_distance(Vec3::new(0.0, 2.5, 0.2)) - 0.5).abs() < 1e-6);
        let ball = Form::Sphere {
            center: Vec3::ONE,
            radius: 0.5,
        };
        assert!((ball.signed_distance(Vec3::new(1.0, 2.0, 1.0)) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn rotations_apply_about_x_then_y_then_z() {
        let r = Placement::rotation_from_degrees([90.0, 90.0, 0.0]);
        // x first takes y to z; then y takes z to x.
        assert!((r * Vec3::Y - Vec3::X).length() < 1e-6, "{}", r * Vec3::Y);
    }

    #[test]
    fn a_solid_not_turned_samples_the_fluids_lattice() {
        let b = Aabb::new(Vec3::new(0.2, 0.0, 0.0), Vec3::new(0.4, 0.2, 0.1));
        let exact = Solid::new("a".into(), Shape::Aabb(b), 0.005, 0.05);
        let mesh = Solid::new(
            "b".into(),
            Shape::Posed {
                form: Form::mesh(Arc::new(box_surface(&b))).unwrap(),
                placement: Placement {
                    pivot: Vec3::ZERO,
                    translate: Vec3::ZERO,
                    rotation: Quat::IDENTITY,
                },
            },
            0.005,
            0.05,
        );
        let (a, m) = (
            exact.shell(Vec3::ZERO, 0.01, 0.03, |_| true),
            mesh.shell(Vec3::ZERO, 0.01, 0.03, |_| true),
        );
        assert!(!a.is_empty());
        assert_eq!(a.len(), m.len());
        for (p, q) in a.iter().zip(&m) {
            assert!((*p - *q).length() < 1e-6);
        }
    }

    /// A particle deeper in a posed solid than its field's band (where the field is constant)
    /// is still put back out, along the exact shape's gradient.
    #[test]
    fn the_guard_brings_out_a_particle_deeper_than_the_field_s_band() {
        let ball = Shape::Posed {
            form: Form::Sphere {
                center: Vec3::ZERO,
                radius: 0.1,
            },
            placement: Placement {
                pivot: Vec3::ZERO,
                translate: Vec3::splat(0.5),
                rotation: Quat::IDENTITY,
            },
        };
        let solid = Solid::new("ball".into(), ball, 0.005, 0.02);
        let (mut x, mut v) = (Vec3::new(0.53, 0.5, 0.5), Vec3::new(-1.0, 0.0, 0.0));
        assert!(solid.guard(&mut x, &mut v, 0.001));
        assert!(
            ((x - Vec3::splat(0.5)).length() - 0.101).abs() < 1e-3,
            "{x}"
        );
        assert!(v.x >= 0.0, "{v}");
    }
}
