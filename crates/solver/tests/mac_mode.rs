//! `mode = "mac"`: the MAC grid alone, run through `World` from a scene file.

mod common;

use glam::DVec3;
use macsph_solver::metrics;
use macsph_solver::particles::ParticleClass;
use macsph_solver::scene::Scene;
use macsph_solver::validation::errors::centreline_error;
use macsph_solver::world::World;

/// Every particle is a marker inside an open cell of the grid and inside the container.
fn assert_markers_inside(world: &World, what: &str) {
    let grid = world.mac_grid().expect("mac mode has a grid");
    let p = world.particles();
    for (i, x) in p.x.iter().enumerate() {
        assert!(
            grid.is_open(x.as_dvec3()) && world.walls().is_fluid(*x),
            "{what}, step {}: marker {} at {:?} left the fluid cells",
            world.step_count(),
            p.id[i],
            x.to_array()
        );
    }
}

/// The bundled cavity (Re = 100, 32 × 32 × 2 cells, quasi-2D) run step by step through `World`
/// to steady state (the grid's `u` changes by less than 1e-5 of the lid speed per second):
/// the centreline velocities are within 3 % of the lid speed of Ghia, Ghia & Shin (1982), and
/// every marker stays inside the fluid cells after every step.
#[test]
fn cavity_scene_reaches_the_ghia_profile() {
    let mut world = common::world("cavity.toml");
    assert_eq!(world.mode().name(), "mac");
    assert!(world
        .particles()
        .class
        .iter()
        .all(|&c| c == ParticleClass::Mac));
    let ghia = common::references()
        .ghia_re100()
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert!(ghia.u.len() >= 10, "too few reference points");
    let lid = 1.0;
    let t0 = std::time::Instant::now();
    let mut prev = world.mac_grid().unwrap().velocity(0).to_vec();
    let mut prev_time = world.time();
    let mut change = f64::INFINITY;
    while world.time() < 40.0 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let st = world.mac_stats().unwrap();
        assert!(st.poisson_converged, "step {}: {st:?}", world.step_count());
        assert_markers_inside(&world, "cavity");
        if world.step_count().is_multiple_of(50) {
            let u = world.mac_grid().unwrap().velocity(0);
            let dmax = u
                .iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            change = dmax / (world.time() - prev_time);
            prev.copy_from_slice(u);
            prev_time = world.time();
            if change < 1e-5 * lid {
                break;
            }
        }
    }
    assert!(
        change < 1e-5 * lid,
        "not steady at t = {}: {change:e}",
        world.time()
    );
    let g = world.mac_grid().unwrap();
    let zmid = 0.5 * world.walls().container.max.z as f64;
    let at = |x: f64, y: f64| g.velocity_at(DVec3::new(x, y, zmid));
    let worst = centreline_error(&ghia, |y| at(0.5, y).x, |x| at(x, 0.5).y, lid).max * lid;
    println!(
        "cavity through World: steady at t = {:.2} s after {} steps, worst centreline error {:.4} of \
         the lid speed, {:.1} s",
        world.time(),
        world.step_count(),
        worst / lid,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        worst <= 0.03 * lid,
        "centreline velocities differ from Ghia et al. by {worst:.4} (> 3 % of the lid speed)"
    );
    // The markers moved with the flow: the fastest is near the lid speed, none faster than it by
    // more than the interpolation allows.
    let vmax = world
        .particles()
        .v
        .iter()
        .map(|v| v.length())
        .fold(0.0f32, f32::max);
    assert!(
        vmax > 0.5 * lid as f32 && vmax < 1.1 * lid as f32,
        "fastest marker {vmax} m/s"
    );
}

