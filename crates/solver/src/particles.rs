//! Flat structure-of-arrays particle storage shared by the SPH solver, the MAC markers and
//! the coupling. One index per particle; every array has the same length.

use std::marker::PhantomData;

use glam::Vec3;
use rayon::prelude::*;

/// Which solver moves a particle (figure 3 of the paper, from the surface down).
#[repr(u8)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ParticleClass {
    /// Above the limit `l`: full SPH.
    #[default]
    Sph = 0,
    /// The `2h` band under `l`: blend of SPH and MAC velocities (eq. 11).
    MixA = 1,
    /// The `2h` band under MIXA: moved by the grid, carries SPH data taken from it (eq. 10).
    MixB = 2,
    /// Deeper: a massless marker moved by the grid.
    Mac = 3,
}

impl ParticleClass {
    pub const ALL: [ParticleClass; 4] = [Self::Sph, Self::MixA, Self::MixB, Self::Mac];
    /// Lower-case name used in entity paths and metric columns.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sph => "sph",
            Self::MixA => "mixa",
            Self::MixB => "mixb",
            Self::Mac => "mac",
        }
    }
    /// Particles whose state is advanced by the SPH equations (SPH and MIXA).
    pub fn is_sph_treated(self) -> bool {
        matches!(self, Self::Sph | Self::MixA)
    }
    /// Particles that take part in SPH sums (as particles or as neighbours).
    pub fn in_sph_sums(self) -> bool {
        !matches!(self, Self::Mac)
    }
}

/// All particles of a run, structure of arrays.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    /// Stable identity (index at creation); survives reordering.
    pub id: Vec<u32>,
    /// Position at the whole step `n`, metres.
    pub x: Vec<Vec3>,
    /// Velocity at the half step `n − 1/2` (leap-frog), m/s.
    pub v_half: Vec<Vec3>,
    /// Velocity estimated at the whole step `n`, m/s.
    pub v: Vec<Vec3>,
    /// Acceleration at step `n`, m/s².
    pub a: Vec<Vec3>,
    /// Density, kg/m³.
    pub rho: Vec<f32>,
    /// Density rate from the continuity equation between fluid particles, kg/(m³·s).
    pub drho: Vec<f32>,
    /// The walls' kernel gradient `Σ_b ψ_b ∇W_ib` at `x`, kg/m⁴: the walls' part of the
    /// continuity rate is `2 v·wall_grad`, taken with the velocity that drifts the particle.
    pub wall_grad: Vec<Vec3>,
    /// Pressure (Tait, eq. 6), Pa.
    pub p: Vec<f32>,
    /// Mass, kg.
    pub mass: Vec<f32>,
    /// Class (which solver moves the particle).
    pub class: Vec<ParticleClass>,
    /// Bit `k` set when the particle belongs to particle set `k`.
    pub sets: Vec<u64>,
    /// Markers the grid moves only every few steps (deep MAC markers, mixed mode): simulated time
    /// since their position was last advanced, seconds. 0 for every other particle.
    pub lag: Vec<f32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append one particle at rest.
    pub fn push(&mut self, x: Vec3, rho: f32, mass: f32, sets: u64) {
        self.id.push(self.x.len() as u32);
        self.x.push(x);
        self.v_half.push(Vec3::ZERO);
        self.v.push(Vec3::ZERO);
        self.a.push(Vec3::ZERO);
        self.rho.push(rho);
        self.drho.push(0.0);
        self.wall_grad.push(Vec3::ZERO);
        self.p.push(0.0);
        self.mass.push(mass);
        self.class.push(ParticleClass::Sph);
        self.sets.push(sets);
        self.lag.push(0.0);
    }

    /// Reorder every array by `order` (new index `k` takes old index `order[k]`).
    pub fn permute(&mut self, order: &[u32], scratch: &mut PermuteScratch) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[u32], tmp: &mut Vec<T>) {
            use rayon::prelude::*;
            tmp.clear();
            tmp.par_extend(order.par_iter().map(|&o| v[o as usize]));
            std::mem::swap(v, tmp);
        }
        debug_assert_eq!(order.len(), self.len());
        apply(&mut self.id, order, &mut scratch.u32s);
        apply(&mut self.x, order, &mut scratch.vec3s);
        apply(&mut self.v_half, order, &mut scratch.vec3s);
        apply(&mut self.v, order, &mut scratch.vec3s);
        apply(&mut self.a, order, &mut scratch.vec3s);
        apply(&mut self.rho, order, &mut scratch.f32s);
        apply(&mut self.drho, order, &mut scratch.f32s);
        apply(&mut self.wall_grad, order, &mut scratch.vec3s);
        apply(&mut self.p, order, &mut scratch.f32s);
        apply(&mut self.mass, order, &mut scratch.f32s);
        apply(&mut self.class, order, &mut scratch.classes);
        apply(&mut self.sets, order, &mut scratch.u64s);
        apply(&mut self.lag, order, &mut scratch.f32s);
    }
}

/// Reusable buffers for [`Particles::permute`], so reordering allocates nothing per step.
#[derive(Default, Debug)]
pub struct PermuteScratch {
    u32s: Vec<u32>,
    u64s: Vec<u64>,
    f32s: Vec<f32>,
    vec3s: Vec<Vec3>,
    classes: Vec<ParticleClass>,
}

/// Writes from a parallel loop into elements of one slice that no two iterations share: a
/// particle array written through a list that holds each particle index once (the class lists,
/// the neighbour grid's order). It holds the slice's mutable borrow for its lifetime; that each
/// index is in bounds and written by one iteration only is the caller's promise (checked in debug
/// builds for the bound), so the hot loops that use it carry no panic.
pub(crate) struct DisjointWrites<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: PhantomData<&'a mut [T]>,
}

impl<'a, T> DisjointWrites<'a, T> {
    pub(crate) fn new(slice: &'a mut [T]) -> Self {
        Self {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _slice: PhantomData,
        }
    }

    /// The element at `k`.
    ///
    /// # Safety
    /// `k` is in bounds, and no other iteration of the loop touches element `k` while the
    /// reference lives.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn at(&self, k: usize) -> &mut T {
        debug_assert!(k < self.len, "index {k} out of {} elements", self.len);
        // SAFETY: in bounds and exclusive by the caller's promise.
        unsafe { &mut *self.ptr.add(k) }
    }
}

// SAFETY: the slice is borrowed mutably for `'a`, and the writes through it are disjoint by the
// promise of `at`.
unsafe impl<T: Send> Sync for DisjointWrites<'_, T> {}
unsafe impl<T: Send> Send for DisjointWrites<'_, T> {}

/// `Σ_{i < n} f(i)` in parallel, the same to the last bit on every run and thread count: each
/// block of [`FIXED_SUM_BLOCK`] indices is summed in order, then the blocks in order (rayon's own
/// `sum` splits where threads steal work, so its rounding varies from run to run). For
/// diagnostics (energies, masses), not hot loops: it collects one value per block.
pub fn fixed_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let blocks: Vec<f64> = (0..n.div_ceil(FIXED_SUM_BLOCK))
        .into_par_iter()
        .map(|b| {
            let end = ((b + 1) * FIXED_SUM_BLOCK).min(n);
            (b * FIXED_SUM_BLOCK..end).map(&f).sum()
        })
        .collect();
    blocks.iter().sum()
}

/// Indices per block of [`fixed_sum`].
pub const FIXED_SUM_BLOCK: usize = 4096;
