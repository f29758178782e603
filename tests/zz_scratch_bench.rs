use glam::{DVec3, Vec3};
use macsph::geometry::Aabb;
use macsph::mac::{MacGrid, MacParams, PoissonSolver};
use std::time::Instant;

#[test]
fn scratch_bench_one_thread() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| scratch_bench());
}
#[test]
fn scratch_bench() {
    for solver in [PoissonSolver::Mgpcg, PoissonSolver::Pcg, PoissonSolver::Sor] {
        let params = MacParams {
            cell_size: Some(0.025),
            poisson: solver,
            ..Default::default()
        };
        let mut g = MacGrid::with_dims(DVec3::ZERO, 0.025, [20, 8, 20], &params, 1e-6).unwrap();
        g.set_prescribed_row(7);
        let grav = DVec3::new(0.0, -9.81, 0.0);
        let t = Instant::now();
        let mut it = 0;
        let (mut tm, mut tp, mut tj) = (0.0, 0.0, 0.0);
        for s in 0..200 {
            let w = 0.01 * (s as f64 * 0.3).sin();
            g.fill_prescribed(|c| {
                (
                    DVec3::new(w * c.z, 0.0, w * c.x),
                    9.81 * (0.27 - c.y) + w * c.x,
                )
            });
            let st = g.step(8.5e-5, grav);
            it += st.poisson_iterations;
            tm += st.time_momentum;
            tp += st.time_poisson;
            tj += st.time_projection;
        }
        let el = t.elapsed().as_secs_f64() / 200.0 * 1e3;
        println!(
            "{solver:?}: {el:.3} ms/step, {} iters/step; mom {:.3} poi {:.3} proj {:.3}",
            it / 200,
            tm / 0.2,
            tp / 0.2,
            tj / 0.2
        );
        let t = Instant::now();
        let mut acc = DVec3::ZERO;
        let n = 100000;
        for i in 0..n {
            let x = DVec3::new(
                (i % 97) as f64 / 97.0 * 0.5,
                (i % 89) as f64 / 89.0 * 0.15,
                (i % 83) as f64 / 83.0 * 0.5,
            );
            acc += g.velocity_at(x);
        }
        println!(
            "velocity_at: {:.1} ns ({acc})",
            t.elapsed().as_secs_f64() / n as f64 * 1e9
        );
        let sm = macsph::coupling::sampler::Sampler::new(&g);
        let t = Instant::now();
        let mut acc2 = DVec3::ZERO;
        for i in 0..n {
            let x = DVec3::new(
                (i % 97) as f64 / 97.0 * 0.5,
                (i % 89) as f64 / 89.0 * 0.15,
                (i % 83) as f64 / 83.0 * 0.5,
            );
            acc2 += sm.velocity(x);
        }
        println!(
            "sampler: {:.1} ns ({acc2})",
            t.elapsed().as_secs_f64() / n as f64 * 1e9
        );
        for i in 0..1000 {
            let x = DVec3::new(
                (i % 97) as f64 / 90.0 * 0.6 - 0.05,
                (i % 89) as f64 / 80.0 * 0.3 - 0.05,
                (i % 83) as f64 / 80.0 * 0.6 - 0.05,
            );
            assert_eq!(sm.velocity(x), g.velocity_at(x));
        }
        let mut m: Vec<Vec3> = (0..32000)
            .map(|i| {
                Vec3::new(
                    (i % 97) as f32 / 97.0 * 0.5,
                    (i % 89) as f32 / 89.0 * 0.1,
                    (i % 83) as f32 / 83.0 * 0.5,
                )
            })
            .collect();
        let t = Instant::now();
        for _ in 0..20 {
            g.advect_markers(&mut m, 8.5e-5);
        }
        println!(
            "advect 32k: {:.3} ms",
            t.elapsed().as_secs_f64() / 20.0 * 1e3
        );
        let t = Instant::now();
        for _ in 0..200 {
            std::hint::black_box(g.stable_dt());
        }
        println!(
            "stable_dt: {:.3} ms",
            t.elapsed().as_secs_f64() / 200.0 * 1e3
        );
    }
}
