//! What a checkpoint costs: writing one of `scenes/bench_block.toml`'s block at 100³ (1 M
//! particles) and reading it back, and a checkpoint every 0.1 s of simulated time as a share of
//! the drop scene's wall time.
//!
//! - Write: the file assembled ([`World::checkpoint`]) and written whole (fsync'd, renamed);
//!   its size per fluid particle.
//! - Read: the file read and checked (length, CRC-32, sections), then the world built from the
//!   checkpoint's scene with the state put back ([`Checkpoint::resume`]), timed apart.
//! - Drop: `scenes/drop.toml` (pure SPH) and `scenes/drop_thin.toml` (mixed) stepped 60 steps (median step time and `dt`) and checkpointed 5
//!   times (median): the share is the checkpoint's time over the wall time of the 0.1 s of
//!   steps between two checkpoints.
//!
//! `cargo bench --bench checkpoint [-- N]` (the block's edge, default 100).

mod shared;
use shared::{block, median, Args};

use std::path::Path;
use std::time::Instant;

use macsph_solver::checkpoint::{Checkpoint, RunPoint};
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

const ROUNDS: usize = 5;

/// Median seconds of `ROUNDS` calls of `f`.
fn timed(mut f: impl FnMut()) -> f64 {
    let t: Vec<f64> = (0..ROUNDS)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        })
        .collect();
    median(&t)
}

fn main() {
    let args = Args::from_env("checkpoint -- [N]", &[], &[]);
    let n: usize = args.at(0, "the block's edge in particles", 100);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("checkpoint_bench");
    std::fs::create_dir_all(&dir).expect("a folder for the files");
    let file = dir.join("block.ckpt");

    let mut world = World::new(block(n)).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..2 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let fluid = world.len();
    let mut bytes = 0;
    let write = timed(|| {
        bytes = world.write_checkpoint(&file, RunPoint::default()).unwrap() as usize;
    });
    let encode = timed(|| {
        std::hint::black_box(world.checkpoint(RunPoint::default()));
    });
    let data = std::fs::read(&file).unwrap();
    let read = timed(|| {
        let bytes = std::fs::read(&file).unwrap();
        std::hint::black_box(Checkpoint::from_bytes(&bytes).unwrap());
    });
    let resume = timed(|| {
        let c = Checkpoint::from_bytes(&data).unwrap();
        std::hint::black_box(c.resume().unwrap());
    });
    let build = timed(|| {
        std::hint::black_box(World::new(block(n)).unwrap());
    });
    println!(
        "block {n}³: {fluid} fluid particles, {} wall; checkpoint {:.1} MB, {:.1} bytes a fluid \
         particle (the particle columns take at most {} bytes)",
        world.boundary().len(),
        bytes as f64 / 1e6,
        bytes as f64 / fluid as f64,
        macsph_solver::checkpoint::PARTICLE_BYTES
    );
    println!(
        "  write {write:.3} s (assembling {encode:.3} s); read and check {read:.3} s; resume \
         (read, check, build the world, put the state back) {resume:.3} s, of which building the \
         world from its scene alone takes {build:.3} s (medians of {ROUNDS})"
    );
    drop(world);
    let _ = std::fs::remove_file(&file);

    for name in ["drop.toml", "drop_thin.toml"] {
        let drop_scene = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        let mut world =
            World::new(Scene::load(&drop_scene).unwrap_or_else(|e| panic!("{e}"))).unwrap();
        for _ in 0..10 {
            world.step().unwrap();
        }
        let mut steps = Vec::new();
        let mut dts = Vec::new();
        for _ in 0..60 {
            let t0 = Instant::now();
            world.step().unwrap();
            steps.push(t0.elapsed().as_secs_f64());
            dts.push(world.dt() as f64);
        }
        let file = dir.join("drop.ckpt");
        let write = timed(|| {
            world.write_checkpoint(&file, RunPoint::default()).unwrap();
        });
        let (step, dt) = (median(&steps), median(&dts));
        let between = 0.1 / dt * step;
        println!(
        "{name} ({} particles, mode {}): a step {:.1} ms at dt {:.2e} s, so 0.1 s of it {:.1} s; a \
         checkpoint {:.3} s ({:.1} MB): {:.2} % of the run's wall time",
        world.len(),
        world.mode().name(),
        1e3 * step,
        dt,
        between,
        write,
        std::fs::metadata(&file).map_or(0.0, |m| m.len() as f64 / 1e6),
        100.0 * write / between
    );
        let _ = std::fs::remove_file(&file);
    }
}
