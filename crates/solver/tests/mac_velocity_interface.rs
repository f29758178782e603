//! The MAC grid's velocity interface (`MacGrid::set_velocity_interface`): prescribed cells give
//! the fluid the normal velocity on the faces between them and the level of its pressure.

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{CellKind, MacGrid, MacParams, PoissonSolver, Prescription};

const G: f64 = 9.81;

fn tank(n: usize, solver: PoissonSolver) -> MacGrid {
    let params = MacParams {
        cell_size: Some(1.0 / n as f64),
        poisson: solver,
        ..Default::default()
    };
    let mut g = MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 1e-3).expect("grid");
    g.set_prescribed_row(n - 1);
    g.set_velocity_interface(true);
    g
}

/// At rest under gravity with `p = g·(1 − y)` given in the top rows, the fluid stays at rest
/// (below 1e-6·sqrt(gH)) for 500 steps and its pressure is `g·depth` with no free constant (the level comes from the
/// prescribed cells).
#[test]
fn tank_under_a_velocity_interface_is_hydrostatic() {
    for solver in [PoissonSolver::Mgpcg, PoissonSolver::Pcg, PoissonSolver::Sor] {
        let n = 16;
        let mut g = tank(n, solver);
        assert!(g.velocity_interface());
        let grav = DVec3::new(0.0, -G, 0.0);
        for step in 0..500 {
            g.fill_prescribed(|c| (DVec3::ZERO, G * (1.0 - c.y)));
            let st = g.step(0.01, grav);
            assert!(st.poisson_converged, "{solver:?} step {step}: {st:?}");
            let umax = g.max_velocity_components().max_element();
            assert!(
                umax < 1e-6 * G.sqrt(),
                "{solver:?} step {step}: |u|max = {umax:e} ≥ 1e-6·sqrt(gH)"
            );
        }
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            for j in 1..n - 1 {
                for i in 1..=n {
                    let y = g.cell_center(i, j, k).y;
                    worst = worst.max((g.pressure_cell(i, j, k) - G * (1.0 - y)).abs());
                }
            }
        }
        assert!(worst < 1e-6 * G, "{solver:?}: |p − g·depth| = {worst:e}");
    }
}

/// A non-uniform interface velocity with a net flux: the faces under the prescribed row carry the
/// given vertical velocity less its mean, the fluid is divergence-free to the solver's bound, and
/// the pressure level follows the prescribed pressure (shifting it by a constant shifts the fluid's
/// pressure by the same constant and leaves the velocities alone).
#[test]
fn interface_velocity_is_imposed_and_pressure_level_follows() {
    let n = 16;
    let run = |offset: f64| {
        let mut g = tank(n, PoissonSolver::Mgpcg);
        let row = n - 1;
        let vel = |c: DVec3| {
            DVec3::new(
                0.0,
                0.05 + 0.2
                    * (2.0 * std::f64::consts::PI * c.x).sin()
                    * (std::f64::consts::PI * c.z).cos(),
                0.0,
            )
        };
        g.fill_prescribed(|c| (vel(c), offset + 0.3 * c.x));
        let st = g.step(0.005, DVec3::new(0.0, -G, 0.0));
        assert!(st.poisson_converged, "{st:?}");
        assert!(
            st.max_divergence <= 1e-6 * st.rhs_l2 * 1.0001 + 1e-12,
            "divergence {} after the projection (bound {})",
            st.max_divergence,
            1e-6 * st.rhs_l2
        );
        // The given faces: the prescribed cell's vertical velocity less the mean (0.05 + mean of
        // the sine term over the cell centres).
        let mut mean = 0.0;
        for k in 1..=n {
            for i in 1..=n {
                mean += vel(g.cell_center(i, row, k)).y;
            }
        }
        mean /= (n * n) as f64;
        for k in 1..=n {
            for i in 1..=n {
                assert_eq!(g.cell_kind(i, row, k), CellKind::Prescribed);
                let face = g.velocity(1)[g.index(i, row - 1, k)];
                let want = vel(g.cell_center(i, row, k)).y - mean;
                assert!(
                    (face - want).abs() < 1e-12,
                    "face ({i}, {k}): {face} vs {want}"
                );
            }
        }
        g
    };
    let a = run(0.0);
    let b = run(2.5);
    let mut dp: Vec<f64> = Vec::new();
    for k in 1..=n {
        for j in 1..n - 1 {
            for i in 1..=n {
                dp.push(b.pressure_cell(i, j, k) - a.pressure_cell(i, j, k));
            }
        }
    }
    assert!(
        dp.iter().all(|d| (d - 2.5).abs() < 1e-9),
        "pressure shift {:?}..{:?}",
        dp.iter().cloned().fold(f64::INFINITY, f64::min),
        dp.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    );
    for axis in 0..3 {
        let d = a
            .velocity(axis)
            .iter()
            .zip(b.velocity(axis))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(d < 1e-12, "velocities depend on the pressure level: {d:e}");
    }
    // The level: averaged over the interface faces, the top fluid row's pressure extrapolated
    // hydrostatically to the prescribed centres equals the prescribed pressure.
    let row = n - 1;
    let mut sum = 0.0;
    for k in 1..=n {
        for i in 1..=n {
            let given = 0.3 * a.cell_center(i, row, k).x;
            sum += given - (a.pressure_cell(i, row - 1, k) - G / n as f64);
        }
    }
    assert!(
        (sum / (n * n) as f64).abs() < 1e-9,
        "level off by {}",
        sum / (n * n) as f64
    );
}

