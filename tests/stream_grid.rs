//! The MAC grid in the recording: the mid-plane's cells with their pressure and velocity, and
//! the grid's cell of largest |div u| marked, in `mac` and `mixed` runs; `--mac-slice off` and
//! pure SPH runs log none of it.

use macsph::stream::{self, decode_rrd, layout, RrdSummary, StreamArgs, Switch};
use macsph_solver::mac::{CellKind, MacGrid};
use macsph_solver::observe::GridSlice;
use macsph_solver::particles::ParticleClass;
use macsph_solver::run::{self, RunOptions};
use macsph_solver::world::World;

mod common;

fn tmp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("macsph-stream-grid-{}-{name}", std::process::id()))
}

/// The fluid cell of largest |div u|, by brute force over the whole grid.
fn worst_cell(g: &MacGrid) -> ([usize; 3], f64) {
    let [nx, ny, nz] = g.dims();
    // Index order (`i` fastest): the first of equal cells wins.
    let (mut best, mut best_abs) = (([0; 3], 0.0), -1.0f64);
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx {
                let d = g.divergence(i, j, k);
                if g.cell_kind(i, j, k) == CellKind::Fluid && d.abs() > best_abs {
                    (best, best_abs) = (([i, j, k], d), d.abs());
                }
            }
        }
    }
    best
}

/// The slice's cells that are not solid, as the recording should hold them.
fn open_cells(g: &MacGrid, k: usize) -> usize {
    let [nx, ny, _] = g.dims();
    (1..=ny)
        .flat_map(|j| (1..=nx).map(move |i| (i, j)))
        .filter(|&(i, j)| g.cell_kind(i, j, k) != CellKind::Solid)
        .count()
}

/// Saves `frames` frames of `world`, `steps` steps apart, each with its grid slice, to a
/// recording named `name`; returns the slices sent and the recording read back.
fn record(
    world: &mut World,
    name: &str,
    frames: usize,
    steps: usize,
) -> (Vec<GridSlice>, RrdSummary) {
    let rrd = tmp(name);
    let mut obs = stream::open(&StreamArgs {
        save: Some(rrd.clone()),
        ..StreamArgs::default()
    })
    .unwrap()
    .unwrap();
    obs.begin(&run::run_info(world)).unwrap();
    let mut sent = Vec::new();
    for n in 0..frames {
        if n > 0 {
            for _ in 0..steps {
                world.step().unwrap_or_else(|e| panic!("{e}"));
            }
        }
        let g = world.mac_grid().expect("a grid");
        let mut f = run::frame(world, obs.wants_velocities());
        f.grid = Some(run::grid_slice(g, world.tait().rho0));
        let s = f.grid.as_ref().unwrap();
        // The slice sent is the grid's: its cell count, divergences and worst cell.
        let [nx, ny, _] = g.dims();
        assert_eq!(s.centres.len(), open_cells(g, s.k), "frame {n}");
        assert_eq!(
            s.centres.len(),
            nx * ny,
            "frame {n}: these scenes have no solids"
        );
        for (c, d) in s.divergence.iter().enumerate() {
            let (i, j) = (c % nx + 1, c / nx + 1);
            assert_eq!(
                *d,
                g.divergence(i, j, s.k) as f32,
                "cell ({i}, {j}, {})",
                s.k
            );
        }
        let (cell, d) = worst_cell(g);
        let m = s.max_divergence.expect("a worst cell");
        assert_eq!(m.cell, cell, "frame {n}: worst cell");
        assert_eq!(m.value, d as f32, "frame {n}");
        // At rest every cell ties; once the flow moves, one cell is the worst.
        assert!(
            n == 0 || d != 0.0,
            "frame {n}: a flow without divergence tests nothing"
        );
        sent.push(s.clone());
        obs.frame(&f).unwrap();
    }
    obs.finish().unwrap();
    let s = decode_rrd(&rrd).unwrap();
    let _ = std::fs::remove_file(&rrd);
    (sent, s)
}

