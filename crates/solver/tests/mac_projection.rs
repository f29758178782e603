//! The projection: divergence left after it, and agreement of the two pressure solvers.

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{CellKind, MacGrid, MacParams, PoissonSolver};

/// Deterministic pseudo-random numbers in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A 24³ box with an obstacle, a lid, and a random (divergent) initial velocity of order 1 m/s.
fn stirred_box(solver: PoissonSolver, tol: f64, prescribed_top: bool) -> MacGrid {
    let n = 24;
    let params = MacParams {
        cell_size: Some(1.0 / n as f64),
        poisson: solver,
        tolerance: tol,
        lid_velocity: [1.0, 0.0, 0.5],
        max_iterations: 100_000,
        ..Default::default()
    };
    let mut g = MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 1e-3).unwrap();
    g.mark_solid(&Aabb::new(
        Vec3::new(0.3, 0.2, 0.4),
        Vec3::new(0.6, 0.45, 0.7),
    ));
    if prescribed_top {
        g.set_prescribed_row(n);
        g.fill_prescribed(|c| (DVec3::new(0.3 * c.z, 0.0, -0.2), 9.81 * (1.0 - c.y)));
    }
    g.set_velocity_field(|x| DVec3::new(rng_at(x, 1), rng_at(x, 2), rng_at(x, 3)));
    g
}

/// A repeatable rough field of order 1.
fn rng_at(x: DVec3, salt: u64) -> f64 {
    let key = ((x.x * 1e4) as u64).wrapping_mul(73856093)
        ^ ((x.y * 1e4) as u64).wrapping_mul(19349663)
        ^ ((x.z * 1e4) as u64).wrapping_mul(83492791)
        ^ salt.wrapping_mul(2654435761);
    Lcg(key).next()
}

/// After every projection `max |div u| ≤ poisson_residual · rhs_l2` (exact: `div u = −(dt/h²) r`
/// cell by cell), hence `≤ tolerance · rhs_l2`; in a closed box `rhs_l2 = ‖div F‖₂`. We also
/// report the normalised divergence `h·max|div u| / max|u|`.
#[test]
fn divergence_after_projection_is_below_tolerance() {
    for solver in [PoissonSolver::Mgpcg, PoissonSolver::Pcg, PoissonSolver::Sor] {
        for prescribed in [false, true] {
            let tol = 1e-6;
            let mut g = stirred_box(solver, tol, prescribed);
            let h = g.cell_size();
            for step in 0..20 {
                let dt = g.stable_dt();
                let st = g.step(dt, DVec3::new(0.0, -9.81, 0.0));
                assert!(st.poisson_converged, "{st:?}");
                let bound = tol * st.rhs_l2;
                let measured = g.max_divergence();
                assert_eq!(measured, st.max_divergence);
                if !prescribed {
                    // closed: the right-hand side is div F (its compatible part)
                    assert!(st.rhs_l2 <= st.divergence_before_l2 * (1.0 + 1e-9));
                }
                let normalised = h * measured / st.max_velocity;
                if step == 0 || step == 19 {
                    println!(
                        "{solver:?} prescribed={prescribed} step {step}: max|div u| = {measured:.3e} 1/s, \
                         tol·rhs_l2 = {bound:.3e}, ‖div F‖₂ = {:.3e}, h·max|div|/|u|max = {normalised:.2e}, \
                         {} iterations",
                        st.divergence_before_l2, st.poisson_iterations
                    );
                }
                assert!(
                    measured <= bound * (1.0 + 1e-6) + 1e-13,
                    "{solver:?} step {step}: max|div u| = {measured:e} > tol·rhs_l2 = {bound:e}"
                );
                assert!(
                    normalised <= tol * 10.0,
                    "{solver:?} step {step}: h·max|div u|/|u|max = {normalised:e}"
                );
            }
        }
    }
}