/// The interface faces take the normal velocity the prescription gives for them, not the cell
/// centre's: on the lower faces of the top row (less the mean over all interface faces), and on
/// the side faces of a column whose top has been lowered, where the cell beside is fluid.
#[test]
fn interface_faces_take_the_face_velocity_not_the_centre_velocity() {
    let n = 8;
    let mut g = tank(n, PoissonSolver::Mgpcg);
    let row = n - 1;
    // Column (4, 4) is prescribed one row lower: its cell at row − 1 has fluid on four sides.
    g.set_column_top(4, 4, row - 1);
    let cells = g.prescribed_cells();
    let centre = DVec3::new(0.3, -0.7, 0.2);
    // Each face's own value, distinct from the centre's and from every other face's.
    let face_value = |[i, j, k]: [usize; 3], axis: usize, upper: bool| {
        0.01 * (i + 10 * j + 100 * k) as f64 + 0.001 * axis as f64 + if upper { 0.5 } else { 0.0 }
    };
    for &c in &cells {
        let mut value = Prescription::uniform(centre, 0.0);
        for a in 0..3 {
            value.lower[a] = face_value(c, a, false);
            value.upper[a] = face_value(c, a, true);
        }
        g.set_prescribed(c[0], c[1], c[2], value);
    }
    g.step(0.001, DVec3::new(0.0, -G, 0.0));
    // Every interface face, with the value it was given and its outward sign.
    let mut faces = Vec::new();
    for &[i, j, k] in &cells {
        for a in 0..3 {
            let mut below = [i, j, k];
            below[a] -= 1;
            if g.cell_kind(below[0], below[1], below[2]) == CellKind::Fluid {
                let at = g.index(below[0], below[1], below[2]);
                faces.push((a, at, face_value([i, j, k], a, false), 1.0));
            }
            let mut above = [i, j, k];
            above[a] += 1;
            if g.cell_kind(above[0], above[1], above[2]) == CellKind::Fluid {
                faces.push((a, g.index(i, j, k), face_value([i, j, k], a, true), -1.0));
            }
        }
    }
    let sides = faces.iter().filter(|f| f.0 != 1).count();
    assert_eq!(
        sides, 4,
        "the lowered column's cell has four fluid neighbours beside it"
    );
    let mean = faces.iter().map(|f| f.2 * f.3).sum::<f64>() / faces.len() as f64;
    for &(a, at, given, sign) in &faces {
        let face = g.velocity(a)[at];
        let want = given - sign * mean;
        assert!(
            (face - want).abs() < 1e-12,
            "axis {a} face {at}: {face}, want {want} (the centre's would be {})",
            centre[a] - sign * mean
        );
    }
}
