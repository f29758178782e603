//! Pressure probes: the pressure at a point, every step, as a laboratory's sensor reads it.
//!
//! Where particles carry the liquid (SPH, and in `mixed` the SPH and MIXA classes), a Shepard-
//! normalised kernel interpolation over the SPH-treated particles `j` around the point `x`,
//! each particle's pressure carried to the point along gravity as the walls carry it
//! ([`crate::sph::boundary`], Akinci et al. 2012's mirroring):
//!
//! `p(x) = Σ_j V_j W_j (p_j + ρ_j g·(x − x_j)) / Σ_j V_j W_j`, `V_j = m_j/ρ_j`.
//!
//! Why carried: the particles a probe on a floor or a wall sees lie about `h` inside the liquid,
//! and their plain average reads that much less depth (5 % of a 0.2 m tank at `h` = 0.015 m);
//! carried, a tank at rest reads `ρ·g·depth` at the floor. The point is dry, and reads 0 Pa
//! (gauge pressure), when the liquid fills less than half of its kernel's open part,
//! `Σ_j V_j W_j / (1 − Σ_b (ψ_b/ρ0) W_b) < ½` over wall particles `b`: the gauges' rule
//! ([`crate::gauge`]), which also lets a probe on a wall, or in a corner, read the liquid beside
//! it.
//!
//! Where the grid carries the liquid (mode `mac`, and in `mixed` where the point's class is MIXB
//! or MAC), `ρ0` times the grid's kinematic pressure interpolated trilinearly from the cell
//! centres ([`MacGrid::pressure_at`]) at the point drawn into the box of the cell centres, and
//! carried from there along gravity: a probe on the container's faces, edges or corners reads
//! the cells beside it (a wall's condition at rest, `∂p/∂n = ρ0·g·n`), not the ghost layer.
//!
//! A probe with a `filter` of `T` seconds reports the mean of its readings over the last `T`
//! seconds of simulated time (each step's reading weighted by its `dt`), as a sensor sampled at
//! `1/T` reads; without one, the reading of the step.

use std::collections::VecDeque;

use glam::{DVec3, Vec3};

use crate::kernel::Kernel;
use crate::mac::MacGrid;
use crate::particles::{ParticleClass, Particles};
use crate::scene::ProbeSpec;
use crate::sph::boundary::Boundary;
use crate::sph::grid::NeighbourGrid;

/// Who carries the liquid at a probe's point this step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Carrier {
    /// The SPH-treated particles.
    Particles,
    /// The MAC grid.
    Grid,
}

/// What a probe reads besides the particles, for one step.
#[derive(Clone, Copy)]
pub struct ProbeFrame<'a> {
    pub kernel: &'a Kernel,
    /// The neighbour grid of the SPH-treated particles (indices into the particles).
    pub grid: &'a NeighbourGrid,
    /// Rest density `ρ0`, kg/m³.
    pub rho0: f32,
    /// Gravity, m/s² (zero without gravity).
    pub gravity: Vec3,
    /// The MAC grid (`mac` and `mixed` modes).
    pub mac: Option<&'a MacGrid>,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Probe {
    pub name: String,
    pub at: Vec3,
    /// Averaging window, seconds (0: none).
    pub filter: f64,
    /// The open part of the point's kernel, `1 − Σ_b (ψ_b/ρ0) W_b` (the walls are static).
    open: f64,
    /// The readings inside the window: `(time, dt, pressure)`.
    window: VecDeque<(f64, f64, f64)>,
    /// The reported pressure, Pa.
    value: f64,
}

impl Probe {
    /// The probe `spec` beside the walls of `boundary`, for a liquid of rest density `rho0`.
    pub fn new(spec: &ProbeSpec, boundary: &Boundary, kernel: &Kernel, rho0: f32) -> Self {
        let at = Vec3::from(spec.at);
        let wall: f32 = (boundary.packed.iter())
            .map(|b| {
                let r2 = (b.truncate() - at).length_squared();
                if r2 < kernel.support2 {
                    b.w / rho0 * kernel.w(r2.sqrt())
                } else {
                    0.0
                }
            })
            .sum();
        Self {
            name: spec.name.clone(),
            at,
            filter: spec.filter.unwrap_or(0.0),
            open: (1.0 - wall as f64).max(1e-6),
            window: VecDeque::new(),
            value: 0.0,
        }
    }

    /// The reported pressure, Pa (the last step's, or its window's mean).
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Read the pressure of the state at `time`, of a step of `dt` seconds (its weight in the
    /// filter's mean), carried by `carrier`.
    pub fn read(
        &mut self,
        p: &Particles,
        frame: &ProbeFrame,
        carrier: Carrier,
        time: f64,
        dt: f64,
    ) {
        let now = match (carrier, frame.mac) {
            (Carrier::Grid, Some(g)) => grid_pressure(g, self.at, frame),
            _ => self.interpolate(p, frame),
        };
        if self.filter <= 0.0 {
            self.value = now;
            return;
        }
        self.window.push_back((time, dt, now));
        while self
            .window
            .front()
            .is_some_and(|&(t, _, _)| t <= time - self.filter)
        {
            self.window.pop_front();
        }
        let (sum, span) = self
            .window
            .iter()
            .fold((0.0, 0.0), |(s, w), &(_, dt, v)| (s + v * dt, w + dt));
        self.value = if span > 0.0 { sum / span } else { now };
    }

    /// The particles' reading at the point, Pa (see the module documentation).
    pub fn interpolate(&self, p: &Particles, frame: &ProbeFrame) -> f64 {
        let k = frame.kernel;
        let x = self.at;
        let (mut num, mut den) = (0.0f64, 0.0f64);
        frame.grid.for_each_candidate(x, |j| {
            let j = j as usize;
            let d = x - p.x[j];
            let r2 = d.length_squared();
            if r2 < k.support2 && p.class[j].is_sph_treated() {
                let vw = (p.mass[j] / p.rho[j] * k.w(r2.sqrt())) as f64;
                let carried = p.p[j] + p.rho[j] * frame.gravity.dot(d);
                num += vw * carried as f64;
                den += vw;
            }
        });
        if den / self.open < 0.5 {
            0.0
        } else {
            num / den
        }
    }
}

/// The grid's pressure at `x`, Pa: interpolated at `x` drawn into the box of the grid's cell
/// centres, and carried from there to `x` along gravity (a wall's condition at rest,
/// `∂p/∂n = ρ0·g·n`), so that a probe on the container's faces, edges and corners reads the
/// cells beside it rather than the ghost layer's.
fn grid_pressure(g: &MacGrid, x: Vec3, frame: &ProbeFrame) -> f64 {
    let (lo, hi) = g.bounds();
    let half = DVec3::splat(0.5 * g.cell_size());
    let x = x.as_dvec3();
    let inner = x.clamp(lo + half, hi - half);
    let rho0 = frame.rho0 as f64;
    rho0 * (g.pressure_at(inner) + frame.gravity.as_dvec3().dot(x - inner))
}

/// Who carries the liquid at `x` in a mixed run whose band classifies it as `class`.
pub fn carrier_of(class: ParticleClass) -> Carrier {
    match class {
        ParticleClass::Sph | ParticleClass::MixA => Carrier::Particles,
        ParticleClass::MixB | ParticleClass::Mac => Carrier::Grid,
    }
}
