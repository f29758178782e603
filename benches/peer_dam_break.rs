//! The dam break against an independent solver. SPlisHSPlasH 2.19's DFSPH (divergence-free,
//! incompressible SPH, Bender & Koschier 2015) runs Martin & Moyce's column (`a` = 0.05715 m
//! wide, `2a` high, in the bundled scene's 0.4 × 0.2 m tank) in true 2D (`sim2D`), with
//! volume-map walls (Bender et al. 2019), no viscosity, at `a/20`, `a/40` and `a/80`; macsph runs
//! the bundled `scenes/dam_break.toml` (`a/20`, quasi-2D, weakly compressible). Every run is
//! read the same way at Martin & Moyce's tabulated times, as `crates/solver/tests/dam_break.rs` reads macsph:
//! the front `Z` is the largest `x` of a particle with a neighbour within 2.8 spacings (macsph's
//! `2h`), over `a`; the back-wall height `H` is the highest liquid within 0.004 m of the wall, over
//! `2a` (macsph: its `back_wall` gauge).
//!
//! Why: the experiment's front is the one bar of the accuracy issue that macsph misses. If a
//! solver that shares none of macsph's code, kernel, walls or compressibility misses it the same
//! way, the gap is between the experiment and the equations both solve, not in macsph.
//!
//! The peer's volume-map walls hold the particles' centres about a spacing from the wall's mesh,
//! so its liquid starts half a spacing inside it; the bench places the column's first particles
//! there plus half a spacing (the peer's own examples' offset: closer, its first step explodes),
//! measures the effective wall and floor (the mean position of the last frame's first layer, less
//! half a spacing) and reads every position from them. Frames are exported at 1000 per second.
//!
//! `cargo bench --bench peer_dam_break [-- N1,N2,…] [--write FILE]` (default 20,40,80 particles
//! per `a`; the `a/80` run takes about 3 minutes on 2 threads). `--write FILE` writes the finest
//! run's front every 0.05 in `T` up to 2.5: that is how
//! `tests/reference/splishsplash_dam_break_front.csv` was made. Without the peer the bench says
//! so and runs macsph alone.

use std::path::{Path, PathBuf};

use macsph_solver::metrics::surge_front;
use macsph_solver::scene::Scene;
use macsph_solver::validation::reference::{MartinMoyce, References};
use macsph_solver::world::World;

#[path = "peer/mod.rs"]
mod peer;
use peer::{Peer, UNIT_BOX};
mod shared;
use shared::Args;

const THREADS: usize = 2;
/// Column width, m (2.25 in).
const A: f64 = 0.05715;
const G: f64 = 9.81;
/// The tank, m.
const TANK: [f64; 2] = [0.4, 0.2];
/// The peer's frames a second.
const FPS: f64 = 1000.0;
/// The peer's run, s: past Martin & Moyce's last height point (τ = 5.25).
const END: f64 = 0.42;
/// A front particle's nearest neighbour lies within this many spacings (macsph's `2h`).
const NEIGHBOUR: f64 = 2.8;
/// The back-wall height is read within this distance of the wall, m (macsph's gauge's `x`).
const GAUGE_X: f64 = 0.004;

/// `T = t·sqrt(2g/a)` for the front, `τ = t·sqrt(g/a)` for the height.
fn front_scale() -> f64 {
    (2.0 * G / A).sqrt()
}
fn height_scale() -> f64 {
    (G / A).sqrt()
}

/// One run's readings: the front at Martin & Moyce's front times, the height at theirs.
struct Readings {
    label: String,
    front: Vec<f64>,
    height: Vec<f64>,
    /// The whole front history `(T, Z)`, for `--write` and the time shift (the peer only).
    history: Vec<(f64, f64)>,
    /// The whole height history `(τ, H)` (the peer only).
    heights: Vec<(f64, f64)>,
}

