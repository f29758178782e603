//! Per-step metrics: the column set of a run, the values of one row, and the CSV writer.

pub mod diagnostics;
pub mod sloshing;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::observe::{MetricsRow, Observer, RunInfo};
use crate::world::World;

/// The columns that always come first (`step` and `time` are carried by the row itself).
pub const BASE_COLUMNS: [&str; 14] = [
    "dt",
    "wall_ms",
    "n_sph",
    "n_mixa",
    "n_mixb",
    "n_mac",
    "max_density_error",
    "mean_density_error",
    "kinetic_energy",
    "potential_energy",
    "energy_excess",
    "total_mass",
    "wall_corrections",
    "n_particles",
];

/// The MAC grid's columns, after the base ones in runs with a grid (`mac`, `mixed`): pressure
/// solver iterations and final relative residual in the step, `max |div u|` after the
/// projection (1/s). Mixed runs add `class_changes` (particles that changed class),
/// `sph_treated_share` (SPH and MIXA particles over all) and `released_columns` (columns the
/// band has handed wholly to SPH).
pub const GRID_COLUMNS: [&str; 3] = ["poisson_iterations", "poisson_residual", "max_divergence"];

/// Mixed runs whose band follows the surface (`[mixed.follow]`) add, after `class_changes`: the
/// columns dropped below `l` and the deepest drop, metres.
pub const BAND_COLUMNS: [&str; 2] = ["band_columns", "band_deepest_m"];

/// Column names of a world's metrics (without `step` and `time`).
pub fn column_names(world: &World) -> Arc<[String]> {
    let mut names: Vec<String> = BASE_COLUMNS.iter().map(|s| s.to_string()).collect();
    if world.mac_stats().is_some() {
        names.extend(GRID_COLUMNS.iter().map(|s| s.to_string()));
    }
    if let Some(c) = world.coupling() {
        names.push("class_changes".to_string());
        names.push("sph_treated_share".to_string());
        names.push("released_columns".to_string());
        if c.layout().follow.is_some() {
            names.extend(BAND_COLUMNS.iter().map(|s| s.to_string()));
        }
    }
    names.extend(
        world
            .stages()
            .iter()
            .map(|s| format!("stage_{}_ms", s.name())),
    );
    names.extend(world.gauges.iter().map(|g| format!("gauge_{}", g.name)));
    names.extend(world.probes.iter().map(|p| format!("probe_{}", p.name)));
    for l in &world.loads {
        for what in ["force", "torque"] {
            names.extend(["x", "y", "z"].map(|a| format!("{what}_{}_{a}", l.name)));
        }
    }
    for set in scene_sets(world) {
        names.push(format!("set_{set}_y"));
        names.push(format!("set_{set}_speed"));
    }
    names.into()
}

/// The sets with metric columns: the scene's blocks (sets selected during a run come after the
/// columns are fixed and have none).
fn scene_sets(world: &World) -> &[String] {
    &world.sets[..world.scene.spec.blocks.len().min(world.sets.len())]
}

/// The values of one row, in [`column_names`] order. `wall_ms` is the step's wall time.
pub fn row(world: &World, wall_ms: f64) -> MetricsRow {
    let counts = world.class_counts();
    let (max_err, mean_err) = world.density_error();
    let mut values = vec![
        world.dt as f64,
        wall_ms,
        counts[0] as f64,
        counts[1] as f64,
        counts[2] as f64,
        counts[3] as f64,
        max_err,
        mean_err,
        world.kinetic_energy(),
        world.potential_energy(),
        world.budget.excess(),
        world.total_mass(),
        world.wall_corrections as f64,
        world.len() as f64,
    ];
    if let Some(st) = world.mac_stats() {
        values.extend([
            st.poisson_iterations as f64,
            st.poisson_residual,
            st.max_divergence,
        ]);
    }
    if let Some(c) = world.coupling() {
        values.push(c.transitions as f64);
        values.push((counts[0] + counts[1]) as f64 / world.len().max(1) as f64);
        values.push(c.band.released_columns() as f64);
        if c.layout().follow.is_some() {
            values.extend([
                c.band.dropped_columns() as f64,
                c.band.deepest() as f64 * c.layout().cell,
            ]);
        }
    }
    values.extend(world.stage_ms().iter().copied());
    values.extend(world.gauge_heights().into_iter().map(|h| h as f64));
    values.extend(world.probes.iter().map(|p| p.value()));
    for l in &world.loads {
        values.extend(l.force.to_array());
        values.extend(l.torque.to_array());
    }
    for s in crate::sets::stats(&world.particles, scene_sets(world).len()) {
        values.extend([s.com.y, s.velocity.length()]);
    }
    MetricsRow {
        step: world.step,
        time: world.time,
        values,
    }
}

/// Writes one CSV row per step: `step,time,<columns>`.
pub struct CsvObserver {
    path: PathBuf,
    out: BufWriter<File>,
}

impl CsvObserver {
    /// Create (truncate) the file now, so an unwritable path is refused before any step.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let file = File::create(path).map_err(|e| {
            anyhow::anyhow!("cannot write the metrics file {}: {e}", path.display())
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
        })
    }
}

impl Observer for CsvObserver {
    fn wants_metrics(&self) -> bool {
        true
    }
    fn begin(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        write!(self.out, "step,time")?;
        for n in info.metric_names.iter() {
            write!(self.out, ",{n}")?;
        }
        writeln!(self.out)?;
        Ok(())
    }
    fn metrics(&mut self, row: &MetricsRow) -> anyhow::Result<()> {
        write!(self.out, "{},{:.9}", row.step, row.time)?;
        for v in &row.values {
            write!(self.out, ",{v}")?;
        }
        writeln!(self.out)?;
        Ok(())
    }
    fn finish(&mut self) -> anyhow::Result<()> {
        self.out
            .flush()
            .map_err(|e| anyhow::anyhow!("writing {}: {e}", self.path.display()))
    }
}

/// Keeps every metrics row in memory (tests, studies).
#[derive(Default)]
pub struct MemoryMetrics {
    pub names: Arc<[String]>,
    pub rows: Vec<MetricsRow>,
}

impl MemoryMetrics {
    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
    /// A whole column.
    pub fn series(&self, name: &str) -> Vec<f64> {
        let Some(k) = self.column(name) else {
            return Vec::new();
        };
        self.rows.iter().map(|r| r.values[k]).collect()
    }
}

impl Observer for MemoryMetrics {
    fn wants_metrics(&self) -> bool {
        true
    }
    fn begin(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        self.names = info.metric_names.clone();
        Ok(())
    }
    fn metrics(&mut self, row: &MetricsRow) -> anyhow::Result<()> {
        self.rows.push(row.clone());
        Ok(())
    }
}

/// Surge-front position along `+x` (the dam break's `x_front`): the largest `x` reached by a
/// particle that has at least one other particle within `2h` (isolated spray is ignored),
/// metres.
pub fn surge_front(world: &World) -> f32 {
    use rayon::prelude::*;
    let x = &world.particles.x;
    let grid = world.neighbour_grid();
    let support2 = world.kernel.support2;
    x.par_iter()
        .enumerate()
        .filter(|(i, p)| {
            let mut connected = false;
            grid.for_each_candidate(**p, |j| {
                if j as usize != *i && (x[j as usize] - **p).length_squared() < support2 {
                    connected = true;
                }
            });
            connected
        })
        .map(|(_, p)| p.x)
        .reduce(|| f32::NEG_INFINITY, f32::max)
}
