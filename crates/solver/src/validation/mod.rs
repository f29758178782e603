//! Measuring a run against published references: the knobs a configuration sets, the error
//! measures and the measured runs the accuracy study (the application's `macsph study`) and the
//! validation tests are built from.
//!
//! - [`reference`]: loading the published reference data (embedded, or from a folder);
//! - [`errors`]: the error measures, pure functions of sampled series;
//! - [`measure`]: running one configuration of a scene and measuring it;
//! - [`Setting`]: one knob set to one value, applied to a scene.

pub mod errors;
pub mod measure;
pub mod reference;

use crate::mac::PoissonSolver;
use crate::scene::{Mode, SceneSpec};

/// One knob set to one value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setting {
    /// Particle spacing, metres. `h` keeps its ratio to the spacing, and a quasi-2D scene keeps
    /// its thickness in particle layers.
    Spacing(f32),
    /// MAC cells along each side of the (square) cavity; markers at two per cell and axis, and
    /// two cells of thickness.
    Cells(usize),
    /// The MAC cell edge `mac.cell_size`, metres.
    CellSize(f64),
    /// Solver mode.
    Mode(Mode),
    /// The mixed model's SPH/MIXA limit below the initial surface, metres.
    MixedDepth(f32),
    /// The thin band's thickness under each column's surface (`[mixed] thickness`), metres.
    Thickness(f32),
    /// The pressure Poisson solver.
    Poisson(PoissonSolver),
    /// The Poisson solver's relative residual tolerance.
    Tolerance(f64),
    /// Courant factor: SPH's `time.cfl`, or the grid's `mac.cfl` in `mac` mode.
    Cfl(f32),
    /// Upper bound on the step `time.max_dt`, seconds.
    MaxDt(f32),
    /// SPH's numerical speed of sound, m/s.
    SoundSpeed(f32),
    /// The smoothing kernel's shape (`particles.kernel`).
    Kernel(crate::kernel::Shape),
    /// The mixed model's band: following the surface (`[mixed.follow]` with its defaults
    /// unless the scene gives its own) or held at `l`.
    Band(bool),
}

impl Setting {
    /// The knob's name (a CSV value).
    pub fn knob(&self) -> &'static str {
        match self {
            Setting::Spacing(_) => "spacing",
            Setting::Cells(_) => "cells",
            Setting::CellSize(_) => "cell_size",
            Setting::Mode(_) => "mode",
            Setting::MixedDepth(_) => "mixed_depth",
            Setting::Thickness(_) => "thickness",
            Setting::Poisson(_) => "poisson",
            Setting::Tolerance(_) => "tolerance",
            Setting::Cfl(_) => "cfl",
            Setting::MaxDt(_) => "max_dt",
            Setting::SoundSpeed(_) => "speed_of_sound",
            Setting::Kernel(_) => "kernel",
            Setting::Band(_) => "band",
        }
    }

    /// The value, as written in the CSV and the table.
    pub fn value(&self) -> String {
        match self {
            Setting::Spacing(s) => format!("{s}"),
            Setting::Cells(n) => format!("{n}"),
            Setting::CellSize(c) => format!("{c}"),
            Setting::Mode(m) => m.name().to_string(),
            Setting::MixedDepth(d) | Setting::Thickness(d) => format!("{d}"),
            Setting::Poisson(p) => poisson_name(*p).to_string(),
            Setting::Tolerance(t) => format!("{t:e}"),
            Setting::Cfl(c) => format!("{c}"),
            Setting::MaxDt(d) => format!("{d:e}"),
            Setting::SoundSpeed(c) => format!("{c}"),
            Setting::Kernel(k) => k.name().to_string(),
            Setting::Band(true) => "follow".to_string(),
            Setting::Band(false) => "fixed".to_string(),
        }
    }

    /// Apply to a scene. `layers_z`: the particle layers across a quasi-2D scene's thickness.
    pub fn apply(&self, spec: &mut SceneSpec, layers_z: Option<u32>) {
        match *self {
            Setting::Spacing(s) => {
                let ratio = spec.particles.h() / spec.particles.spacing;
                spec.particles.spacing = s;
                spec.particles.h = Some(ratio * s);
                if let Some(n) = layers_z {
                    set_thickness(spec, n as f32 * s);
                }
            }
            Setting::Cells(n) => {
                let c = &spec.container;
                let cell = (c.max[0] - c.min[0]) / n as f32;
                spec.mac.cell_size = Some(cell as f64);
                spec.particles.spacing = 0.5 * cell;
                spec.particles.h = None;
                set_thickness(spec, 2.0 * cell);
            }
            Setting::CellSize(c) => spec.mac.cell_size = Some(c),
            Setting::Mode(m) => spec.mode = m,
            Setting::MixedDepth(d) => {
                spec.mixed = Some(crate::scene::MixedParams {
                    limit: None,
                    depth: Some(d),
                    follow: spec.mixed.and_then(|m| m.follow),
                    thickness: None,
                    calm_speed: spec.mixed.and_then(|m| m.calm_speed),
                })
            }
            Setting::Thickness(t) => {
                spec.mixed = Some(crate::scene::MixedParams {
                    thickness: Some(t),
                    ..Default::default()
                })
            }
            Setting::Poisson(p) => spec.mac.poisson = p,
            Setting::Tolerance(t) => spec.mac.tolerance = t,
            Setting::Cfl(c) if spec.mode == Mode::Mac => spec.mac.cfl = c as f64,
            Setting::Cfl(c) => spec.time.cfl = c,
            Setting::MaxDt(d) => spec.time.max_dt = d,
            Setting::SoundSpeed(c) => {
                spec.fluid.speed_of_sound = Some(c);
                spec.fluid.p0 = None;
            }
            Setting::Kernel(k) => spec.particles.kernel = k,
            Setting::Band(follow) => {
                if let Some(m) = spec.mixed.as_mut() {
                    m.follow = follow.then(|| m.follow.unwrap_or_default());
                }
            }
        }
    }
}

/// The scene-file spelling of a Poisson solver.
pub fn poisson_name(p: PoissonSolver) -> &'static str {
    match p {
        PoissonSolver::Sor => "sor",
        PoissonSolver::Pcg => "pcg",
        PoissonSolver::Mgpcg => "mgpcg",
    }
}

/// Make a quasi-2D scene `t` metres thick in z: the container, every box block, and the gauges
/// at mid-thickness.
fn set_thickness(spec: &mut SceneSpec, t: f32) {
    let z0 = spec.container.min[2];
    spec.container.max[2] = z0 + t;
    for b in spec.blocks.iter_mut() {
        if let Some(bx) = b.box_.as_mut() {
            bx.min[2] = z0;
            bx.max[2] = z0 + t;
        }
    }
    for g in spec.gauges.iter_mut() {
        g.z = z0 + 0.5 * t;
    }
}
