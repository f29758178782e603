//! XSPH velocity smoothing (Monaghan 1989, "On the problem of penetration in particle
//! methods"), as a viscosity model:
//!
//! `δv_i = ε Σ_j (m_j/ρ̄_ij) (v_j − v_i) W_ij`, with `ρ̄_ij = (ρ_i + ρ_j)/2`.
//!
//! Monaghan moves particles with `v_i + δv_i` and keeps `v_i` in the momentum equation, which
//! orders the flow without dissipating it. Used as a viscosity (as in the animation
//! literature), the correction is kept: before each kick the half-step velocity becomes
//! `v^{n−1/2} + δv`, so relative motion within the kernel is damped by a fraction `ε` per step.
//! The pair weights are symmetric, so with equal masses linear momentum is conserved exactly.
//! It acts between fluid particles only, and needs one velocity correction per particle.

use glam::Vec3A;

use super::{Pair, PairTerm, StateNeed};
use crate::kernel::Kernel;

#[derive(Clone, Copy, Debug)]
pub struct Xsph {
    /// `2ε`, dimensionless (the factor 2 turns `1/ρ̄` into `2/(ρ_i + ρ_j)`).
    two_eps: f32,
    kernel: Kernel,
}

impl Xsph {
    /// The velocity correction of every SPH-treated particle, kept from the neighbour pass to
    /// the kick (a `Vec3A` in grid order).
    pub const NEEDS: StateNeed = StateNeed {
        what: "XSPH velocity correction",
        bytes_per_particle: std::mem::size_of::<Vec3A>(),
    };

    /// `epsilon` dimensionless, in [0, 1]; `kernel` the SPH kernel.
    pub fn new(epsilon: f32, kernel: Kernel) -> Self {
        Self {
            two_eps: 2.0 * epsilon,
            kernel,
        }
    }
}

impl PairTerm for Xsph {
    const SMOOTHS: bool = true;

    #[inline(always)]
    fn accel(&self, _pair: &Pair) -> Vec3A {
        Vec3A::ZERO
    }

    #[inline(always)]
    fn smoothing(&self, p: &Pair) -> Vec3A {
        // `p.v = v_i − v_j`, so `(v_j − v_i) = −p.v`.
        p.v * (-self.two_eps * p.m_j * self.kernel.w(p.r) / (p.rho_i + p.rho_j))
    }
}
