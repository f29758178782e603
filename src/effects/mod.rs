//! Effects: one small type per file, named after the model it implements. A scene declares
//! the effects it wants; the world's step is assembled from those alone.
//!
//! Pair effects (computed inside the one SPH neighbour pass) implement [`PairTerm`] and are
//! dispatched statically: the pass is monomorphised for the scene's choice, so an effect that
//! is not declared has no code in the particle loop. Body effects act per particle in their
//! own stage.

pub mod artificial_viscosity;
pub mod density_diffusion;
pub mod gravity;
pub mod timed_force;

pub use artificial_viscosity::ArtificialViscosity;
pub use density_diffusion::{DensityDiffusion, DensityTerm, NoDensityTerm};
pub use gravity::Gravity;
pub use timed_force::TimedForce;

use glam::Vec3A;

/// What a pair term sees of one fluid–fluid pair `(i, j)` within the kernel's support.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// `x_i − x_j`, metres.
    pub d: Vec3A,
    /// `|x_i − x_j|²`.
    pub r2: f32,
    /// `v_i − v_j`, m/s.
    pub v: Vec3A,
    /// Densities of `i` and `j`, kg/m³.
    pub rho_i: f32,
    pub rho_j: f32,
    /// Mass of `j`, kg.
    pub m_j: f32,
    /// `∇_i W_ij`.
    pub grad: Vec3A,
}

/// An acceleration contributed by each neighbour, summed inside the SPH pass.
pub trait PairTerm: Copy + Send + Sync {
    /// Acceleration on `i` due to `j`, m/s².
    fn accel(&self, pair: &Pair) -> Vec3A;
}

/// No pair term: compiles to nothing inside the pass.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoPairTerm;

impl PairTerm for NoPairTerm {
    #[inline(always)]
    fn accel(&self, _pair: &Pair) -> Vec3A {
        Vec3A::ZERO
    }
}
