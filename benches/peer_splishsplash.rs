//! macsph against its peer, SPlisHSPlasH 2.19's WCSPH, on the same block at rest: the fluid block
//! of `scenes/bench_block.toml` (40³ = 64 000 particles at its spacing, 0.02 m, so a particle
//! radius of 0.01 m in SPlisHSPlasH) in the same closed box, both on 2 threads, run alternately
//! so that both see the same load. The figure is particle-steps per second; only the median of
//! the per-round ratios means anything on a shared machine.
//!
//! The peer comes from the `pysplishsplash` wheel (`pip install pysplishsplash==2.19.0`; how it
//! is found and started: `benches/peer/mod.rs`). The bench runs it headless, `splash --no-gui
//! --stopAt T --output-dir D scene.json`, on a scene it writes from the macsph scene's values
//! (WCSPH, stiffness 50 000, exponent 7, fixed step 0.4 ms, Akinci boundary particles, standard
//! viscosity 0.01, no file exports). The peer's rate is its particle count over its own `Average
//! time: SimStep` line (the stepping only, set-up excluded); macsph's is timed the same way, a
//! fresh world each round, its construction excluded. The step sizes differ (macsph's CFL step
//! is 0.15 ms): the block is at rest, so the cost of a step does not depend on it.
//!
//! Each round's line ends with the machine's load average: the peer's OpenMP threads spin while
//! they wait, so on a busy machine it loses far more than macsph does (on this 2-core machine:
//! about 100 ms a step with the load at 2.5, 280–520 ms with it at 4–8, where macsph went from
//! about 100 to 120–220 ms). Compare rounds run with the machine otherwise idle; setting
//! `OMP_WAIT_POLICY=PASSIVE` (the peer inherits the environment) stops the spinning.
//!
//! When the peer is not installed, the bench says so and runs macsph alone.
//!
//! `cargo bench --bench peer_splishsplash [-- ROUNDS STEPS]` (default 4 rounds of 200 steps).

mod shared;
use shared::{median, Args};

use std::path::{Path, PathBuf};
use std::time::Instant;

use macsph_solver::scene::Scene;
use macsph_solver::world::World;

#[path = "peer/mod.rs"]
mod peer;
use peer::{Peer, UNIT_BOX};

const THREADS: usize = 2;
const ROUNDS: usize = 4;
const STEPS: usize = 200;
/// The peer's fixed time step, s (as measured in issue 21).
const PEER_DT: f64 = 0.0004;

/// The peer's scene for macsph's: same container, same block, radius half the spacing.
fn peer_scene(scene: &Scene, dir: &Path) -> PathBuf {
    let spec = &scene.spec;
    let (lo, hi) = (spec.container.min, spec.container.max);
    let block = spec.blocks[0]
        .box_
        .as_ref()
        .expect("bench_block's block is a box");
    let s = spec.particles.spacing;
    // SPlisHSPlasH fills a block with particles a diameter apart, `floor((end - start) / d)`
    // of them per axis; half a spacing more on the end keeps rounding from dropping a row.
    let end = block.max.map(|x| x + 0.5 * s);
    let size: Vec<f32> = (0..3).map(|k| hi[k] - lo[k]).collect();
    let centre: Vec<f32> = (0..3).map(|k| 0.5 * (hi[k] + lo[k])).collect();
    let obj = dir.join("box.obj");
    std::fs::write(&obj, UNIT_BOX).expect("writes the box");
    let json = format!(
        r#"{{
  "Configuration": {{
    "particleRadius": {r},
    "simulationMethod": 0,
    "gravitation": [0, -9.81, 0],
    "cflMethod": 0,
    "timeStepSize": {PEER_DT},
    "boundaryHandlingMethod": 0,
    "enablePartioExport": false,
    "enableVTKExport": false,
    "enableRigidBodyExport": false,
    "enableStateExport": false,
    "WCSPH": {{ "stiffness": 50000, "exponent": 7 }}
  }},
  "Materials": [ {{ "id": "Fluid", "density0": {rho}, "viscosityMethod": 1, "viscosity": 0.01 }} ],
  "RigidBodies": [ {{
    "geometryFile": "{obj}",
    "translation": {centre:?}, "scale": {size:?},
    "isDynamic": false, "isWall": true, "mapInvert": true, "mapThickness": 0.0
  }} ],
  "FluidBlocks": [ {{ "denseMode": 0, "start": {start:?}, "end": {end:?} }} ]
}}
"#,
        r = 0.5 * s,
        rho = spec.fluid.rest_density,
        obj = obj.display(),
        start = block.min,
    );
    let path = dir.join("block.json");
    std::fs::write(&path, json).expect("writes the peer's scene");
    path
}

