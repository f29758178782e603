//! The cost of each effect on `scenes/drop.toml` (71 724 particles): time per step of the scene
//! as declared and of variants with one effect removed, swapped or added, all built from the
//! same initial state and run interleaved (one step of each in turn), so that every variant
//! sees the same machine load (each round starts with the next variant). The ratio to the scene as declared is taken round by round (the
//! same step of each, run within a second of each other) and its median reported: on a shared
//! machine the load drifts more between rounds than within one. Medians, and the mean where a
//! stage runs only every few steps.
//!
//! `cargo bench --bench effect_cost [-- ROUNDS STEPS]` (defaults 40 rounds of 1 step each,
//! after 10 warm-up steps).

mod shared;
use shared::{median, Args};

use std::path::Path;
use std::time::Instant;

use macsph_solver::scene::{Scene, SurfaceTensionSpec, ViscositySpec};
use macsph_solver::stage::Stage;
use macsph_solver::world::World;

struct Variant {
    name: &'static str,
    world: World,
    step_ms: Vec<f64>,
    stage_ms: Vec<Vec<f64>>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn variant(base: &Scene, name: &'static str, edit: impl FnOnce(&mut Scene)) -> Variant {
    let mut scene = base.clone();
    edit(&mut scene);
    scene.revalidate().unwrap_or_else(|e| panic!("{name}: {e}"));
    let world = World::new(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
    let stage_ms = vec![Vec::new(); world.stages().len()];
    Variant {
        name,
        world,
        step_ms: Vec::new(),
        stage_ms,
    }
}

fn main() {
    let args = Args::from_env("effect_cost -- [ROUNDS] [STEPS]", &[], &[]);
    let rounds: usize = args.at(0, "a count of rounds", 40);
    let steps: usize = args.at(1, "a count of steps", 1);
    let warmup = 10;

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/drop.toml");
    let base = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut variants = vec![
        variant(&base, "as declared", |_| {}),
        variant(&base, "no effects at all", |s| {
            s.spec.effects = Default::default();
            s.spec.density.diffusion = 0.0;
            s.spec.density.shepard_every = 0;
        }),
        variant(&base, "- gravity", |s| s.spec.effects.gravity = None),
        variant(&base, "- artificial viscosity", |s| {
            s.spec.effects.viscosity = None
        }),
        variant(&base, "artificial -> xsph", |s| {
            s.spec.effects.viscosity = Some(ViscositySpec::Xsph { epsilon: 0.1 })
        }),
        variant(&base, "+ surface tension", |s| {
            s.spec.effects.surface_tension = Some(SurfaceTensionSpec { gamma: 0.1 })
        }),
        variant(&base, "- density diffusion", |s| {
            s.spec.density.diffusion = 0.0
        }),
        variant(&base, "- shepard", |s| s.spec.density.shepard_every = 0),
    ];
    let n = variants[0].world.len();
    println!(
        "drop: {n} particles, {} threads, {warmup} warm-up steps, then {rounds} rounds of {steps} steps of each variant in turn",
        rayon::current_num_threads()
    );
    for v in &mut variants {
        for _ in 0..warmup {
            v.world.step().unwrap_or_else(|e| panic!("{}: {e}", v.name));
        }
    }
    let count = variants.len();
    for round in 0..rounds {
        // Each round starts with another variant, so none is always first.
        for k in 0..count {
            let v = &mut variants[(round + k) % count];
            for _ in 0..steps {
                let t0 = Instant::now();
                v.world.step().unwrap_or_else(|e| panic!("{}: {e}", v.name));
                v.step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                for (k, ms) in v.world.stage_ms().iter().enumerate() {
                    v.stage_ms[k].push(*ms);
                }
            }
        }
    }

    let base_median = median(&variants[0].step_ms);
    let base_mean = mean(&variants[0].step_ms);
    // Per round: a variant's time over the declared scene's in the same round.
    let round_ms = |v: &Variant| -> Vec<f64> {
        v.step_ms
            .chunks(steps)
            .map(|c| c.iter().sum::<f64>())
            .collect()
    };
    let base_rounds = round_ms(&variants[0]);
    println!();
    println!(
        "{:<24} {:>9} {:>9} {:>11} {:>9} {:>11} {:>7}",
        "variant", "median ms", "mean ms", "paired ratio", "Δ ms", "sph_forces", "B/part"
    );
    for v in &variants {
        let forces = v
            .world
            .plan()
            .stages
            .iter()
            .position(|s| s.stage == Stage::SphForces)
            .map_or(f64::NAN, |k| median(&v.stage_ms[k]));
        let ratios: Vec<f64> = round_ms(v)
            .iter()
            .zip(&base_rounds)
            .map(|(t, b)| t / b)
            .collect();
        let ratio = median(&ratios);
        println!(
            "{:<24} {:>9.2} {:>9.2} {:>11.3} {:>+9.2} {:>11.2} {:>7}",
            v.name,
            median(&v.step_ms),
            mean(&v.step_ms),
            ratio,
            (ratio - 1.0) * base_median,
            forces,
            v.world.plan().bytes_per_particle()
        );
    }
    println!(
        "(paired ratio: median over rounds of the variant's time over `as declared`'s in the same round; \
         Δ = (ratio − 1) × the declared scene's median {base_median:.2} ms; its mean is {base_mean:.2} ms)"
    );
    println!();
    println!("stages that differ between variants (median ms; mean for shepard, which runs every 30 steps):");
    for v in &variants {
        let parts: Vec<String> = v
            .world
            .plan()
            .stages
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                matches!(
                    s.stage,
                    Stage::Shepard | Stage::Normals | Stage::Gravity | Stage::Xsph
                )
            })
            .map(|(k, s)| {
                let ms = if s.stage == Stage::Shepard {
                    mean(&v.stage_ms[k])
                } else {
                    median(&v.stage_ms[k])
                };
                format!("{} {ms:.2}", s.stage.name())
            })
            .collect();
        println!("  {:<24} {}", v.name, parts.join(", "));
    }
}
