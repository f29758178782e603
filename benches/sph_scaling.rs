//! Pure-SPH scaling: `scenes/bench_block.toml`'s block at rest, `n³` particles at its spacing
//! (0.02 m) in a box `n·0.02` wide and 5 % taller, for `n` = 22, 46, 100 (about 10 k, 100 k and
//! 1 M particles), each size in a process of its own. It reports particle-steps per second
//! (median of timed runs) and the resident memory the world added, per fluid particle (its walls
//! included). The cost is O(N) when the rate holds as `N` grows.
//!
//! `cargo bench --bench sph_scaling [-- N…]` (edge counts; default `22 46 100`).

mod shared;
use shared::{block, median, Args};

use std::process::Command;
use std::time::Instant;

use macsph_solver::world::World;

const WARMUP_STEPS: usize = 5;
const RUNS: usize = 3;
/// Particle-steps per timed run (the steps of a run are this over the particle count, at least 3).
const WORK_PER_RUN: usize = 5_000_000;

/// Resident memory of this process, bytes (Linux `/proc/self/status`; 0 where it is missing).
fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}

/// One size, in this process: prints one line.
fn one(n: usize) {
    let scene = block(n);
    let before = resident_bytes();
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..WARMUP_STEPS {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let added = resident_bytes().saturating_sub(before);
    let (fluid, walls) = (world.len(), world.boundary().len());
    let steps = (WORK_PER_RUN / fluid).max(3);
    let rates: Vec<f64> = (0..RUNS)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..steps {
                world.step().unwrap_or_else(|e| panic!("{e}"));
            }
            (fluid * steps) as f64 / t0.elapsed().as_secs_f64()
        })
        .collect();
    println!(
        "{n:>4}³ {fluid:>8} fluid {walls:>7} wall particles  {:>6.3} M particle-steps/s (median of \
         {RUNS} x {steps} steps; min {:.3}, max {:.3})  {:>6.0} bytes per fluid particle, walls \
         included ({:.0} MiB)",
        median(&rates) / 1e6,
        rates.iter().cloned().fold(f64::INFINITY, f64::min) / 1e6,
        rates.iter().cloned().fold(0.0, f64::max) / 1e6,
        added as f64 / fluid as f64,
        added as f64 / (1024.0 * 1024.0),
    );
}

fn main() {
    // `--one N`: the run of one size, in a process of its own (started below).
    let args = Args::from_env("sph_scaling -- [N…]", &[("--one", "an edge count")], &[]);
    if let Some(n) = args.text("--one") {
        one(n
            .parse()
            .unwrap_or_else(|_| args.fail(&format!("--one takes an edge count, got {n:?}"))));
        return;
    }
    let sizes: Vec<usize> = (0..args.positional().len())
        .map(|k| args.at(k, "an edge count", 0))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![22, 46, 100]
    } else {
        sizes
    };
    println!("threads: {}", rayon::current_num_threads());
    let exe = std::env::current_exe().expect("the bench's own path");
    for n in sizes {
        // A process per size, so that one size's freed memory does not hide the next one's.
        let status = Command::new(&exe)
            .args(["--one", &n.to_string()])
            .status()
            .expect("the bench runs itself");
        assert!(status.success(), "size {n}: {status}");
    }
}