/// One run of the peer: (particles, ms a step) from its log.
fn run_peer(peer: &Peer, scene: &Path, dir: &Path, steps: usize) -> Result<(usize, f64), String> {
    let out = peer
        .command(
            scene,
            &dir.join("out"),
            THREADS,
            Some(PEER_DT * steps as f64),
        )
        .output()
        .map_err(|e| format!("cannot start the peer: {e}"))?;
    let log = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "the peer failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let number = |key: &str| {
        log.lines()
            .find_map(|l| l.trim().strip_prefix(key))
            .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
    };
    let n = number("Number of fluid particles:").ok_or("no particle count in the peer's log")?;
    let ms = number("Average time: SimStep:").ok_or("no `Average time: SimStep` in its log")?;
    Ok((n as usize, ms))
}

/// The machine's one-minute load average (`/proc/loadavg`; NaN where it is missing): the peer's
/// OpenMP threads spin while they wait, so a busy machine slows it more than macsph.
fn load() -> f64 {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or(f64::NAN)
}

/// One run of macsph from a fresh world: (particles, wall particles, ms a step).
fn run_macsph(scene: &Scene, steps: usize) -> (usize, usize, f64) {
    let mut world = World::new(scene.clone()).unwrap_or_else(|e| panic!("{e}"));
    let t0 = Instant::now();
    for _ in 0..steps {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let ms = t0.elapsed().as_secs_f64() * 1e3 / steps as f64;
    (world.len(), world.boundary().len(), ms)
}

fn main() {
    let args = Args::from_env("peer_splishsplash -- [ROUNDS] [STEPS]", &[], &[]);
    let rounds = args.at(0, "a count of rounds", ROUNDS);
    let steps = args.at(1, "a count of steps", STEPS);
    rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build_global()
        .expect("the thread pool");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/bench_block.toml");
    let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let peer = peer::find();
    // A folder of this run's own; only it is removed at the end.
    let dir = std::env::temp_dir().join(format!("macsph_peer_splishsplash_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    let peer_json = peer.as_ref().map(|_| peer_scene(&scene, &dir));
    match &peer {
        Some(p) => println!("peer: {}", p.describe()),
        None => println!("{}: macsph alone", peer::MISSING),
    }
    println!("threads: {THREADS}; {rounds} rounds of {steps} steps, alternating");
    let (mut ours, mut theirs, mut ratios) = (vec![], vec![], vec![]);
    for round in 1..=rounds {
        let (n, walls, ms) = run_macsph(&scene, steps);
        let rate = n as f64 / (ms * 1e-3);
        ours.push(rate);
        print!(
            "round {round}: macsph {n} fluid + {walls} wall particles {ms:7.2} ms a step \
             {:6.3} M particle-steps/s",
            rate / 1e6
        );
        if let (Some(p), Some(json)) = (&peer, &peer_json) {
            match run_peer(p, json, &dir, steps) {
                Ok((pn, pms)) => {
                    let prate = pn as f64 / (pms * 1e-3);
                    theirs.push(prate);
                    ratios.push(rate / prate);
                    assert_eq!(pn, n, "the peer's block holds another particle count");
                    print!(
                        "  | SPlisHSPlasH {pn} fluid {pms:7.2} ms a step {:6.3} M  | ratio {:.3}",
                        prate / 1e6,
                        rate / prate
                    );
                }
                Err(e) => print!("  | SPlisHSPlasH: {e}"),
            }
        }
        println!("  (load {:.1})", load());
    }
    println!(
        "macsph median {:.3} M particle-steps/s",
        median(&ours) / 1e6
    );
    if !ratios.is_empty() {
        let (lo, hi) = (
            ratios.iter().cloned().fold(f64::INFINITY, f64::min),
            ratios.iter().cloned().fold(0.0, f64::max),
        );
        println!(
            "SPlisHSPlasH median {:.3} M particle-steps/s; ratio macsph / SPlisHSPlasH: median \
             {:.3} of {} rounds (min {lo:.3}, max {hi:.3})",
            median(&theirs) / 1e6,
            median(&ratios),
            ratios.len()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
