//! δ-SPH density diffusion (Molteni & Colagrossi 2009) with the hydrostatic correction of
//! Fourtakas et al. (2019), added to the continuity equation:
//!
//! `dρ_i/dt += 2·δ·h·c0 Σ_j (ρ_ji − ρ_ji^H) (x_ji·∇_i W_ij)/(|x_ij|² + 0.01h²) · m_j/ρ_j`,
//!
//! written here with `x_ji = x_j − x_i` as `(x_ji·∇_i W_ij)` (positive), `ρ_ji = ρ_j − ρ_i`,
//! and `ρ_ji^H = ρ0·(g·x_ji)/c0²`, the density difference a liquid at rest has between the
//! two positions (linearised Tait), so the hydrostatic state is left alone. It damps the
//! high-frequency density noise the continuity equation accumulates.

use glam::Vec3A;

/// What the continuity equation adds per pair, besides `m_j (v_i − v_j)·∇W_ij`.
pub trait DensityTerm: Copy + Send + Sync {
    /// Contribution to `dρ_i/dt` from neighbour `j`; `d = x_i − x_j`, `grad = ∇_i W_ij`.
    fn rate(&self, d: Vec3A, r2: f32, grad: Vec3A, rho_i: f32, rho_j: f32, m_j: f32) -> f32;
}

/// No density diffusion.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDensityTerm;

impl DensityTerm for NoDensityTerm {
    #[inline(always)]
    fn rate(&self, _: Vec3A, _: f32, _: Vec3A, _: f32, _: f32, _: f32) -> f32 {
        0.0
    }
}

#[derive(Clone, Copy, Debug)]
pub struct DensityDiffusion {
    /// `2·δ·h·c0`, m²/s.
    coef: f32,
    /// `0.01·h²`.
    eps2: f32,
    /// `ρ0·g/c0²` (a vector, kg/m⁴): `ρ_ji^H = hyd·(x_j − x_i)`.
    hyd: Vec3A,
}

impl DensityDiffusion {
    /// `delta` dimensionless (0.1 is usual), `h` smoothing length, `c0` speed of sound,
    /// `rho0` rest density, `g` gravity (zero without gravity).
    pub fn new(delta: f32, h: f32, c0: f32, rho0: f32, g: glam::Vec3) -> Self {
        Self {
            coef: 2.0 * delta * h * c0,
            eps2: 0.01 * h * h,
            hyd: Vec3A::from(g) * (rho0 / (c0 * c0)),
        }
    }
}

impl DensityTerm for DensityDiffusion {
    #[inline(always)]
    fn rate(&self, d: Vec3A, r2: f32, grad: Vec3A, rho_i: f32, rho_j: f32, m_j: f32) -> f32 {
        // x_ji = −d; at rest ρ_j − ρ_i = ρ0·g·x_ji/c0² (g points down, so deeper is denser).
        let x_ji = -d;
        let hydro = self.hyd.dot(x_ji);
        self.coef * ((rho_j - rho_i) - hydro) * x_ji.dot(grad) / (r2 + self.eps2) * (m_j / rho_j)
    }
}