/// The bundled closed tank at rest under gravity stays at rest for 1000 steps (grid velocities
/// below 1e-6·sqrt(gH), markers unmoved), with the kinematic pressure equal to `g·depth` up to a
/// constant (the tank is closed), to 1e-6·gH.
#[test]
fn mac_tank_scene_stays_at_rest() {
    let mut world = common::world("mac_tank.toml");
    let x0 = world.particles().x.clone();
    let g = 9.81f64;
    let height = world.walls().container.size().y as f64;
    let vref = (g * height).sqrt();
    for _ in 0..1000 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let grid = world.mac_grid().unwrap();
        let umax = grid.max_velocity_components().max_element();
        assert!(
            umax < 1e-6 * vref,
            "step {}: |u|max = {umax:e} m/s ≥ 1e-6·sqrt(gH)",
            world.step_count()
        );
        assert!(world.mac_stats().unwrap().poisson_converged);
    }
    assert_markers_inside(&world, "mac tank");
    let moved = world
        .particles()
        .x
        .iter()
        .zip(&world.particles().id)
        .map(|(x, &id)| (*x - x0[id as usize]).length())
        .fold(0.0f32, f32::max);
    assert!(moved < 1e-6, "a marker moved by {moved} m");
    let grid = world.mac_grid().unwrap();
    let [nx, ny, nz] = grid.dims();
    let mut diffs = Vec::new();
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx {
                let y = grid.cell_center(i, j, k).y;
                diffs.push(grid.pressure_cell(i, j, k) - g * (height - y));
            }
        }
    }
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let worst = diffs.iter().map(|d| (d - mean).abs()).fold(0.0, f64::max);
    assert!(
        worst < 1e-6 * g * height,
        "pressure deviates from g·depth by {worst:e} m²/s²"
    );
    assert!(
        world.time() > 9.99,
        "1000 steps of max_dt reach 10 s, got {}",
        world.time()
    );
}

/// Runs with a grid add the grid's columns to the metrics; SPH runs keep theirs.
#[test]
fn grid_metrics_appear_only_with_a_grid() {
    let mut world = common::world("mac_tank.toml");
    world.step().unwrap();
    let names = metrics::column_names(&world);
    let row = metrics::row(&world, 1.0);
    assert_eq!(names.len(), row.values.len());
    for col in [
        "poisson_iterations",
        "poisson_residual",
        "max_divergence",
        "stage_mac_momentum_poisson_ms",
        "stage_markers_ms",
    ] {
        let k = names
            .iter()
            .position(|n| n == col)
            .unwrap_or_else(|| panic!("no column {col} in {names:?}"));
        assert!(row.values[k].is_finite() && row.values[k] >= 0.0, "{col}");
    }
    let k = names.iter().position(|n| n == "n_mac").unwrap();
    assert_eq!(row.values[k] as usize, world.len());
    let sph = common::world("hydrostatic.toml");
    let sph_names = metrics::column_names(&sph);
    assert!(
        !sph_names.iter().any(|n| n.starts_with("poisson")),
        "{sph_names:?}"
    );
}

/// A malformed `[mac]` table is refused with the file, the field as `mac.<field>` and its line.
#[test]
fn malformed_mac_sections_name_field_and_line() {
    let base = std::fs::read_to_string(common::repo("scenes/cavity.toml")).unwrap();
    let cases = [
        (
            "cell_size = 0.03125",
            "cell_size = 0.03125\nbogus = 1",
            "bogus",
            "mac.bogus",
        ),
        (
            "cell_size = 0.03125",
            "cell_size = 0.03125\npoisson = \"jacobi\"",
            "jacobi",
            "mac.poisson",
        ),
        (
            "cell_size = 0.03125",
            "cell_size = 0.03125\ntolerance = -1e-6",
            "tolerance",
            "mac.tolerance",
        ),
        (
            "z_min = \"free_slip\"",
            "z_min = \"sticky\"",
            "sticky",
            "mac.walls.z_min",
        ),
        (
            "cell_size = 0.03125",
            "cell_size = 0.03",
            "cell_size = 0.03",
            "mac.cell_size",
        ),
    ];
    for (from, to, needle, field) in cases {
        let text = base.replacen(from, to, 1);
        assert_ne!(text, base);
        let e = Scene::parse(std::path::Path::new("scenes/bad_cavity.toml"), text.clone())
            .expect_err(field);
        let line = common::line_of(&text, needle);
        let shown = e.to_string();
        assert_eq!(e.line, Some(line), "{shown}");
        assert!(
            shown.contains(&format!("`{field}`")) && shown.contains("scenes/bad_cavity.toml"),
            "{shown}"
        );
        assert!(
            shown.contains(&format!("bad_cavity.toml:{line}:")),
            "{shown}"
        );
    }
}

/// `mode = "mac"` is for closed, completely filled domains: a free surface is refused at `mode`.
#[test]
fn mac_mode_refuses_a_free_surface() {
    let base = std::fs::read_to_string(common::repo("scenes/mac_tank.toml")).unwrap();
    let text = base.replacen(
        "box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.4, 0.4] }",
        "box = { min = [0.0, 0.0, 0.0], max = [0.4, 0.3, 0.4] }",
        1,
    );
    assert_ne!(text, base);
    let e = Scene::from_text(&text).expect_err("free surface");
    assert_eq!(e.field, "mode", "{e}");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "mode = \"mac\"")),
        "{e}"
    );
    assert!(e.message.contains("completely filled"), "{e}");
}
