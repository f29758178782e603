//! Monaghan's artificial viscosity (Monaghan 1992, "Smoothed particle hydrodynamics"):
//!
//! `a_i −= Σ_j m_j Π_ij ∇_i W_ij`, with `Π_ij = −α·c0·h·μ_ij / ρ̄_ij` and
//! `μ_ij = (v_ij·x_ij) / (|x_ij|² + 0.01h²)` for approaching pairs (`v_ij·x_ij < 0`), else 0.
//! `ρ̄_ij = (ρ_i + ρ_j)/2`. It acts between fluid particles only: walls are free-slip.
//! Its effective kinematic viscosity is about `α·h·c0/10` in 3D.

use glam::Vec3A;

use super::{Pair, PairTerm};

#[derive(Clone, Copy, Debug)]
pub struct ArtificialViscosity {
    /// `α·c0·h`, m²/s.
    coef: f32,
    /// `0.01·h²`, m².
    eps2: f32,
}

impl ArtificialViscosity {
    /// `alpha` dimensionless, `c0` speed of sound (m/s), `h` smoothing length (m).
    pub fn new(alpha: f32, c0: f32, h: f32) -> Self {
        Self {
            coef: alpha * c0 * h,
            eps2: 0.01 * h * h,
        }
    }
}

impl PairTerm for ArtificialViscosity {
    #[inline(always)]
    fn accel(&self, p: &Pair) -> Vec3A {
        let vx = p.v.dot(p.d);
        if vx >= 0.0 {
            return Vec3A::ZERO;
        }
        let mu = vx / (p.r2 + self.eps2);
        let pi = -self.coef * mu * 2.0 / (p.rho_i + p.rho_j);
        p.grad * (-p.m_j * pi)
    }
}
