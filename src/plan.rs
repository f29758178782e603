//! The assembled step as a report (`macsph explain`, `macsph check`): each stage in order, what
//! put it there, the extra per-particle memory it costs, the active effects, and what the
//! observers compute only when someone asks for it.

use std::fmt;

use crate::scene::Mode;
use crate::world::{Stage, StageInfo, World};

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
            stages: self.stages().to_vec(),
            effects: self.effect_lines(),
            observers,
        }
    }
}
