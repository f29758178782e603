//! Pure-SPH throughput: particle-steps per second on `scenes/drop.toml` and
//! `scenes/bench_block.toml` (64 000 particles at rest in a closed box), median of several
//! timed runs, with the density error each run holds. `cargo bench --bench sph_throughput`.

mod shared;
use shared::median;

use std::path::Path;
use std::time::Instant;

use macsph_solver::scene::Scene;
use macsph_solver::world::World;

const WARMUP_STEPS: usize = 30;
const RUNS: usize = 5;
const STEPS_PER_RUN: usize = 40;

fn bench(scene: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..WARMUP_STEPS {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let n = world.len() as f64;
    let mut rates = Vec::new();
    let mut step_ms = Vec::new();
    let mut stage_ms = vec![Vec::new(); world.stages().len()];
    let mut max_err: f64 = 0.0;
    for _ in 0..RUNS {
        let t0 = Instant::now();
        for _ in 0..STEPS_PER_RUN {
            world.step().unwrap_or_else(|e| panic!("{e}"));
            for (k, ms) in world.stage_ms().iter().enumerate() {
                stage_ms[k].push(*ms);
            }
        }
        let secs = t0.elapsed().as_secs_f64();
        rates.push(n * STEPS_PER_RUN as f64 / secs);
        step_ms.push(secs * 1e3 / STEPS_PER_RUN as f64);
        max_err = max_err.max(world.density_error().0);
    }
    println!(
        "{:<18} {:>7} particles  {:>6.3} M particle-steps/s (median of {RUNS} x {STEPS_PER_RUN} steps; min {:.3}, max {:.3})  {:.2} ms/step  dt {:.2e} s  max density error {:.3} %",
        world.scene().name,
        world.len(),
        median(&rates) / 1e6,
        rates.iter().cloned().fold(f64::INFINITY, f64::min) / 1e6,
        rates.iter().cloned().fold(0.0, f64::max) / 1e6,
        median(&step_ms),
        world.dt(),
        max_err * 100.0
    );
    for (k, s) in world.plan().stages.iter().enumerate() {
        println!(
            "    stage {:<11} {:>8.3} ms (median)",
            s.stage.name(),
            median(&stage_ms[k])
        );
    }
}

fn main() {
    println!("threads: {}", rayon::current_num_threads());
    bench("bench_block.toml");
    bench("drop.toml");
}
