//! The assembled step as a report (`macsph explain`, `macsph check`): each stage in order, what
//! put it there, the extra per-particle memory it costs, the active effects, and what the
//! observers compute only when someone asks for it. The descriptions live here, beside the
//! plan, and are written when asked for, never in the step.

use std::fmt;

use crate::effects::timed_force::{Push, Until};
use crate::effects::{SurfaceTension, Xsph};
use crate::scene::{Mode, ViscositySpec};
use crate::stage::{Stage, StageInfo};
use crate::world::World;

/// What a run of a scene will do each step, as assembled from its declarations.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Scene name.
    pub scene: String,
    pub mode: Mode,
    /// Fluid particles.
    pub particles: usize,
    /// The stages of one step, in order.
    pub stages: Vec<StageInfo>,
    /// Active effects and their parameters, one line each.
    pub effects: Vec<String>,
    /// Measurements made only for an observer that asks (metrics, frames), one line each.
    pub observers: Vec<String>,
}

impl Plan {
    /// The stages alone, in order.
    pub fn stage_list(&self) -> Vec<Stage> {
        self.stages.iter().map(|s| s.stage).collect()
    }

    /// The stage of a kind, if the step has it.
    pub fn stage(&self, stage: Stage) -> Option<&StageInfo> {
        self.stages.iter().find(|s| s.stage == stage)
    }

    /// Extra memory of the whole step, bytes per particle.
    pub fn bytes_per_particle(&self) -> usize {
        self.stages.iter().map(|s| s.bytes_per_particle).sum()
    }

    /// Extra memory of the whole step for this scene's particles, bytes.
    pub fn total_bytes(&self) -> usize {
        self.bytes_per_particle() * self.particles
    }
}

fn mebibytes(bytes: usize) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}

impl fmt::Display for Plan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "step of `{}` (mode {}, {} particles), stage by stage:",
            self.scene,
            self.mode.name(),
            self.particles
        )?;
        for (k, s) in self.stages.iter().enumerate() {
            let memory = if s.bytes_per_particle > 0 {
                format!(
                    "  [+{} B/particle, {:.2} MiB]",
                    s.bytes_per_particle,
                    mebibytes(s.bytes_per_particle * self.particles)
                )
            } else {
                String::new()
            };
            writeln!(
                f,
                "  {:>2}. {:<20} {}{memory}",
                k + 1,
                s.stage.name(),
                s.origin
            )?;
        }
        writeln!(
            f,
            "extra memory of the step: {} B/particle, {:.2} MiB in all",
            self.bytes_per_particle(),
            mebibytes(self.total_bytes())
        )?;
        writeln!(f, "effects:")?;
        if self.effects.is_empty() {
            writeln!(f, "  (none)")?;
        }
        for e in &self.effects {
            writeln!(f, "  {e}")?;
        }
        writeln!(f, "measured only when an observer asks:")?;
        for o in &self.observers {
            writeln!(f, "  {o}")?;
        }
        Ok(())
    }
}

impl World {
    /// The step assembled from the scene, with its effects and on-demand measurements.
    pub fn plan(&self) -> Plan {
        let mut observers = vec![
            "metrics (--metrics, a recording): one row per step, with stage_<name>_ms per stage"
                .to_string(),
        ];
        observers.extend(self.gauges.iter().map(|g| {
            format!(
                "gauge `{}` at x = {}, z = {}: free-surface height in each metrics row",
                g.name, g.x, g.z
            )
        }));
        observers.push(
            "velocity arrows: velocities are copied into frames only for a recording that draws \
             arrows or colours by speed"
                .to_string(),
        );
        Plan {
            scene: self.scene.name.clone(),
            mode: self.mode,
            particles: self.len(),
            stages: self.stages.iter().map(|&s| info(self, s)).collect(),
            effects: self.effect_lines(),
            observers,
        }
    }
}

/// What put `stage` in `w`'s step, and the memory it costs.
fn info(w: &World, stage: Stage) -> StageInfo {
    let (origin, bytes_per_particle) = origin(w, stage);
    StageInfo {
        stage,
        origin,
        bytes_per_particle,
    }
}

