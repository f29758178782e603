//! What exporting costs the drop scene (71 724 particles, mixed mode, 25 frames a second):
//! the wall time of a run saving its recording only, against the same run also exporting PLY
//! and VTK, and PLY, VTK and surfaces, every frame. The variants run interleaved from the same
//! start, `ROUNDS` times each; medians are reported.
//! `cargo bench --bench export_cost [-- SECONDS ROUNDS]` (default 0.08 s of simulated time,
//! three frames, and 3 rounds).

mod shared;
use shared::{median, Args};

use std::path::PathBuf;
use std::time::Instant;

use macsph::export::{ExportFormat, ExportObserver, ExportOptions, SurfaceParams};
use macsph::stream::{self, StreamArgs};
use macsph_solver::observe::Observer;
use macsph_solver::run::{self, RunOptions};
use macsph_solver::scene::{Mode, Scene};
use macsph_solver::world::World;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-export-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn drop_world() -> World {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/drop.toml");
    let mut scene = Scene::load(&path).unwrap();
    scene.spec.mode = Mode::Mixed;
    scene.revalidate().unwrap();
    World::new(scene).unwrap()
}

struct Outcome {
    wall: f64,
    frames: u64,
    write_ms: f64,
    mesh_ms: f64,
}

fn one_run(until: f64, export: Option<ExportOptions>) -> Outcome {
    let mut world = drop_world();
    let mut rec = stream::open(&StreamArgs {
        save: Some(tmp("run.rrd")),
        ..StreamArgs::default()
    })
    .unwrap()
    .unwrap();
    let mut exp = export.map(|o| ExportObserver::create(o).unwrap());
    let opts = RunOptions {
        until: Some(until),
        ..RunOptions::default()
    };
    let t = Instant::now();
    let summary = {
        let mut observers: Vec<&mut dyn Observer> = Vec::new();
        if let Some(e) = exp.as_mut() {
            observers.push(e);
        }
        observers.push(rec.as_mut());
        run::run(&mut world, &mut observers, &opts).unwrap()
    };
    let wall = t.elapsed().as_secs_f64();
    let stats = exp.as_ref().map(|e| e.stats()).unwrap_or_default();
    let per = |s: f64| 1e3 * s / stats.frames.max(1) as f64;
    Outcome {
        wall,
        frames: summary.frames,
        write_ms: per(stats.write_seconds),
        mesh_ms: per(stats.mesh_seconds),
    }
}

fn main() {
    let args = Args::from_env("export_cost -- [SECONDS] [ROUNDS]", &[], &[]);
    let until: f64 = args.at(0, "a simulated time in s", 0.08);
    let rounds: usize = args.at(1, "a count of rounds", 3);
    let formats = vec![ExportFormat::Ply, ExportFormat::Vtk];
    let variants: Vec<(&str, Option<ExportOptions>)> = vec![
        ("recording only", None),
        (
            "recording + PLY + VTK",
            Some(ExportOptions::new(tmp("particles"), formats.clone())),
        ),
        (
            "recording + PLY + VTK + surface",
            Some(ExportOptions {
                surface: Some(SurfaceParams::default()),
                ..ExportOptions::new(tmp("surface"), formats)
            }),
        ),
    ];
    let mut walls = vec![Vec::new(); variants.len()];
    let mut last = Vec::new();
    for _ in 0..rounds {
        last.clear();
        for (k, (_, opts)) in variants.iter().enumerate() {
            let o = one_run(until, opts.clone());
            eprintln!("{}: {:.2} s", variants[k].0, o.wall);
            walls[k].push(o.wall);
            last.push(o);
        }
    }
    let base = median(&walls[0]);
    for (k, (label, _)) in variants.iter().enumerate() {
        let m = median(&walls[k]);
        let o = &last[k];
        println!(
            "{label}: {m:.2} s wall (median of {rounds}), {} frames, {:+.1} % over recording \
             only; export thread {:.1} ms a frame writing, {:.1} ms meshing",
            o.frames,
            100.0 * (m / base - 1.0),
            o.write_ms,
            o.mesh_ms
        );
    }
    // `tmp("")` ends in a separator, so its parent would be the system temp folder itself.
    let _ = std::fs::remove_dir_all(tmp("x").parent().unwrap());
}
