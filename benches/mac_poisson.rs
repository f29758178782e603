//! Pressure Poisson solve: red-black SOR against multigrid-preconditioned CG (`mgpcg`, the
//! default) and MIC(0)-PCG (`pcg`) on 64³ and 128³ grids, and whole-step time.
//!
//! The right-hand side is the first pressure solve of a closed, stirred box: a rough random
//! velocity field (order 1 m/s on every face) under gravity, so every frequency is present; the
//! initial guess is zero. All solvers stop at the same relative residual 1e-6. SOR runs with
//! GDN98's ω = 1.7 (the default) and with the near-optimal ω = 2/(1 + sin(π/n)). Times are
//! medians of the runs (SOR at 128³: one run).
//!
//! `cargo bench --bench mac_poisson` (env: `MAC_BENCH_SIZES=64,128`, `MAC_BENCH_RUNS=5`,
//! `MAC_BENCH_SOR_CAP=20000` caps SOR's iterations; a capped run is extrapolated from its
//! measured convergence rate and marked so).

mod shared;
use shared::median;

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{MacGrid, MacParams, PoissonSolver};
use std::time::Instant;

fn rough(x: DVec3, salt: u64) -> f64 {
    let mut k = ((x.x * 1e5) as u64).wrapping_mul(73856093)
        ^ ((x.y * 1e5) as u64).wrapping_mul(19349663)
        ^ ((x.z * 1e5) as u64).wrapping_mul(83492791)
        ^ salt.wrapping_mul(2654435761);
    k = k
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    k ^= k >> 29;
    k = k.wrapping_mul(0xbf58476d1ce4e5b9);
    ((k >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

struct Row {
    iterations: usize,
    residual: f64,
    solve_ms: f64,
    step_ms: f64,
    extrapolated: bool,
}

fn bench(n: usize, solver: PoissonSolver, omega: f64, runs: usize, cap: usize) -> Row {
    let params = MacParams {
        cell_size: Some(1.0 / n as f64),
        poisson: solver,
        sor_omega: omega,
        tolerance: 1e-6,
        max_iterations: cap,
        ..Default::default()
    };
    let mut g = MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 1e-3).unwrap();
    let grav = DVec3::new(0.0, -9.81, 0.0);
    let dt = 0.25 / n as f64;
    let (mut solve, mut step) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..runs {
        g.set_velocity_field(|x| DVec3::new(rough(x, 1), rough(x, 2), rough(x, 3)));
        g.pressure_mut().fill(0.0);
        let t = Instant::now();
        let st = g.step(dt, grav);
        step.push(t.elapsed().as_secs_f64() * 1e3);
        solve.push(st.time_poisson * 1e3);
        last = Some(st);
    }
    let st = last.unwrap();
    let (mut solve_ms, mut iterations, mut extrapolated) =
        (median(&solve), st.poisson_iterations, false);
    let mut step_ms = median(&step);
    if !st.poisson_converged {
        // Residual after `it` iterations ≈ ρ^it: iterations to 1e-6 from the measured rate.
        let rate = st.poisson_residual.ln() / iterations as f64;
        let need = (1e-6f64.ln() / rate).ceil() as usize;
        let scale = need as f64 / iterations as f64;
        solve_ms *= scale;
        step_ms += solve_ms * (1.0 - 1.0 / scale);
        iterations = need;
        extrapolated = true;
    }
    Row {
        iterations,
        residual: st.poisson_residual,
        solve_ms,
        step_ms,
        extrapolated,
    }
}

fn main() {
    let sizes: Vec<usize> = std::env::var("MAC_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![64, 128]);
    let runs: usize = std::env::var("MAC_BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let cap: usize = std::env::var("MAC_BENCH_SOR_CAP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    println!(
        "MAC Poisson benchmark: closed stirred box, first solve, zero initial guess, tol 1e-6 relative, {} threads",
        rayon::current_num_threads()
    );
    println!(
        "{:>5}  {:<24} {:>7} {:>10} {:>10} {:>10} {:>9}",
        "grid", "solver", "iters", "residual", "solve ms", "step ms", "×MGPCG"
    );
    for &n in &sizes {
        let mg = bench(n, PoissonSolver::Mgpcg, 1.7, runs, 10_000);
        let pcg = bench(n, PoissonSolver::Pcg, 1.7, runs, 10_000);
        let omega_opt = 2.0 / (1.0 + (std::f64::consts::PI / n as f64).sin());
        // SOR is slow: fewer repetitions at 128³.
        let sor_runs = if n >= 128 { 1 } else { runs.min(3) };
        let rows = [
            ("MGPCG (V-cycle)".to_string(), mg),
            ("PCG MIC(0)".to_string(), pcg),
            (
                "SOR ω=1.7 (GDN98)".to_string(),
                bench(n, PoissonSolver::Sor, 1.7, sor_runs, cap),
            ),
            (
                format!("SOR ω={omega_opt:.3} (≈optimal)"),
                bench(n, PoissonSolver::Sor, omega_opt, sor_runs, cap),
            ),
        ];
        let base = rows[0].1.solve_ms;
        for (name, r) in &rows {
            println!(
                "{:>4}³  {:<24} {:>7} {:>10.2e} {:>10.1} {:>10.1} {:>8.1}×{}",
                n,
                name,
                r.iterations,
                r.residual,
                r.solve_ms,
                r.step_ms,
                r.solve_ms / base,
                if r.extrapolated {
                    "  (capped, extrapolated)"
                } else {
                    ""
                }
            );
        }
    }
}
