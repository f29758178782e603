//! Effects: one small type per file, named after the model it implements. A scene declares
//! the effects it wants; the world's step is assembled from those alone.
//!
//! Pair effects (computed inside the one SPH neighbour pass) implement [`PairTerm`] and are
//! dispatched statically: the pass is monomorphised for the scene's choice, so an effect that
//! is not declared has no code in the particle loop. Body effects act per particle in their
//! own stage.
//!
//! Each effect declares the per-particle state it needs beyond the solver's own
//! ([`StateNeed`]); the world allocates it only when the effect is declared.

pub mod artificial_viscosity;
pub mod density_diffusion;
pub mod gravity;
pub mod surface_tension;
pub mod timed_force;
pub mod xsph;

pub use artificial_viscosity::ArtificialViscosity;
pub use density_diffusion::{DensityDiffusion, DensityTerm, NoDensityTerm};
pub use gravity::Gravity;
pub use surface_tension::SurfaceTension;
pub use timed_force::TimedForce;
pub use xsph::Xsph;

use glam::Vec3A;

/// What a pair term sees of one fluid–fluid pair `(i, j)` within the kernel's support.
#[derive(Clone, Copy, Debug)]
pub struct Pair {
    /// `x_i − x_j`, metres.
    pub d: Vec3A,
    /// `|x_i − x_j|²`.
    pub r2: f32,
    /// `|x_i − x_j|`, metres.
    pub r: f32,
    /// `v_i − v_j`, m/s.
    pub v: Vec3A,
    /// Densities of `i` and `j`, kg/m³.
    pub rho_i: f32,
    pub rho_j: f32,
    /// Mass of `j`, kg.
    pub m_j: f32,
    /// `∇_i W_ij`.
    pub grad: Vec3A,
    /// Grid-order indices of `i` and `j` (into per-particle state gathered in grid order, such
    /// as the surface normals).
    pub ki: usize,
    pub kj: usize,
}

/// An acceleration contributed by each neighbour, summed inside the SPH pass.
pub trait PairTerm: Copy + Send + Sync {
    /// Whether the term also smooths velocities ([`PairTerm::smoothing`]); when false the pass
    /// keeps no velocity correction at all.
    const SMOOTHS: bool = false;
    /// Acceleration on `i` due to `j`, m/s².
    fn accel(&self, pair: &Pair) -> Vec3A;
    /// Velocity correction on `i` due to `j` (XSPH), m/s; summed over neighbours and applied
    /// before the kick. Only read when [`PairTerm::SMOOTHS`].
    #[inline(always)]
    fn smoothing(&self, _pair: &Pair) -> Vec3A {
        Vec3A::ZERO
    }
}

/// Two pair terms summed: the pass is monomorphised for the pair, so each part costs only
/// what it computes.
impl<A: PairTerm, B: PairTerm> PairTerm for (A, B) {
    const SMOOTHS: bool = A::SMOOTHS || B::SMOOTHS;
    #[inline(always)]
    fn accel(&self, pair: &Pair) -> Vec3A {
        self.0.accel(pair) + self.1.accel(pair)
    }
    #[inline(always)]
    fn smoothing(&self, pair: &Pair) -> Vec3A {
        self.0.smoothing(pair) + self.1.smoothing(pair)
    }
}

/// Per-particle state an effect needs beyond the solver's own, allocated only when the effect
/// is declared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateNeed {
    /// What is stored, e.g. `surface normals`.
    pub what: &'static str,
    /// Bytes per particle.
    pub bytes_per_particle: usize,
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

/// The effects a scene declared, as the step applies them (`None`: not declared, costs nothing).
#[derive(Clone, Debug, Default)]
pub struct Declared {
    pub gravity: Option<Gravity>,
    pub viscosity: Option<ArtificialViscosity>,
    pub xsph: Option<Xsph>,
    /// Surface tension's `γ` (`effects.surface_tension`).
    pub surface_tension: Option<f32>,
    pub diffusion: Option<DensityDiffusion>,
    pub wall_friction: Option<ArtificialViscosity>,
}