/// Both fast solvers agree with SOR from the same state: the difference of the pressure fields
/// relative to the pressure's range stays within 25·tol, and of the projected velocities within
/// 10·tol of the velocity scale (a residual of `tol` bounds the error only up to the condition
/// number; the measured factors are 1–11), at tol = 1e-6 and 1e-9, closed and with a prescribed
/// top.
#[test]
fn sor_and_fast_solvers_give_the_same_field() {
    let grav = DVec3::new(0.0, -9.81, 0.0);
    for prescribed in [false, true] {
        for tol in [1e-6, 1e-9] {
            let mut a = stirred_box(PoissonSolver::Sor, tol, prescribed);
            let dt = a.stable_dt();
            let sa = a.step(dt, grav);
            assert!(sa.poisson_converged);
            for fast in [PoissonSolver::Pcg, PoissonSolver::Mgpcg] {
                let mut b = stirred_box(fast, tol, prescribed);
                let sb = b.step(dt, grav);
                assert!(sb.poisson_converged);
                let [nx, ny, nz] = a.dims();
                let (mut dp, mut pmin, mut pmax) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
                for k in 1..=nz {
                    for j in 1..=ny {
                        for i in 1..=nx {
                            if a.cell_kind(i, j, k) != CellKind::Fluid {
                                continue;
                            }
                            let (pa, pb) = (a.pressure_cell(i, j, k), b.pressure_cell(i, j, k));
                            dp = dp.max((pa - pb).abs());
                            pmin = pmin.min(pa);
                            pmax = pmax.max(pa);
                        }
                    }
                }
                let mut du = 0.0f64;
                for c in 0..3 {
                    for (x, y) in a.velocity(c).iter().zip(b.velocity(c)) {
                        du = du.max((x - y).abs());
                    }
                }
                let rel_p = dp / (pmax - pmin);
                let rel_u = du / sa.max_velocity;
                println!(
                    "prescribed={prescribed} tol={tol:e}: SOR {} it, {fast:?} {} it; \
                     max|Δp|/range(p) = {rel_p:.2e}, max|Δu|/|u|max = {rel_u:.2e}",
                    sa.poisson_iterations, sb.poisson_iterations
                );
                assert!(
                    rel_p <= 25.0 * tol,
                    "{fast:?}: pressure fields differ by {rel_p:e} of the range"
                );
                assert!(
                    rel_u <= 10.0 * tol,
                    "{fast:?}: velocity fields differ by {rel_u:e} of |u|max"
                );
            }
        }
    }
}

/// A fluid pocket sealed inside a one-cell-thick solid shell is a second closed (singular)
/// group: every solver converges, the divergence bound holds, and the pocket's pressure has zero
/// mean on its own.
#[test]
fn sealed_pocket_is_a_group_of_its_own() {
    for solver in [PoissonSolver::Mgpcg, PoissonSolver::Pcg, PoissonSolver::Sor] {
        let tol = 1e-6;
        let mut g = stirred_box(solver, tol, false);
        // shell: cells 6..=13 in every axis solid, then the inside 7..=12 fluid again
        for k in 6..=13 {
            for j in 6..=13 {
                for i in 6..=13 {
                    let inside = [i, j, k].iter().all(|c| (7..=12).contains(c));
                    let kind = if inside {
                        CellKind::Fluid
                    } else {
                        CellKind::Solid
                    };
                    g.set_cell_kind(i, j, k, kind);
                }
            }
        }
        g.set_velocity_field(|x| DVec3::new(rng_at(x, 4), rng_at(x, 5), rng_at(x, 6)));
        for step in 0..5 {
            let dt = g.stable_dt();
            let st = g.step(dt, DVec3::new(0.0, -9.81, 0.0));
            assert!(st.poisson_converged, "{solver:?} step {step}: {st:?}");
            assert!(st.max_divergence <= tol * st.rhs_l2 * (1.0 + 1e-6) + 1e-13);
            if step == 0 {
                println!(
                    "{solver:?}: {} iterations with a sealed pocket",
                    st.poisson_iterations
                );
            }
        }
        let mut sum = 0.0;
        let mut max: f64 = 0.0;
        for k in 7..=12 {
            for j in 7..=12 {
                for i in 7..=12 {
                    sum += g.pressure_cell(i, j, k);
                    max = max.max(g.pressure_cell(i, j, k).abs());
                }
            }
        }
        let mean = sum / 216.0;
        assert!(
            mean.abs() <= 1e-9 * max.max(1.0),
            "{solver:?}: pocket mean pressure {mean:e}"
        );
    }
}
