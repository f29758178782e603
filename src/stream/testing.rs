//! Synthetic run descriptions and frames, for the stream's tests and cost measurements (no
//! World needed).

use std::sync::Arc;

use glam::Vec3;

use macsph_solver::geometry::Aabb;
use macsph_solver::observe::{
    CellValue, Frame, GridSlice, Layers, MetricsRow, RunInfo, SolidSurface,
};
use macsph_solver::particles::ParticleClass;

/// The metric columns of [`run_info`].
pub const METRIC_NAMES: [&str; 8] = [
    "dt",
    "n_sph",
    "n_mixa",
    "n_mixb",
    "n_mac",
    "max_density_error",
    "kinetic_energy",
    "poisson_iterations",
];

/// A 1 m container with one solid, two particle sets and the metric columns above.
pub fn run_info() -> RunInfo {
    RunInfo {
        scene_name: "synthetic".into(),
        scene_text: "# synthetic scene\n[fluid]\nspacing = 0.02\n".into(),
        mode: "mixed".into(),
        container: Aabb::new(Vec3::ZERO, Vec3::ONE),
        solids: vec![SolidSurface {
            name: "pillar".into(),
            mesh: macsph_solver::solid::box_surface(&Aabb::new(
                Vec3::new(0.4, 0.0, 0.4),
                Vec3::new(0.6, 0.2, 0.6),
            )),
        }],
        particle_radius: 0.01,
        sets: vec!["pool".into(), "cube".into()],
        stages: vec!["classify: by height".into(), "mac: step".into()],
        effects: vec!["gravity g = 9.81".into()],
        metric_names: METRIC_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .into(),
        output_fps: 25.0,
        rest_density: 1000.0,
        pressure_scale: 1000.0 * 9.81,
        instruments: Default::default(),
    }
}

/// The class of particle `i` of `n` in frame number `k`: the class bands move with `k`, so
/// every frame has different counts per class.
pub fn class_of(i: usize, n: usize, k: u64) -> ParticleClass {
    let shift = (k as usize * 7) % n.max(1);
    let j = (i + shift) % n.max(1);
    match (4 * j) / n.max(1) {
        0 => ParticleClass::Mac,
        1 => ParticleClass::MixB,
        2 => ParticleClass::MixA,
        _ => ParticleClass::Sph,
    }
}

/// Frame number `k` of `n` particles on a lattice, with velocities, sets, layers and a force.
pub fn frame(k: u64, n: usize) -> Frame {
    let side = (n as f64).cbrt().ceil().max(1.0) as usize;
    let h = 0.9 / side as f32;
    let mut positions = Vec::with_capacity(n);
    let mut velocities = Vec::with_capacity(n);
    let mut classes = Vec::with_capacity(n);
    let mut set_bits = Vec::with_capacity(n);
    let t = k as f32 * 0.04;
    for i in 0..n {
        let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
        let p = [
            0.05 + h * x as f32,
            0.05 + h * y as f32 + 0.01 * t.sin(),
            0.05 + h * z as f32,
        ];
        positions.push(p);
        velocities.push([0.1 * (i % 5) as f32, -0.2 * t, 0.05]);
        classes.push(class_of(i, n, k));
        set_bits.push(if i % 10 == 0 { 0b10 } else { 0b01 });
    }
    Frame {
        index: k,
        step: 10 * k,
        time: k as f64 * 0.04,
        // Ids in reverse storage order, so that an id is never its index.
        ids: (0..n as u32).rev().collect(),
        densities: (0..n).map(|i| 1000.0 + (i % 7) as f32).collect(),
        pressures: (0..n).map(|i| 9.81 * (i % 11) as f32).collect(),
        positions,
        velocities,
        classes,
        set_bits,
        layers: Some(Layers {
            sph_mixa: 0.5,
            mixa_mixb: 0.46,
            mixb_mac: 0.42,
            grid_bounds: Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.5, 1.0)),
            dropped: vec![([0.4, 0.4, 0.5, 0.5], 0.45)],
        }),
        forces: vec![("cube".into(), [0.5, 0.7, 0.5], [0.0, 2.0, 0.0])],
        grid: None,
        readings: Default::default(),
    }
}

/// A slice of `nx × ny` cells of edge `h` at `z = 0.5`, every value varying from cell to cell,
/// and cell `(nx/2 + 1, 2, 3)` as the largest divergence.
pub fn grid_slice(nx: usize, ny: usize, h: f32) -> GridSlice {
    let mut s = GridSlice {
        dims: [nx, ny, 6],
        k: 3,
        cell_size: h,
        ..GridSlice::default()
    };
    for j in 1..=ny {
        for i in 1..=nx {
            let (x, y) = (h * (i as f32 - 0.5), h * (j as f32 - 0.5));
            s.centres.push([x, y, 0.5]);
            s.pressure.push(9810.0 * (1.0 - y));
            s.velocity.push([0.1 * y, -0.1 * x, 0.01]);
            s.divergence.push(1e-6 * ((i * 7 + j * 3) % 11) as f32);
        }
    }
    let cell = [nx / 2 + 1, 2, 3];
    s.max_divergence = Some(CellValue {
        cell,
        centre: [h * (cell[0] as f32 - 0.5), 1.5 * h, 0.5],
        value: -2e-5,
    });
    s
}

/// A metrics row matching [`run_info`]'s columns and `frame`'s class counts.
pub fn metrics_row(step: u64, time: f64, frame: &Frame) -> MetricsRow {
    let mut counts = [0usize; 4];
    for c in &frame.classes {
        counts[*c as usize] += 1;
    }
    MetricsRow {
        step,
        time,
        values: vec![
            1e-3,
            counts[0] as f64,
            counts[1] as f64,
            counts[2] as f64,
            counts[3] as f64,
            0.01 + 1e-4 * step as f64,
            0.5 * time,
            (step % 17) as f64,
        ],
    }
}

/// Convenience: an `Arc<[String]>` of names.
pub fn names(list: &[&str]) -> Arc<[String]> {
    list.iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .into()
}