fn temporal<'a>(s: &'a RrdSummary, path: &str) -> Vec<&'a stream::RowSummary> {
    let e = s
        .entity(path)
        .unwrap_or_else(|| panic!("no {path} in {:?}", s.paths()));
    let mut rows: Vec<_> = e.rows.iter().filter(|r| !r.is_static).collect();
    rows.sort_by_key(|r| r.times["step"]);
    rows
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The lid-driven cavity (32 × 32 × 2 cells): every frame holds the mid-plane's 1024 cells
/// with finite pressures, divergences and velocities, and marks the worst cell of the grid.
#[test]
fn a_mac_run_records_the_mid_plane_and_marks_the_worst_cell() {
    let mut world = common::world("cavity.toml");
    let (sent, s) = record(&mut world, "cavity.rrd", 4, 5);

    let cells = temporal(&s, layout::GRID_SLICE_PRESSURE);
    let arrows = temporal(&s, layout::GRID_SLICE_VELOCITY);
    let marks = temporal(&s, layout::GRID_MAX_DIVERGENCE);
    assert_eq!(cells.len(), sent.len());
    assert_eq!(arrows.len(), sent.len());
    assert_eq!(marks.len(), sent.len());
    for (n, sl) in sent.iter().enumerate() {
        assert_eq!(sl.centres.len(), 32 * 32);
        let row = cells[n];
        assert_eq!(row.positions, sl.centres, "frame {n}: cell centres");
        let (p, d) = (&row.numbers["pressure"], &row.numbers["divergence"]);
        assert_eq!((p.len(), d.len()), (1024, 1024), "frame {n}");
        assert!(finite(p) && finite(d), "frame {n}: non-finite values");
        assert!(
            n == 0 || p.iter().any(|&x| x != p[0]),
            "frame {n}: a flat pressure"
        );
        assert_eq!(row.colors.len(), 1024, "frame {n}: a colour a cell");
        // Every cell's centre is on the plane z = const.
        assert!(row.positions.iter().all(|c| c[2] == sl.centres[0][2]));

        let a = arrows[n];
        assert_eq!(a.positions, sl.centres, "frame {n}: arrow origins");
        assert_eq!(a.vectors.len(), 1024);
        assert!(a.vectors.iter().flatten().all(|x| x.is_finite()));
        if n > 0 {
            assert!(
                a.vectors.iter().any(|v| v[0] != 0.0),
                "frame {n}: the lid drives no flow"
            );
        }

        let m = marks[n];
        let worst = sl.max_divergence.unwrap();
        assert_eq!(
            m.positions,
            vec![worst.centre],
            "frame {n}: marker position"
        );
        assert_eq!(m.numbers["divergence"], vec![worst.value as f64]);
        let [i, j, k] = worst.cell;
        let label = m.texts.join(" ");
        assert!(
            label.contains(&format!("({i}, {j}, {k})")) && label.contains("div"),
            "frame {n}: label {label:?}"
        );
    }
}

/// Through the run loop: a `mac` run records the slice every frame unless `--mac-slice off`; a
/// pure SPH run has no grid to slice.
#[test]
fn the_run_loop_sends_the_slice_when_asked() {
    for (scene, slice, until) in [
        ("cavity.toml", Switch::On, 0.25),
        ("cavity.toml", Switch::Off, 0.25),
        ("hydrostatic.toml", Switch::On, 0.05),
    ] {
        let expect = scene == "cavity.toml" && slice == Switch::On;
        let mut world = common::world(scene);
        let rrd = tmp(&format!("{scene}-{slice:?}.rrd"));
        let mut obs = stream::open(&StreamArgs {
            save: Some(rrd.clone()),
            mac_slice: slice,
            ..StreamArgs::default()
        })
        .unwrap()
        .unwrap();
        let summary = run::run(
            &mut world,
            &mut [obs.as_mut()],
            &RunOptions {
                until: Some(until),
                ..Default::default()
            },
        )
        .unwrap();
        let s = decode_rrd(&rrd).unwrap();
        let _ = std::fs::remove_file(&rrd);
        let frames = |path: &str| s.entity(path).map_or(0, |e| e.frames("step"));
        assert!(
            summary.frames >= 2
                && frames(&layout::class_path(ParticleClass::Sph)) + frames("fluid/mac") >= 2,
            "{scene}: {} frames",
            summary.frames
        );
        let want = if expect { summary.frames as usize } else { 0 };
        for path in [layout::GRID_SLICE_PRESSURE, layout::GRID_MAX_DIVERGENCE] {
            assert_eq!(frames(path), want, "{scene}, --mac-slice {slice:?}: {path}");
        }
    }
}

/// The mixed model's shortened mesh: the slice holds its non-solid cells (the prescribed row
/// under the band among them) with finite, hydrostatic-sized pressures.
#[test]
fn a_mixed_run_records_the_slice_of_the_shortened_mesh() {
    let mut world = common::coarse_world("drop.toml", "mixed", |t| t);
    let (sent, s) = record(&mut world, "drop-mixed.rrd", 2, 2);
    let g = world.mac_grid().unwrap();
    let [nx, ny, _] = g.dims();
    let rows = temporal(&s, layout::GRID_SLICE_PRESSURE);
    assert_eq!(rows.len(), 2);
    for (row, sl) in rows.iter().zip(&sent) {
        assert_eq!(row.positions.len(), nx * ny);
        assert_eq!(row.positions, sl.centres);
        assert!(finite(&row.numbers["pressure"]));
    }
    // After two steps the mesh holds the pool's weight: positive pressures of the order of
    // ρ0·g·depth, none beyond twice the container's height of water.
    let p = &rows[1].numbers["pressure"];
    let top = 2.0 * world.tait().rho0 as f64 * 9.81 * 0.5;
    assert!(
        p.iter().all(|&x| x.abs() < top) && p.iter().any(|&x| x > 100.0),
        "pressures {:?}",
        &p[..8]
    );
}
