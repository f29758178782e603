//! Lid-driven cavity at Re = 100, quasi-2D, against Ghia, Ghia & Shin (1982).

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{MacGrid, MacParams, WallKind, WallOverrides};
use macsph_solver::validation::errors::centreline_error;
use macsph_solver::validation::reference::{Ghia, References};

/// Runs the cavity on `n × n × 2` cells to steady state; returns the largest deviation from the
/// reference at its points, in units of the lid speed.
fn cavity(n: usize, ghia: &Ghia, verbose: bool) -> f64 {
    let h = 1.0 / n as f64;
    let lid = 1.0;
    let re = 100.0;
    let nu = lid * 1.0 / re;
    let params = MacParams {
        cell_size: Some(h),
        lid_velocity: [lid, 0.0, 0.0],
        wall: Some(WallKind::NoSlip),
        walls: WallOverrides {
            z_min: Some(WallKind::FreeSlip),
            z_max: Some(WallKind::FreeSlip),
            ..Default::default()
        },
        ..Default::default()
    };
    let domain = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 1.0, (2.0 * h) as f32));
    let mut g = MacGrid::new(domain, &params, nu).expect("grid");
    assert_eq!(g.dims(), [n, n, 2]);
    let t0 = std::time::Instant::now();
    let mut steps = 0;
    let mut change = f64::INFINITY;
    let mut prev = g.velocity(0).to_vec();
    while g.time() < 40.0 {
        let dt = g.stable_dt();
        let st = g.step(dt, DVec3::ZERO);
        assert!(st.poisson_converged, "{st:?}");
        steps += 1;
        if steps % 50 == 0 {
            // steady when the field changes by < 1e-5 of the lid speed per unit time
            let u = g.velocity(0);
            let dmax = u
                .iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            change = dmax / (50.0 * dt);
            prev.copy_from_slice(u);
            if change < 1e-5 * lid {
                break;
            }
        }
    }
    let zmid = h;
    if verbose {
        for &(y, u_ref) in &ghia.u {
            let u = g.velocity_at(DVec3::new(0.5, y, zmid)).x;
            println!(
                "u(0.5, {y:.4}) = {u:+.5}  Ghia {u_ref:+.5}  err {:+.4}",
                u - u_ref
            );
        }
        for &(x, v_ref) in &ghia.v {
            let v = g.velocity_at(DVec3::new(x, 0.5, zmid)).y;
            println!(
                "v({x:.4}, 0.5) = {v:+.5}  Ghia {v_ref:+.5}  err {:+.4}",
                v - v_ref
            );
        }
    }
    let at = |x: f64, y: f64| g.velocity_at(DVec3::new(x, y, zmid));
    let worst = centreline_error(ghia, |y| at(0.5, y).x, |x| at(x, 0.5).y, lid).max * lid;
    println!(
        "{n}×{n}×2: t = {:.2} after {steps} steps, d|u|/dt = {change:e}, worst error {worst:.4} of the lid speed, {:.1} s",
        g.time(),
        t0.elapsed().as_secs_f64()
    );
    assert!(change < 1e-5 * lid, "{n}: not steady: |du/dt| = {change:e}");
    worst / lid
}

/// Re = 100 (lid speed 1, unit cavity, ν = 0.01), quasi-2D: 2 cells in z with free-slip z walls,
/// no-slip elsewhere, the lid `u = 1` on top. At steady state (`max |Δu|/Δt < 1e-5`) the
/// velocities along both centrelines, sampled with `velocity_at` at Ghia et al.'s points, are
/// within 3 % of the lid speed of the reference on 32 × 32 cells, and the error shrinks at least
/// like `h^1.5` from 16 × 16 to 32 × 32 (the scheme is second order in space: measured ×4).
#[test]
fn lid_driven_cavity_re100_matches_ghia() {
    let ghia = References::in_repo()
        .ghia_re100()
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert!(ghia.u.len() >= 10, "too few reference points");
    let coarse = cavity(16, &ghia, false);
    let fine = cavity(32, &ghia, true);
    println!(
        "worst error: 16² {coarse:.4}, 32² {fine:.4} of the lid speed, ratio {:.2}",
        coarse / fine
    );
    assert!(
        fine <= 0.03,
        "32²: centreline velocities differ from Ghia et al. by {fine:.4} (> 3 % of the lid speed)"
    );
    assert!(
        coarse / fine >= 2f64.powf(1.5),
        "error does not converge: 16² {coarse:.4}, 32² {fine:.4}"
    );
}