/// The peer's 2D scene at `n` particles per `a`.
fn peer_scene(n: usize, dir: &Path) -> PathBuf {
    let d = A / n as f64;
    let r = 0.5 * d;
    let obj = dir.join("box.obj");
    std::fs::write(&obj, UNIT_BOX).expect("writes the box");
    let json = format!(
        r#"{{
  "Configuration": {{
    "sim2D": true, "particleRadius": {r}, "simulationMethod": 4,
    "gravitation": [0, -{G}, 0],
    "cflMethod": 1, "cflFactor": 0.5, "cflMaxTimeStepSize": 0.0001,
    "maxIterations": 100, "maxError": 0.01, "maxIterationsV": 100, "maxErrorV": 0.1,
    "enableDivergenceSolver": true, "boundaryHandlingMethod": 2,
    "enablePartioExport": false, "enableVTKExport": true, "dataExportFPS": {FPS},
    "particleAttributes": "velocity", "enableRigidBodyExport": false,
    "enableStateExport": false, "stopAt": {END}
  }},
  "Materials": [ {{ "id": "Fluid", "density0": 1000, "viscosityMethod": 0, "viscosity": 0 }} ],
  "RigidBodies": [ {{
    "geometryFile": "{obj}",
    "translation": [{cx}, {cy}, 0], "scale": [{w}, {h}, 1],
    "isDynamic": false, "isWall": true, "mapInvert": true, "mapThickness": 0.0,
    "mapResolution": [{mx}, {my}, 4]
  }} ],
  "FluidBlocks": [ {{
    "denseMode": 0, "start": [0, 0, -0.5], "end": [{ex}, {ey}, 0.5], "translation": [{r}, {r}, 0]
  }} ]
}}
"#,
        obj = obj.display(),
        cx = 0.5 * TANK[0],
        cy = 0.5 * TANK[1],
        w = TANK[0],
        h = TANK[1],
        mx = (TANK[0] / (2.0 * d)) as usize,
        my = (TANK[1] / (2.0 * d)) as usize,
        ex = A + d,
        ey = 2.0 * A + d,
    );
    let path = dir.join(format!("dam_break_{n}.json"));
    std::fs::write(&path, json).expect("writes the peer's scene");
    path
}

/// The particles' `(x, y)` in one of the peer's frames.
fn frame(path: &Path) -> Result<Vec<[f64; 2]>, String> {
    use vtkio::model::{DataSet, Piece};
    let vtk = vtkio::Vtk::import(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        return Err(format!("{}: not an unstructured grid", path.display()));
    };
    let Some(Piece::Inline(piece)) = pieces.into_iter().next() else {
        return Err(format!("{}: no inline piece", path.display()));
    };
    let xyz: Vec<f64> = piece
        .points
        .cast_into()
        .ok_or_else(|| format!("{}: points are not numbers", path.display()))?;
    Ok(xyz.chunks_exact(3).map(|p| [p[0], p[1]]).collect())
}

/// The front: the largest `x` of a particle with a neighbour within `reach`.
fn front_x(p: &[[f64; 2]], reach: f64) -> f64 {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&i, &j| p[j][0].total_cmp(&p[i][0]));
    let near = |i: usize| {
        p.iter().enumerate().any(|(j, q)| {
            j != i && (q[0] - p[i][0]).powi(2) + (q[1] - p[i][1]).powi(2) <= reach * reach
        })
    };
    order
        .into_iter()
        .find(|&i| near(i))
        .map_or(f64::NAN, |i| p[i][0])
}