fn origin(w: &World, stage: Stage) -> (String, usize) {
    let solver = |bytes| ("sph solver".to_string(), bytes);
    let text = |s: &str, bytes| (s.to_string(), bytes);
    let spec = &w.scene.spec;
    if w.mode == Mode::Mac {
        return match stage {
            Stage::TimeStep => text("mac grid: min(stable_dt, time.max_dt)", 0),
            Stage::MacStep => (mac_origin(w), 0),
            Stage::Markers => text("mac grid: advect_markers (RK2)", 12),
            Stage::Checks => (checks_origin(w), 0),
            Stage::Instruments => (instruments_origin(w), 0),
            _ => text("mac grid", 0),
        };
    }
    match stage {
        Stage::Reorder | Stage::Pressure | Stage::TimeStep | Stage::Integrate => solver(0),
        Stage::Walls => solver(0),
        Stage::Checks => (checks_origin(w), 0),
        Stage::Neighbours => solver(8),
        Stage::Band => (band_origin(w), 0),
        Stage::Classify => text("coupling: classes by height (figure 3)", 9),
        Stage::Shepard => (
            format!("density.shepard_every = {}", w.params.shepard_every),
            0,
        ),
        Stage::Normals => (
            format!(
                "effects.surface_tension (gamma = {}): {}",
                w.effects.surface_tension.unwrap_or_default(),
                SurfaceTension::NEEDS.what
            ),
            SurfaceTension::NEEDS.bytes_per_particle,
        ),
        Stage::Nodes => text(
            "coupling: the neighbour pass's gather, grid ← SPH at the fixed nodes (eq. 9)",
            0,
        ),
        Stage::MacStep => (mac_origin(w), 0),
        Stage::MacStepBesideForces => (
            format!(
                "{}, beside the neighbour pass of the particles no MIXB particle reaches",
                mac_origin(w)
            ),
            0,
        ),
        Stage::MixbFromGrid => text(
            "coupling: MIXB from the grid (eq. 10), MAC part of the MIXA blend (eq. 11)",
            40,
        ),
        Stage::SphForces => (pair_origin(w), 52),
        Stage::Gravity => (
            format!(
                "effects.gravity ({:?} m/s²)",
                w.effects
                    .gravity
                    .map(|g| g.g.to_array())
                    .unwrap_or_default()
            ),
            0,
        ),
        Stage::Forces => (forces_origin(w), 0),
        Stage::Instruments => (instruments_origin(w), 0),
        Stage::Xsph => {
            let epsilon = match &spec.effects.viscosity {
                Some(ViscositySpec::Xsph { epsilon }) => *epsilon,
                _ => 0.0,
            };
            (
                format!(
                    "effects.viscosity (xsph, epsilon = {epsilon}): {}",
                    Xsph::NEEDS.what
                ),
                Xsph::NEEDS.bytes_per_particle,
            )
        }
        Stage::MixaBlend => text("coupling: SPH part of the MIXA blend (eq. 11)", 0),
        Stage::Markers => text("coupling: MIXB and MAC moved by the grid", 0),
        Stage::MixPressureDensity => {
            text("coupling: MIXB pressure from the grid, density by eq. 6", 0)
        }
    }
}

/// The neighbour pass and the pair terms in it.
fn pair_origin(w: &World) -> String {
    let spec = &w.scene.spec;
    let mut pair = "sph solver".to_string();
    match &spec.effects.viscosity {
        Some(ViscositySpec::Artificial { alpha }) => {
            pair += &format!(" + effects.viscosity (artificial, alpha = {alpha})")
        }
        Some(ViscositySpec::Xsph { epsilon }) => {
            pair += &format!(" + effects.viscosity (xsph, epsilon = {epsilon})")
        }
        None => {}
    }
    if let Some(gamma) = w.effects.surface_tension {
        pair += &format!(" + effects.surface_tension (gamma = {gamma})");
    }
    if let Some(f) = &spec.effects.wall_friction {
        pair += &format!(" + effects.wall_friction (alpha = {})", f.alpha);
    }
    if w.effects.diffusion.is_some() {
        pair += &format!(" + density.diffusion (delta = {})", spec.density.diffusion);
    }
    pair
}

/// How the band follows the surface (`[mixed.follow]`).
fn band_origin(w: &World) -> String {
    let Some(c) = w.coupling.as_ref() else {
        return String::new();
    };
    let l = c.layout();
    let release = format!(
        "; a column whose deepest nodes the surface leaves, or that stands beside a released \
         column while the run gains energy, is released to SPH; taken back when the surface \
         covers it again and the liquid moves slower than {:.3} m/s",
        l.calm_speed
    );
    let Some(f) = l.follow else {
        return format!("mixed: the limit fixed at l = {:.3} m{release}", l.limit);
    };
    if let Some(t) = l.thickness {
        return format!(
            "mixed.thickness = {t} m: every column's limit {t} m under its surface, whole \
             cells of {:.4} m, from {:.3} m down to {:.3} m (hold {} s before a rise){release}",
            l.cell,
            l.limit,
            l.limit as f64 - l.max_drop as f64 * l.cell,
            f.hold
        );
    }
    let what = if l.max_drop == 0 {
        "no room under l for a drop of one MAC cell: the band stays at l"
    } else {
        "the band follows the surface"
    };
    format!(
        "mixed.follow (max_drop = {:.3} m, lower_below = {}, raise_above = {}, hold = {} s): \
         {what}{release}",
        l.max_drop as f64 * l.cell,
        f.lower_below,
        f.raise_above,
        f.hold
    )
}

