//! The MAC grid's slice in the recording: cells coloured by pressure on a fixed scale, velocity
//! arrows at their centres, and the grid's cell of largest `|div u|`, so the grid can be
//! debugged as the particles are.

use std::sync::Arc;

use rerun::external::arrow::array::Float32Array;
use rerun::{AsComponents as _, RecordingStream};

use super::layout;
use macsph_solver::observe::{GridSlice, RunInfo};

/// The slice's fixed pressure colour scale, Pa: from 0 to `ρ0·|g|·H` (the particles' scale),
/// or centred on 0 in `mac` mode, where a closed grid's pressure has zero mean.
pub fn pressure_range(info: &RunInfo) -> (f32, f32) {
    let top = if info.pressure_scale > 0.0 {
        info.pressure_scale
    } else {
        1.0
    };
    if info.mode == "mac" {
        (-0.5 * top, 0.5 * top)
    } else {
        (0.0, top)
    }
}

/// What [`log_slice`] needs besides the slice.
pub struct SliceStyle {
    /// [`pressure_range`].
    pub pressure: (f32, f32),
    /// Top of the speed colour map, m/s.
    pub speed_max: f32,
    /// Arrow length per unit velocity, s; `None` logs no arrows.
    pub arrow_scale: Option<f32>,
}

/// Colours through viridis of each `t` in `[0, 1]`.
fn viridis_batch(
    t: impl Iterator<Item = f32>,
    descriptor: rerun::ComponentDescriptor,
) -> rerun::SerializedComponentBatch {
    layout::color_batch(
        t.map(|t| layout::pack_color(layout::viridis(t))).collect(),
        descriptor,
    )
}

fn numbers(name: &'static str, values: Vec<f32>) -> rerun::AnyValues {
    rerun::AnyValues::default().with_component_from_data(name, Arc::new(Float32Array::from(values)))
}

/// Logs `grid/slice/pressure` (a point per cell, with its `pressure` in Pa and `divergence` in
/// 1/s), `grid/slice/velocity` and `grid/max_divergence` at the stream's current time, each
/// path after `prefix` (`""`; `stages/` for a stage-by-stage step's).
pub fn log_slice(
    rec: &RecordingStream,
    s: &GridSlice,
    style: &SliceStyle,
    prefix: &str,
) -> Result<(), rerun::RecordingStreamError> {
    let h = s.cell_size;
    let (lo, hi) = style.pressure;
    let span = (hi - lo).max(f32::MIN_POSITIVE);
    let centres = || s.centres.iter().flatten().copied().collect::<Vec<f32>>();
    let mut batches = vec![
        layout::vec3_batch(centres(), rerun::Points3D::descriptor_positions()),
        viridis_batch(
            s.pressure.iter().map(|&p| (p - lo) / span),
            rerun::Points3D::descriptor_colors(),
        ),
    ];
    batches.extend(
        rerun::Points3D::update_fields()
            .with_radii([0.45 * h])
            .as_serialized_batches(),
    );
    batches.extend(
        numbers("pressure", s.pressure.clone())
            .with_component_from_data(
                "divergence",
                Arc::new(Float32Array::from(s.divergence.clone())),
            )
            .as_serialized_batches(),
    );
    rec.log(format!("{prefix}{}", layout::GRID_SLICE_PRESSURE), &batches)?;

    if let Some(scale) = style.arrow_scale {
        let vmax = style.speed_max.max(f32::MIN_POSITIVE);
        let speed = |v: &[f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let mut batches = vec![
            layout::vec3_batch(
                s.velocity.iter().flatten().map(|c| c * scale).collect(),
                rerun::Arrows3D::descriptor_vectors(),
            ),
            layout::vec3_batch(centres(), rerun::Arrows3D::descriptor_origins()),
            viridis_batch(
                s.velocity.iter().map(|v| speed(v) / vmax),
                rerun::Arrows3D::descriptor_colors(),
            ),
        ];
        batches.extend(
            rerun::Arrows3D::update_fields()
                .with_radii([0.06 * h])
                .as_serialized_batches(),
        );
        rec.log(format!("{prefix}{}", layout::GRID_SLICE_VELOCITY), &batches)?;
    }

    if let Some(m) = &s.max_divergence {
        let [i, j, k] = m.cell;
        let [r, g, b, a] = layout::ALERT_COLOR;
        let marker = rerun::Points3D::new([m.centre])
            .with_colors([rerun::Color::from_unmultiplied_rgba(r, g, b, a)])
            .with_radii([0.7 * h])
            .with_labels([format!(
                "largest |div u|: {:.3e} 1/s at cell ({i}, {j}, {k})",
                m.value
            )])
            .with_show_labels(true);
        let mut batches = marker.as_serialized_batches();
        batches.extend(numbers("divergence", vec![m.value]).as_serialized_batches());
        rec.log(format!("{prefix}{}", layout::GRID_MAX_DIVERGENCE), &batches)?;
    }
    Ok(())
}