/// Linear interpolation in a sampled series `(t, v)`, `t` increasing; its first value before it.
fn at(series: &[(f64, f64)], t: f64) -> f64 {
    if t <= series[0].0 {
        return series[0].1;
    }
    let k = series
        .partition_point(|s| s.0 < t)
        .clamp(1, series.len() - 1);
    let ((t0, v0), (t1, v1)) = (series[k - 1], series[k]);
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

/// Run the peer at `n` per `a` and read it.
fn run_peer(peer: &Peer, n: usize, dir: &Path, mm: &MartinMoyce) -> Result<Readings, String> {
    let scene = peer_scene(n, dir);
    let out = dir.join(format!("out_{n}"));
    let status = peer
        .command(&scene, &out, THREADS, None)
        .output()
        .map_err(|e| format!("cannot start the peer: {e}"))?;
    if !status.status.success() {
        return Err(format!(
            "the peer failed ({}): {}",
            status.status,
            String::from_utf8_lossy(&status.stderr).trim()
        ));
    }
    let mut frames = Vec::new();
    for k in 1.. {
        let path = out.join(format!("vtk/ParticleData_Fluid_{k}.vtk"));
        if !path.exists() {
            break;
        }
        frames.push(((k - 1) as f64 / FPS, frame(&path)?));
    }
    let (_, last) = frames.last().ok_or("the peer wrote no frames")?;
    let d = A / n as f64;
    let r = 0.5 * d;
    // The effective wall and floor: where the settled first layer's centres sit (their mean,
    // within half a spacing of the lowest), less r.
    let first_layer = |k: usize| {
        let low = last.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let layer: Vec<f64> = last.iter().map(|p| p[k]).filter(|&x| x < low + r).collect();
        layer.iter().sum::<f64>() / layer.len() as f64 - r
    };
    let (wall, floor) = (first_layer(0), first_layer(1));
    let (mut front, mut height) = (Vec::new(), Vec::new());
    for (t, p) in &frames {
        // As macsph reads its own: the front particle's centre from the wall (macsph's first
        // layer sits r from its wall, as the column's first particles here sit 2r from it).
        front.push((*t, (front_x(p, NEIGHBOUR * d) - wall - r) / A));
        let top = p
            .iter()
            .filter(|q| q[0] - wall < GAUGE_X)
            .map(|q| q[1])
            .fold(f64::NEG_INFINITY, f64::max);
        height.push((*t, (top + r - floor) / (2.0 * A)));
    }
    println!(
        "SPlisHSPlasH a/{n}: {} frames; effective wall {:.2} mm, floor {:.2} mm from the mesh",
        frames.len(),
        wall * 1e3,
        floor * 1e3
    );
    Ok(Readings {
        label: format!("SPlisHSPlasH DFSPH 2D, a/{n}"),
        front: mm
            .front
            .iter()
            .map(|&(tt, _)| at(&front, tt / front_scale()))
            .collect(),
        height: mm
            .height
            .iter()
            .map(|&(tau, _)| at(&height, tau / height_scale()))
            .collect(),
        history: front.iter().map(|&(t, z)| (t * front_scale(), z)).collect(),
        heights: height
            .iter()
            .map(|&(t, h)| (t * height_scale(), h))
            .collect(),
    })
}

/// macsph's bundled dam break, read at the same times.
fn run_macsph(mm: &MartinMoyce) -> Readings {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dam_break.toml");
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let mut times: Vec<(f64, bool)> = mm
        .front
        .iter()
        .map(|&(tt, _)| (tt / front_scale(), true))
        .chain(
            mm.height
                .iter()
                .map(|&(tau, _)| (tau / height_scale(), false)),
        )
        .collect();
    times.sort_by(|p, q| p.0.total_cmp(&q.0));
    let (mut front, mut height) = (Vec::new(), Vec::new());
    for (t, is_front) in times {
        while world.time() < t {
            world.step().unwrap_or_else(|e| panic!("{e}"));
        }
        if is_front {
            front.push(surge_front(&world) as f64 / A);
        } else {
            height.push(world.gauge_heights()[0] as f64 / (2.0 * A));
        }
    }
    Readings {
        label: "macsph, scenes/dam_break.toml (a/20)".into(),
        front,
        height,
        history: Vec::new(),
        heights: Vec::new(),
    }
}

/// The delay `t0` of the experiment's release after its nominal `t = 0` that best fits a run's
/// front, `Z_MM(t) ≈ Z_run(t − t0)`, searched by 0.1 ms up to 40 ms; with the front's and the
/// height's RMS under that delay.
fn best_delay(run: &Readings, mm: &MartinMoyce) -> (f64, f64, f64) {
    let shifted = |t0: f64| {
        let front: Vec<f64> = mm
            .front
            .iter()
            .map(|&(tt, _)| at(&run.history, tt - t0 * front_scale()))
            .collect();
        let height: Vec<f64> = mm
            .height
            .iter()
            .map(|&(tau, _)| at(&run.heights, tau - t0 * height_scale()))
            .collect();
        (front, height)
    };
    let reference: Vec<f64> = mm.front.iter().map(|p| p.1).collect();
    let heights: Vec<f64> = mm.height.iter().map(|p| p.1).collect();
    let t0 = (0..=400)
        .map(|k| 1e-4 * k as f64)
        .min_by(|&a, &b| rms(&shifted(a).0, &reference).total_cmp(&rms(&shifted(b).0, &reference)))
        .expect("delays to try");
    let (front, height) = shifted(t0);
    (t0, rms(&front, &reference), rms(&height, &heights))
}

/// RMS of the relative differences of `v` from `reference`.
fn rms(v: &[f64], reference: &[f64]) -> f64 {
    let e: Vec<f64> = v.iter().zip(reference).map(|(x, r)| x / r - 1.0).collect();
    (e.iter().map(|e| e * e).sum::<f64>() / e.len() as f64).sqrt()
}

fn main() {
    let args = Args::from_env(
        "peer_dam_break -- [N1,N2,…] [--write FILE]",
        &[("--write", "a file to write the finest front to")],
        &[],
    );
    let write: Option<PathBuf> = args.text("--write").map(PathBuf::from);
    let counts: Vec<usize> = match args.positional().first() {
        None => vec![20, 40, 80],
        Some(list) => list
            .split(',')
            .map(|n| {
                n.parse()
                    .unwrap_or_else(|_| args.fail(&format!("not a particle count: {n:?}")))
            })
            .collect(),
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build_global()
        .expect("the thread pool");
    let mm = References::Dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference"))
        .martin_moyce()
        .unwrap_or_else(|e| panic!("{e:#}"));
    // Martin & Moyce's front up to T = 2.5 (the accuracy issue's range), height up to τ = 5.25.
    let mm = MartinMoyce {
        front: mm.front.into_iter().filter(|p| p.0 <= 2.5).collect(),
        height: mm.height.into_iter().filter(|p| p.0 <= 5.25).collect(),
    };
    let mut runs = Vec::new();
    match peer::find() {
        Some(p) => {
            println!("peer: {}", p.describe());
            let dir =
                std::env::temp_dir().join(format!("macsph_peer_dam_break_{}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("a scratch folder");
            for &n in &counts {
                match run_peer(&p, n, &dir, &mm) {
                    Ok(r) => runs.push(r),
                    Err(e) => println!("SPlisHSPlasH a/{n}: {e}"),
                }
            }
            std::fs::remove_dir_all(&dir).ok();
        }
        None => println!("{}: macsph alone", peer::MISSING),
    }
    let finest = runs.last().map(|r| r.front.clone());
    if let (Some(file), Some(run)) = (&write, runs.last()) {
        let mut text = format!(
            "# {}: the surge front of Martin & Moyce's column (a = {A} m, 2a high), computed by \
             `cargo bench --bench peer_dam_break -- --write FILE`; T = t*sqrt(2g/a), Z = x_front/a\nT,Z\n",
            run.label
        );
        for k in 0..=50 {
            let t = 0.05 * k as f64;
            text += &format!("{t:.2},{:.4}\n", at(&run.history, t));
        }
        std::fs::write(file, text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        println!("wrote {}", file.display());
    }
    runs.push(run_macsph(&mm));

    let reference: Vec<f64> = mm.front.iter().map(|p| p.1).collect();
    let heights: Vec<f64> = mm.height.iter().map(|p| p.1).collect();
    let times: Vec<String> = mm.front.iter().map(|p| format!("{:.2}", p.0)).collect();
    println!("\n| run | Z at T = {} | front RMS against Martin & Moyce | dZ/dT, T 1.19–2.32 | H(τ) RMS | front RMS against the finest peer |", times.join(" / "));
    println!("|---|---|---|---|---|---|");
    let speed = |z: &[f64]| {
        let i0 = mm
            .front
            .iter()
            .position(|p| p.0 >= 1.19)
            .expect("a point after the collapse");
        let i1 = mm.front.len() - 1;
        (z[i1] - z[i0]) / (mm.front[i1].0 - mm.front[i0].0)
    };
    let cells = |z: &[f64]| {
        z.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    println!(
        "| Martin & Moyce (1952) | {} | | {:.3} | | |",
        cells(&reference),
        speed(&reference)
    );
    for r in &runs {
        println!(
            "| {} | {} | {:.1} % | {:.3} | {:.1} % | {} |",
            r.label,
            cells(&r.front),
            100.0 * rms(&r.front, &reference),
            speed(&r.front),
            100.0 * rms(&r.height, &heights),
            finest
                .as_ref()
                .map_or("".into(), |f| format!("{:.1} %", 100.0 * rms(&r.front, f)))
        );
    }
    println!("\nIf the experiment's release came late after its t = 0:");
    for r in runs.iter().filter(|r| !r.history.is_empty()) {
        let (t0, front, height) = best_delay(r, &mm);
        println!(
            "{}: a delay of {:.1} ms fits the front best: front {:.1} % RMS, H(τ) {:.1} % RMS",
            r.label,
            t0 * 1e3,
            100.0 * front,
            100.0 * height
        );
    }
}
