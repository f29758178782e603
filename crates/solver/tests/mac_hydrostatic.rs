//! A closed tank at rest under gravity stays at rest with hydrostatic kinematic pressure.

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{MacGrid, MacParams, PoissonSolver};

const G: f64 = 9.81;

fn tank(solver: PoissonSolver, n: usize) -> MacGrid {
    let params = MacParams {
        cell_size: Some(1.0 / n as f64),
        poisson: solver,
        ..Default::default()
    };
    MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 1e-3).expect("grid")
}

/// Largest deviation of `p` from `g·depth` (depth below the top, `H − y`), after removing the
/// best constant (closed tank: pressure is defined up to a constant).
fn hydrostatic_error(g: &MacGrid, h_top: f64) -> f64 {
    let [nx, ny, nz] = g.dims();
    let mut diffs = Vec::new();
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx {
                let y = g.cell_center(i, j, k).y;
                diffs.push(g.pressure_cell(i, j, k) - G * (h_top - y));
            }
        }
    }
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    diffs.iter().map(|d| (d - mean).abs()).fold(0.0, f64::max)
}

fn run_closed_tank(solver: PoissonSolver) {
    let mut g = tank(solver, 16);
    let grav = DVec3::new(0.0, -G, 0.0);
    let vref = (G * 1.0f64).sqrt();
    let mut worst: f64 = 0.0;
    let mut iters = 0;
    for step in 0..1000 {
        let dt = g.stable_dt().min(0.01);
        let st = g.step(dt, grav);
        assert!(st.poisson_converged, "step {step}: {st:?}");
        iters += st.poisson_iterations;
        let umax = g.max_velocity_components().max_element();
        worst = worst.max(umax);
        assert!(
            umax < 1e-6 * vref,
            "{solver:?} step {step}: |u|max = {umax:e} ≥ 1e-6·sqrt(gH) = {:e}",
            1e-6 * vref
        );
    }
    let perr = hydrostatic_error(&g, 1.0);
    println!("{solver:?}: max |u| over 1000 steps {worst:e}, pressure error {perr:e}, {iters} solver iterations");
    assert!(
        perr < 1e-6 * G,
        "{solver:?}: pressure deviates from g·depth by {perr:e}"
    );
}

#[test]
fn closed_tank_at_rest_pcg() {
    run_closed_tank(PoissonSolver::Pcg);
}

#[test]
fn closed_tank_at_rest_sor() {
    run_closed_tank(PoissonSolver::Sor);
}

#[test]
fn closed_tank_at_rest_mgpcg() {
    run_closed_tank(PoissonSolver::Mgpcg);
}

/// The top row is prescribed (the interface rows of the mixed model): `p = g·d` at its centres,
/// zero velocity. The fluid below stays at rest with `p = g·depth`, with no free constant.
#[test]
fn tank_under_prescribed_row_is_hydrostatic() {
    for solver in [PoissonSolver::Mgpcg, PoissonSolver::Pcg, PoissonSolver::Sor] {
        let n = 16;
        let mut g = tank(solver, n);
        g.set_prescribed_row(n);
        let top = 1.0;
        g.fill_prescribed(|c| (DVec3::ZERO, G * (top - c.y)));
        let grav = DVec3::new(0.0, -G, 0.0);
        let vref = (G * top).sqrt();
        for step in 0..1000 {
            let st = g.step(0.01, grav);
            assert!(st.poisson_converged, "step {step}: {st:?}");
            let umax = g.max_velocity_components().max_element();
            assert!(
                umax < 1e-6 * vref,
                "{solver:?} step {step}: |u|max = {umax:e}"
            );
        }
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            for j in 1..n {
                for i in 1..=n {
                    let y = g.cell_center(i, j, k).y;
                    worst = worst.max((g.pressure_cell(i, j, k) - G * (top - y)).abs());
                }
            }
        }
        println!("{solver:?}: |p − g·depth| ≤ {worst:e}");
        assert!(
            worst < 1e-6 * G * top,
            "{solver:?}: |p − g·depth| = {worst:e}"
        );
        // Interpolated pressure, also at the bottom wall (hydrostatic ghost extrapolation).
        for y in [0.0, 0.1, 0.5, 0.9] {
            let p = g.pressure_at(DVec3::new(0.5, y, 0.5));
            assert!(
                (p - G * (top - y)).abs() < 1e-5 * G,
                "pressure_at(y = {y}) = {p}, expected {}",
                G * (top - y)
            );
        }
    }
}

/// A shortened mesh: a 16 × 24 × 8 grid whose row 15 is the interface (rows 15–16 prescribed,
/// rows above outside the mesh), with an obstacle on the floor. The prescribed cells carry the
/// hydrostatic pressure of a free surface at y = 1 and zero velocity; the fluid below stays at
/// rest with `p = g·depth`, and the markers' sampling helpers see the same.
#[test]
fn shortened_mesh_under_prescribed_interface_is_hydrostatic() {
    let h = 1.0 / 16.0;
    let params = MacParams {
        cell_size: Some(h),
        ..Default::default()
    };
    let domain = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.5, 0.5));
    let mut g = MacGrid::new(domain, &params, 1e-3).unwrap();
    assert_eq!(g.dims(), [16, 24, 8]);
    g.mark_solid(&Aabb::new(
        Vec3::new(0.25, 0.0, 0.0),
        Vec3::new(0.5, 0.25, 0.25),
    ));
    let j_top = 15;
    g.set_prescribed_row(j_top);
    let cells = g.prescribed_cells();
    assert_eq!(cells.len(), 2 * 16 * 8);
    assert!(cells.iter().all(|c| c[1] == j_top || c[1] == j_top + 1));
    assert_eq!(g.cell_kind(3, 17, 3), macsph_solver::mac::CellKind::Solid);
    let surface = 1.0;
    let grav = DVec3::new(0.0, -G, 0.0);
    for step in 0..300 {
        g.fill_prescribed(|c| (DVec3::ZERO, G * (surface - c.y)));
        let st = g.step(0.01, grav);
        assert!(st.poisson_converged);
        let umax = g.max_velocity_components().max_element();
        assert!(
            umax < 1e-6 * (G * surface).sqrt(),
            "step {step}: |u|max = {umax:e}"
        );
    }
    let mut worst: f64 = 0.0;
    for k in 1..=8 {
        for j in 1..j_top {
            for i in 1..=16 {
                if g.cell_kind(i, j, k) == macsph_solver::mac::CellKind::Fluid {
                    let y = g.cell_center(i, j, k).y;
                    worst = worst.max((g.pressure_cell(i, j, k) - G * (surface - y)).abs());
                }
            }
        }
    }
    assert!(worst < 1e-6 * G, "|p − g·depth| = {worst:e}");
    let p = g.pressure_at(DVec3::new(0.8, 0.3, 0.3));
    assert!((p - G * 0.7).abs() < 1e-5 * G, "pressure_at = {p}");
    assert!(g.velocity_at(DVec3::new(0.8, 0.3, 0.3)).length() < 1e-6);
}
