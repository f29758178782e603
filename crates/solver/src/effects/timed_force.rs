//! An animator's force on a particle set: a uniform acceleration on every particle of the set,
//! on until a simulated time or until stopped. Forces come from the scene's `[[force]]` script or
//! from a live control source ([`crate::control`]); at most one acts on a set at a time.
//!
//! SPH-treated particles (SPH, MIXA) take it as an acceleration. The grid takes it where it holds
//! the set's liquid: the fluid faces of every cell that holds a particle of the set, marker or
//! SPH-treated, get the velocity impulse `a·dt` before the grid step
//! ([`MacGrid::add_cell_impulse`]), so the push is a body force on the liquid round them. Why the
//! SPH-treated ones too: the grid's top fluid rows, between the MIXB band and the interface faces,
//! hold the same liquid as the particles over them but no marker; pushed through the markers
//! only, those rows stayed unpushed under a pushed band, and a standing wave rung by a push rang
//! its symmetric second mode twice as strongly as pure SPH's (the ends 5.6 % of the amplitude out
//! of mirror image, pure SPH's 2.9 %; now 2.3 %) and 0.5 points faster (docs/accuracy.md). The
//! work done is accumulated over the SPH-treated particles and over the grid's pushed faces, so
//! energy budgets can account for it.

use glam::Vec3;
use rayon::prelude::*;

use crate::mac::MacGrid;
use crate::particles::{ParticleClass, Particles};

/// The largest acceleration a force may give a set, m/s² (a scene's `[[force]]` or a command).
pub const MAX_ACCEL: f32 = 1000.0;

/// What a force is given as.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Push {
    /// An acceleration of every particle of the set, m/s² (added to gravity).
    Accel(Vec3),
    /// A total force, N, spread over the set's mass: every particle takes `F / M_set`, with
    /// `M_set` the set's mass when the command is applied.
    Newton(Vec3),
}

/// When a force ends.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Until {
    /// When stopped (`stop SET`) or replaced by another force on the set.
    Stopped,
    /// This long after it is applied, seconds of simulated time.
    For(f64),
    /// At this simulated time, seconds (the scene's script).
    At(f64),
}

#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimedForce {
    /// Name of the particle set it pushes.
    pub set: String,
    /// Membership bit of that set.
    pub bit: u64,
    /// Acceleration, m/s² (added to gravity).
    pub accel: Vec3,
    /// Simulated time it ends, seconds; `None`: until stopped.
    pub until: Option<f64>,
}

impl TimedForce {
    /// Whether the force acts at time `t`.
    pub fn active(&self, t: f64) -> bool {
        self.until.is_none_or(|u| t < u)
    }
}

/// A force of the scene's `[[force]]` script, waiting for its start.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Scripted {
    /// Simulated time it starts, seconds.
    pub start: f64,
    pub set: String,
    pub push: Push,
    pub until: Until,
}

/// The forces a run holds: the script still to start, the active forces (at most one per set, in
/// set order) and the grid push's scratch.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Forces {
    script: std::collections::VecDeque<Scripted>,
    active: Vec<TimedForce>,
    /// One flag per MAC cell ([`apply_to_grid`]).
    grid_flags: Vec<bool>,
    /// A live control source may start forces at any step (the step keeps its forces stage).
    live: bool,
}

impl Forces {
    /// The scene's script, in any order (kept by start time).
    pub fn new(mut script: Vec<Scripted>) -> Self {
        script.sort_by(|a, b| a.start.total_cmp(&b.start));
        Self {
            script: script.into(),
            ..Self::default()
        }
    }

    /// The script still to start, by start time.
    pub fn script(&self) -> impl Iterator<Item = &Scripted> {
        self.script.iter()
    }

    /// Active forces, in set order.
    pub fn active(&self) -> &[TimedForce] {
        &self.active
    }

    /// Whether a step may hold a force: a script still to start, or a live source.
    pub fn declared(&self) -> bool {
        self.live || !self.script.is_empty()
    }

    /// Whether a live control source may start forces.
    pub fn is_live(&self) -> bool {
        self.live
    }

    /// A live control source may start forces from now on.
    pub fn declare_live(&mut self) {
        self.live = true;
    }