/// What the checks stage checks.
fn checks_origin(w: &World) -> String {
    let budget = if w.budget.enforced() {
        format!(
            "energy budget: a gain beyond {} % of the energy scale stops the run",
            100.0 * crate::budget::ENERGY_TOLERANCE
        )
    } else {
        "energy budget kept, not enforced (surface tension's energy is not in it)".to_string()
    };
    format!("blow-up checks; {budget}")
}

/// What the grid stage runs.
fn mac_origin(w: &World) -> String {
    match &w.mac {
        Some(m) => {
            let g = &m.grid;
            let d = g.dims();
            format!(
                "mac grid {}×{}×{} cells of {} m, ν = {:.3e} m²/s, poisson {:?} to {:e}",
                d[0],
                d[1],
                d[2],
                g.cell_size(),
                g.viscosity(),
                g.params().poisson,
                g.params().tolerance
            )
        }
        None => "mac grid".into(),
    }
}

/// What the forces stage applies: the script still to start, and whether a live source may
/// add forces.
fn instruments_origin(w: &World) -> String {
    let mut parts: Vec<String> = w
        .probes
        .iter()
        .map(|p| format!("probe `{}` at {:?}", p.name, p.at.to_array()))
        .collect();
    parts.extend(
        w.loads
            .iter()
            .map(|l| format!("the load on solid `{}`", l.name)),
    );
    format!("instruments: {}", parts.join(", "))
}

fn forces_origin(w: &World) -> String {
    let script: Vec<String> = w
        .forces
        .script()
        .map(|s| {
            let what = match s.push {
                Push::Accel(a) => format!("{:?} m/s²", a.to_array()),
                Push::Newton(f) => format!("{:?} N", f.to_array()),
            };
            let end = match s.until {
                Until::At(t) => format!("{t}"),
                _ => "end".into(),
            };
            format!("force on `{}`: {what} during [{}, {end}) s", s.set, s.start)
        })
        .collect();
    let mut origin = "animator forces on particle sets".to_string();
    if w.forces.is_live() {
        origin += " (live control)";
    }
    if !script.is_empty() {
        origin += ": ";
        origin += &script.join("; ");
    }
    origin
}

impl World {
    /// Active effects, one line each with their parameters: what `[effects]` declares, the
    /// density diffusion of `[density]` and the animator forces (script or live control).
    pub fn effect_lines(&self) -> Vec<String> {
        let spec = &self.scene.spec;
        let mut v = Vec::new();
        if let Some(g) = &self.effects.gravity {
            v.push(format!("gravity: acceleration = {:?} m/s²", g.g.to_array()));
        }
        match &spec.effects.viscosity {
            Some(ViscositySpec::Artificial { alpha }) => v.push(format!(
                "viscosity: artificial (Monaghan 1992), alpha = {alpha}, c0 = {} m/s, h = {} m",
                self.params.c0, self.kernel.h
            )),
            Some(ViscositySpec::Xsph { epsilon }) => v.push(format!(
                "viscosity: xsph velocity smoothing (Monaghan 1989), epsilon = {epsilon}, h = {} m",
                self.kernel.h
            )),
            None => {}
        }
        if let Some(gamma) = self.effects.surface_tension {
            v.push(format!(
                "surface_tension: cohesion and curvature (Akinci et al. 2013), gamma = {gamma}, support = {} m, rest density = {} kg/m³",
                self.kernel.support, self.tait.rho0
            ));
        }
        if let Some(f) = &spec.effects.wall_friction {
            let on = f.walls.as_ref().map_or("every wall".to_string(), |w| {
                w.iter().map(|w| w.name()).collect::<Vec<_>>().join(", ")
            });
            v.push(format!(
                "wall_friction: artificial viscosity against resting walls, alpha = {}, on {on}",
                f.alpha
            ));
        }
        if self.effects.diffusion.is_some() {
            v.push(format!(
                "density_diffusion: delta-SPH (Molteni & Colagrossi 2009, Fourtakas et al. 2019), delta = {}",
                spec.density.diffusion
            ));
        }
        if self.mode != Mode::Mac && self.forces.declared() {
            v.push(format!("forces: {}", forces_origin(self)));
        }
        v
    }
}
