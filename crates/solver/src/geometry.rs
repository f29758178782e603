//! Axis-aligned boxes and spheres, the shapes scenes are made of.

use glam::{IVec3, Vec3};

/// The six face neighbours of a lattice point (the steps of the floods over lattices and grids).
pub const FACE_NEIGHBOURS: [IVec3; 6] = [
    IVec3::X,
    IVec3::NEG_X,
    IVec3::Y,
    IVec3::NEG_Y,
    IVec3::Z,
    IVec3::NEG_Z,
];

/// An axis-aligned box, `min` ≤ `max` component-wise, metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    /// True when `p` is inside or on the boundary.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
    /// True when `p` is strictly inside, by more than `margin` on every side.
    pub fn contains_strict(&self, p: Vec3, margin: f32) -> bool {
        p.cmpgt(self.min + Vec3::splat(margin)).all()
            && p.cmplt(self.max - Vec3::splat(margin)).all()
    }
    /// True when `other` lies inside `self` (boundaries may touch).
    pub fn contains_box(&self, other: &Aabb) -> bool {
        other.min.cmpge(self.min).all() && other.max.cmple(self.max).all()
    }
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min.cmplt(other.max).all() && other.min.cmplt(self.max).all()
    }
    /// The least potential `−g·x` (per unit mass, J/kg) over the box under the acceleration
    /// `g`: at the corner furthest along `g`.
    pub fn lowest_along(&self, g: Vec3) -> f64 {
        let corner = Vec3::select(g.cmpgt(Vec3::ZERO), self.max, self.min);
        -g.as_dvec3().dot(corner.as_dvec3())
    }
}

/// A region of space, for `select`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    Box(Aabb),
    Sphere { center: Vec3, radius: f32 },
}

impl Region {
    pub fn contains(&self, x: Vec3) -> bool {
        match *self {
            Region::Box(b) => b.contains(x),
            Region::Sphere { center, radius } => (x - center).length_squared() <= radius * radius,
        }
    }
}