    /// The next scripted force due at time `t`, taken off the script.
    pub fn next_due(&mut self, t: f64) -> Option<Scripted> {
        if self.script.front().is_some_and(|s| t >= s.start) {
            self.script.pop_front()
        } else {
            None
        }
    }

    /// End the forces whose time is over at `t`; returns their sets' names.
    pub fn end_expired(&mut self, t: f64) -> Vec<String> {
        let mut ended = Vec::new();
        self.active.retain(|f| {
            let on = f.active(t);
            if !on {
                ended.push(f.set.clone());
            }
            on
        });
        ended
    }

    /// Drop the script's entries that end at or before `t` (a run continued from `t` under
    /// this script).
    pub fn drop_ended(&mut self, t: f64) {
        self.script
            .retain(|s| !matches!(s.until, Until::At(end) if end <= t));
    }

    /// Start `force`, replacing the force its set had.
    pub fn start(&mut self, force: TimedForce) {
        self.active.retain(|f| f.bit != force.bit);
        let at = self.active.partition_point(|f| f.bit < force.bit);
        self.active.insert(at, force);
    }

    /// Stop the force on the set of membership `bit`; false when none acted.
    pub fn stop(&mut self, bit: u64) -> bool {
        let before = self.active.len();
        self.active.retain(|f| f.bit != bit);
        self.active.len() != before
    }

    /// Stop every force; returns their sets' names.
    pub fn stop_all(&mut self) -> Vec<String> {
        self.active.drain(..).map(|f| f.set).collect()
    }

    /// [`apply_to_grid`] with the active forces.
    pub fn push_grid(&mut self, grid: &mut MacGrid, p: &Particles, dt: f64, rho0: f64) -> f64 {
        apply_to_grid(&self.active, grid, p, dt, rho0, &mut self.grid_flags)
    }
}

/// Add every force's acceleration to the SPH-treated particles of its set, in the order of
/// `forces` (a particle in two pushed sets takes both).
pub fn apply(forces: &[TimedForce], a: &mut [Vec3], sets: &[u64], class: &[ParticleClass]) {
    if forces.is_empty() {
        return;
    }
    a.par_iter_mut()
        .zip(sets.par_iter().zip(class.par_iter()))
        .with_min_len(4096)
        .for_each(|(a, (&s, c))| {
            if c.is_sph_treated() {
                for f in forces {
                    if s & f.bit != 0 {
                        *a += f.accel;
                    }
                }
            }
        });
}

/// Push the grid's share of each force's set: the impulse `a·dt` on the fluid faces of the cells
/// holding any of its particles (the grid-moved MIXB and MAC markers, and the SPH-treated
/// particles over the grid's top fluid rows). Returns the work done on the grid's liquid of
/// density `rho0`, J ([`MacGrid::add_cell_impulse`]), which energy budgets add to the particles'.
/// `flags` is scratch (one per grid cell).
pub fn apply_to_grid(
    forces: &[TimedForce],
    grid: &mut MacGrid,
    p: &Particles,
    dt: f64,
    rho0: f64,
    flags: &mut Vec<bool>,
) -> f64 {
    let mut work = 0.0;
    for f in forces {
        flags.clear();
        flags.resize(grid.cell_count(), false);
        let mut any = false;
        for i in 0..p.len() {
            if p.sets[i] & f.bit != 0 {
                if let Some([ci, cj, ck]) = grid.cell_of(p.x[i].as_dvec3()) {
                    flags[grid.index(ci, cj, ck)] = true;
                    any = true;
                }
            }
        }
        if any {
            work += rho0 * grid.add_cell_impulse(flags, f.accel.as_dvec3() * dt);
        }
    }
    work
}

/// The work done in a leap-frog step of `dt` on the SPH-treated particles the forces pushed,
/// `Σ m_i a·v_i·dt` with `v` the half-step velocity that drifts them (force times
/// displacement), J.
pub fn work(forces: &[TimedForce], p: &Particles, dt: f32) -> f64 {
    if forces.is_empty() {
        return 0.0;
    }
    crate::particles::fixed_sum(p.len(), |i| {
        if !p.class[i].is_sph_treated() {
            return 0.0;
        }
        let (v, m, s) = (p.v_half[i], p.mass[i], p.sets[i]);
        forces
            .iter()
            .filter(|f| s & f.bit != 0)
            .map(|f| m as f64 * f.accel.dot(v) as f64 * dt as f64)
            .sum()
    })
}
