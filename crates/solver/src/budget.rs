//! The energy budget the checks stage keeps in every run, in every mode: a run that gains more
//! energy than its forces gave it stops, as a blow-up does.
//!
//! - `sph`, `mixed`: `E = Σ ½ m|v|² + Σ m(−g·x) + Σ m e(ρ)` over every particle, `v` the
//!   whole-step velocity, `e` the elastic energy of compression (eq. 6, [`Tait::elastic_energy`]).
//!   MAC markers count at the density they carry: a marker that rises into the SPH sums takes the
//!   grid's pressure and its density, and counted only from then on its compression would be a
//!   gain;
//! - `mac`: `E = ρ0·½ Σ u² h³` over the grid's unknown faces (a filled, closed box's potential
//!   energy does not change).
//!
//! The budget is `E ≤ E0 + W + τ·S`: `W` the work of the animator's forces (on particles, and on
//! the grid as impulses) and of a moving lid ([`crate::mac::MacGrid::lid_power`]), `S` the run's
//! energy scale `E_kin,0 + (E_pot,0 − E_pot,floor) + E_el,0 + max |W|` (all the mechanical energy
//! the run has had, the potential energy counted from the container's lowest point), at least
//! `½ M (0.01 c0)²`, and `τ` = [`ENERGY_TOLERANCE`]. Leap-frog's whole-step kinetic energy is an
//! estimate (`v^{n+1/2} + ½dt·a^n`) and wobbles at O(dt²) around the conserved one; the
//! tolerance covers that and no more (the hard cases stay under a tenth of it).
//!
//! Surface tension releases the surface's energy, which the budget does not hold: with
//! `effects.surface_tension` declared the budget is kept (the `energy_excess` metric) but a
//! gain does not stop the run.

use glam::Vec3;
use rayon::prelude::*;

use crate::particles::{Particles, FIXED_SUM_BLOCK};
use crate::sph::Tait;

/// How far `E` may exceed `E0 + W`, as a fraction of the run's energy scale.
pub const ENERGY_TOLERANCE: f64 = 1e-3;

/// The share of the tolerance by which the excess may rise above its lowest before the run counts
/// as gaining energy ([`EnergyBudget::rising`]).
const RISING: f64 = 0.5;

/// The floor of the energy scale, as a speed over the speed of sound: a run with no energy to
/// speak of (at rest, no gravity) is judged against the kinetic energy of all its mass at 1 % of
/// `c0`, the scale of its compressibility's own motion.
const SCALE_FLOOR_MACH: f64 = 0.01;

/// The energy a run started with and what it has been given since.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct EnergyBudget {
    /// `E0`, J.
    start: f64,
    /// The forces' work at the start (a budget restarted during a run), J.
    work0: f64,
    /// `E_kin,0 + (E_pot,0 − E_pot,floor) + E_el,0`, J (floored).
    base_scale: f64,
    /// `max |W|` so far, J.
    max_work: f64,
    /// The last check's `E`, J, and `(E − E0 − W)/S`.
    energy: f64,
    excess: f64,
    /// The lowest `(E − E0 − W)/S` so far.
    lowest: f64,
    /// Whether a gain stops the run (not with surface tension).
    enforced: bool,
    /// Per block of [`FIXED_SUM_BLOCK`] particles: the block's energy (scratch).
    blocks: Vec<f64>,
}

/// What the scale of a run is made of at its start, J.
#[derive(Clone, Copy, Debug)]
pub struct Start {
    /// `E0`.
    pub energy: f64,
    /// `E_kin,0 + (E_pot,0 − E_pot,floor) + E_el,0`.
    pub scale: f64,
    /// `½ M (0.01 c0)²`.
    pub floor: f64,
    /// The forces' work since the run began, J (0 at its start).
    pub work: f64,
}

/// A step whose energy exceeds the budget.
#[derive(Clone, Copy, Debug)]
pub struct Gain {
    pub energy: f64,
    pub start: f64,
    pub work: f64,
    pub scale: f64,
    pub excess: f64,
}

/// The floor of the energy scale for a liquid of mass `mass` (kg) and speed of sound `c0`
/// (m/s), J.
pub fn scale_floor(mass: f64, c0: f64) -> f64 {
    0.5 * mass * (SCALE_FLOOR_MACH * c0).powi(2)
}

impl EnergyBudget {
    pub fn new(start: Start, enforced: bool) -> Self {
        Self {
            start: start.energy,
            work0: start.work,
            base_scale: start.scale.max(start.floor),
            max_work: 0.0,
            energy: start.energy,
            excess: 0.0,
            lowest: 0.0,
            enforced,
            blocks: Vec::new(),
        }
    }

    /// The energy of the particles `p` under gravity `g` (m/s²) and the equation of state
    /// `tait`, J: the sum above, in a fixed order (independent of the thread count).
    pub fn particle_energy(&mut self, p: &Particles, g: Vec3, tait: &Tait) -> f64 {
        let g = g.as_dvec3();
        let n = p.len();
        (0..n.div_ceil(FIXED_SUM_BLOCK))
            .into_par_iter()
            .map(|b| {
                let end = ((b + 1) * FIXED_SUM_BLOCK).min(n);
                (b * FIXED_SUM_BLOCK..end)
                    .map(|i| {
                        let m = p.mass[i] as f64;
                        m * (0.5 * p.v[i].length_squared() as f64 - g.dot(p.x[i].as_dvec3())
                            + tait.elastic_energy(p.rho[i]))
                    })
                    .sum::<f64>()
            })
            .collect_into_vec(&mut self.blocks);
        self.blocks.iter().sum()
    }

    /// Records this step's energy `energy` and the forces' work since the start `work` (J);
    /// the gain, if it exceeds the budget and gains are enforced.
    pub fn check(&mut self, energy: f64, work: f64) -> Option<Gain> {
        let work = work - self.work0;
        self.max_work = self.max_work.max(work.abs());
        let scale = self.base_scale + self.max_work;
        self.energy = energy;
        self.excess = (energy - self.start - work) / scale;
        self.lowest = self.lowest.min(self.excess);
        (self.enforced && self.excess > ENERGY_TOLERANCE).then_some(Gain {
            energy,
            start: self.start,
            work,
            scale,
            excess: self.excess,
        })
    }

    /// `(E − E0 − W)/S` at the last check (negative: dissipated).
    pub fn excess(&self) -> f64 {
        self.excess
    }

    /// How far `(E − E0 − W)/S` has risen above its lowest: a liquid under no force but the
    /// budget's only loses energy, so a rise is the scheme's own gain.
    pub fn rise(&self) -> f64 {
        self.excess - self.lowest
    }

    /// Whether the run is gaining energy: its rise above half the tolerance, well above
    /// leap-frog's wobble (the hard cases' largest excess is 6·10⁻⁵).
    pub fn rising(&self) -> bool {
        self.rise() > RISING * ENERGY_TOLERANCE
    }

    /// `E` at the last check, J.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// Whether a gain beyond the tolerance stops the run.
    pub fn enforced(&self) -> bool {
        self.enforced
    }
}

impl std::fmt::Display for Gain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "energy {:.6} J exceeds its start {:.6} J plus the forces' work {:.6} J by {:.3} % \
             of the run's energy scale {:.6} J (tolerance {} %)",
            self.energy,
            self.start,
            self.work,
            100.0 * self.excess,
            self.scale,
            100.0 * ENERGY_TOLERANCE
        )
    }
}
