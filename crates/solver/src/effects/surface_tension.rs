//! Surface tension after Akinci, Akinci & Teschner (2013), "Versatile surface tension and
//! adhesion for SPH fluids": cohesion between neighbours plus a curvature term that minimises
//! the surface area, both symmetrised by `K_ij = 2ρ0/(ρ_i + ρ_j)`:
//!
//! `a_i = −γ Σ_j K_ij [ m_j C(|x_ij|) x_ij/|x_ij| + (n_i − n_j) ]`
//!
//! (their force `F_ij = K_ij (F^cohesion_ij + F^curvature_ij)` divided by `m_i`). `C` is their
//! cohesion spline over the support `c = 2h`:
//!
//! `C(r) = 32/(π c⁹) · { (c − r)³ r³ for c/2 < r ≤ c;  2(c − r)³ r³ − c⁶/64 for 0 < r ≤ c/2 }`,
//!
//! attractive at mid range and repulsive close in, so the liquid neither tears nor clusters.
//! `n_i = c Σ_j (m_j/ρ_j) ∇W_ij` is the surface normal: zero in the bulk, of order one at the
//! free surface and pointing into the liquid (`∇_i W_ij` points from `i` towards `j`), the
//! sign convention of Akinci et al. It is computed for every particle in an extra neighbour
//! pass before the forces (see [`crate::sph::normals`]); it is the state the effect needs.
//!
//! Walls are not in either sum (Akinci's adhesion term is not modelled): a wall neither wets
//! nor repels, and the liquid touching it sees a free surface there. With equal masses the
//! pair forces are antisymmetric, so linear momentum is conserved exactly.

use glam::Vec3A;

use super::{Pair, PairTerm, StateNeed};

/// The cohesion spline `C(r)` of Akinci et al. (2013), support `c`, units 1/m³.
#[derive(Clone, Copy, Debug)]
pub struct Cohesion {
    c: f32,
    /// `32/(π c⁹)`.
    norm: f32,
    /// `c⁶/64`.
    c6_64: f32,
}

impl Cohesion {
    pub fn new(c: f32) -> Self {
        Self {
            c,
            norm: 32.0 / (std::f32::consts::PI * c.powi(9)),
            c6_64: c.powi(6) / 64.0,
        }
    }

    /// `C(r)` for `r ≥ 0`.
    #[inline(always)]
    pub fn value(&self, r: f32) -> f32 {
        if r <= 0.0 || r > self.c {
            return 0.0;
        }
        let q = self.c - r;
        let s = q * q * q * r * r * r;
        if 2.0 * r > self.c {
            self.norm * s
        } else {
            self.norm * (2.0 * s - self.c6_64)
        }
    }
}

/// The pair term, holding this step's normals (grid order).
#[derive(Clone, Copy, Debug)]
pub struct SurfaceTension<'a> {
    /// `γ`, Akinci's surface tension coefficient (acceleration form above).
    gamma: f32,
    /// `2ρ0`, kg/m³.
    two_rho0: f32,
    cohesion: Cohesion,
    /// `n_j` of every gridded particle, in grid order.
    normals: &'a [Vec3A],
}

impl<'a> SurfaceTension<'a> {
    /// One surface normal per gridded particle (a `Vec3A` in grid order).
    pub const NEEDS: StateNeed = StateNeed {
        what: "surface normals",
        bytes_per_particle: std::mem::size_of::<Vec3A>(),
    };

    /// `gamma` the coefficient, `rho0` the rest density, `support` the kernel's `2h`,
    /// `normals` from [`crate::sph::normals`] on the same neighbour grid.
    pub fn new(gamma: f32, rho0: f32, support: f32, normals: &'a [Vec3A]) -> Self {
        Self {
            gamma,
            two_rho0: 2.0 * rho0,
            cohesion: Cohesion::new(support),
            normals,
        }
    }
}

impl PairTerm for SurfaceTension<'_> {
    #[inline(always)]
    fn accel(&self, p: &Pair) -> Vec3A {
        let k = self.two_rho0 / (p.rho_i + p.rho_j);
        let cohesion = p.d * (p.m_j * self.cohesion.value(p.r) / p.r);
        let curvature = self.normals[p.ki] - self.normals[p.kj];
        (cohesion + curvature) * (-self.gamma * k)
    }
}
