//! `macsph export`: the frames of an existing `.rrd` recording written as particle files (and
//! surfaces), read back with [`crate::stream::decode_rrd`].
//!
//! A recording holds what its viewer needs, not every field of every particle: the per-point
//! `id`, `density`, `pressure` and `speed` are there unless it was made with
//! `--point-details off`; MAC markers carry no density or pressure; velocities are there as
//! `fluid/velocity` arrows (direction) with the per-point `speed` (length), for the particles
//! that have an arrow. Whatever is missing is written as NaN and counted in
//! [`RecordingExport::missing`].

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use anyhow::Context as _;

use super::{ExportOptions, ExportStats, FrameWriter, Particles};
use crate::stream::decode::{RowSummary, RrdSummary};
use crate::stream::layout;
use macsph_solver::particles::ParticleClass;

/// What a conversion did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordingExport {
    pub stats: ExportStats,
    /// The scene name used in the file names.
    pub scene: String,
    /// Values written as NaN because the recording lacks them, by field
    /// (`velocity`, `density`, `pressure`, `id`), summed over frames.
    pub missing: BTreeMap<&'static str, u64>,
}

/// Converts the recording at `rrd` into `opts`' files, one set per recorded frame (frames
/// numbered from 0 in step order); the scene name is the recording's file stem.
pub fn export_recording(rrd: &Path, opts: &ExportOptions) -> anyhow::Result<RecordingExport> {
    if opts.formats.is_empty() && opts.surface.is_none() {
        anyhow::bail!("nothing to export: give at least one --export-format or --surface");
    }
    if let Some(s) = &opts.surface {
        s.check()?;
    }
    let summary = crate::stream::decode_rrd(rrd)?;
    super::prepare_dir(&opts.dir)?;
    let scene = rrd
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frame".to_owned());
    let (frames, missing) = frames(&summary);
    if frames.is_empty() {
        anyhow::bail!(
            "{} holds no particle frames (no fluid/sph, fluid/mixa, fluid/mixb or fluid/mac)",
            rrd.display()
        );
    }
    let radius = particle_radius(&summary).unwrap_or_else(|| spacing_guess(&frames[0]) / 2.0);
    let mut writer = FrameWriter::new(opts, &scene, radius, 1000.0, None);
    let counters = super::Counters::default();
    for p in &frames {
        writer
            .write(p, &counters)
            .with_context(|| format!("frame {} of {}", p.frame, rrd.display()))?;
    }
    Ok(RecordingExport {
        stats: counters.snapshot(),
        scene,
        missing,
    })
}

/// The particle radius logged with the class point clouds, m.
fn particle_radius(s: &RrdSummary) -> Option<f32> {
    ParticleClass::ALL.iter().find_map(|&c| {
        s.entity(&layout::class_path(c))?
            .rows
            .iter()
            .filter(|r| r.is_static)
            .find_map(|r| r.radii.first().copied().filter(|&r| r > 0.0))
    })
}

/// The median nearest-neighbour distance of a sample of the frame's particles, m (for a
/// recording that has no radius).
fn spacing_guess(p: &Particles) -> f32 {
    let n = p.len();
    let step = n.div_ceil(200).max(1);
    let mut d: Vec<f32> = (0..n)
        .step_by(step)
        .filter_map(|i| {
            let a = p.positions[i];
            p.positions
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, b)| {
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                })
                .filter(|&d| d > 0.0)
                .min_by(f32::total_cmp)
        })
        .collect();
    d.sort_by(f32::total_cmp);
    d.get(d.len() / 2).copied().unwrap_or(0.01)
}

/// The recorded frames in step order, and the count of values missing per field.
pub fn frames(s: &RrdSummary) -> (Vec<Particles>, BTreeMap<&'static str, u64>) {
    let mut by_step: BTreeMap<i64, Particles> = BTreeMap::new();
    let mut missing: BTreeMap<&'static str, u64> = BTreeMap::new();
    for class in ParticleClass::ALL {
        let Some(e) = s.entity(&layout::class_path(class)) else {
            continue;
        };
        for row in e.rows.iter().filter(|r| !r.is_static) {
            let Some(&step) = row.times.get(layout::TIMELINE_STEP) else {
                continue;
            };
            let p = by_step.entry(step).or_default();
            p.step = step as u64;
            p.time = row
                .times
                .get(layout::TIMELINE_SIM_TIME)
                .map_or(0.0, |&ns| ns as f64 * 1e-9);
            add_class_row(p, class, row, &mut missing);
        }
    }
    let arrows: HashMap<i64, &RowSummary> = s
        .entity(layout::VELOCITY)
        .map(|e| {
            e.rows
                .iter()
                .filter_map(|r| Some((*r.times.get(layout::TIMELINE_STEP)?, r)))
                .collect()
        })
        .unwrap_or_default();
    let mut out = Vec::with_capacity(by_step.len());
    for (k, (step, mut p)) in by_step.into_iter().enumerate() {
        p.frame = k as u64;
        let n = p.len();
        let speeds = std::mem::take(&mut p.velocities);
        p.velocities = vec![[f32::NAN; 3]; n];
        if let Some(a) = arrows.get(&step) {
            let at: HashMap<[u32; 3], [f32; 3]> = a
                .positions
                .iter()
                .zip(&a.vectors)
                .map(|(o, v)| (o.map(f32::to_bits), *v))
                .collect();
            for ((x, speed), vel) in p.positions.iter().zip(&speeds).zip(&mut p.velocities) {
                let (Some(v), s) = (at.get(&x.map(f32::to_bits)), speed[0]) else {
                    continue;
                };
                let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if s.is_finite() {
                    let k = if len > 0.0 { s / len } else { 0.0 };
                    *vel = v.map(|c| c * k);
                }
            }
        }
        let lost = p.velocities.iter().filter(|v| v[0].is_nan()).count() as u64;
        if lost > 0 {
            *missing.entry("velocity").or_default() += lost;
        }
        out.push(p);
    }
    (out, missing)
}

/// Appends one class's points of one frame. The per-point speed is parked in
/// `velocities[i][0]` until the arrows are matched.
fn add_class_row(
    p: &mut Particles,
    class: ParticleClass,
    row: &RowSummary,
    missing: &mut BTreeMap<&'static str, u64>,
) {
    let m = row.positions.len();
    p.positions.extend_from_slice(&row.positions);
    p.classes.extend(std::iter::repeat_n(class, m));
    let field = |name: &str| row.numbers.get(name).filter(|v| v.len() == m);
    let mut count = |name: &'static str, have: bool| {
        if !have && m > 0 {
            *missing.entry(name).or_default() += m as u64;
        }
    };
    let ids = field("id");
    count("id", ids.is_some());
    match ids {
        Some(v) => p.ids.extend(v.iter().map(|&x| x as u32)),
        None => p.ids.extend(std::iter::repeat_n(u32::MAX, m)),
    }
    for (name, dst) in [
        ("density", &mut p.densities),
        ("pressure", &mut p.pressures),
    ] {
        let v = field(name);
        count(name, v.is_some());
        match v {
            Some(v) => dst.extend(v.iter().map(|&x| x as f32)),
            None => dst.extend(std::iter::repeat_n(f32::NAN, m)),
        }
    }
    match field("speed") {
        Some(v) => p.velocities.extend(v.iter().map(|&s| [s as f32, 0.0, 0.0])),
        None => p.velocities.extend(std::iter::repeat_n([f32::NAN; 3], m)),
    }
}
