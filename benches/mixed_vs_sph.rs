//! `mixed` against `sph` on the same scene, same particles, same resolution, measured side by
//! side in one run: the two worlds advance in turns of a few steps, whichever is behind in
//! simulated time going next, so both see the same machine load. Reports wall time per simulated
//! second and per step, per-stage times, and how close the surface gauges stay.
//!
//! `cargo bench --bench mixed_vs_sph -- [scene.toml] [seconds]` (default `drop.toml`, 0.5 s);
//! with `MIXED_VS_SPH_SERIES=1` it also prints the gauge series, one row per sample; with
//! `--fixed-band` the mixed run keeps its limit at `l` where the scene's band would follow the
//! surface (`[mixed.follow]`).

use std::path::Path;
use std::time::Instant;

use macsph::metrics::gauge::Gauge;
use macsph::scene::{GaugeSpec, Mode, Scene};
use macsph::world::World;

/// Steps per turn.
const TURN: usize = 10;
/// Gauge sampling interval, simulated seconds.
const SAMPLE: f64 = 0.02;
/// The surface height field: an `N × N` lattice of gauges over the container, sampled every
/// `FIELD_EVERY` gauge samples.
const FIELD_N: usize = 8;
const FIELD_EVERY: usize = 5;

struct Side {
    world: World,
    wall: f64,
    steps: u64,
    stage_ms: Vec<f64>,
    /// The grid's own stage times (momentum, Poisson, projection), seconds, and Poisson
    /// iterations, summed over steps.
    grid: [f64; 4],
    /// Gauge heights at each sample time.
    gauges: Vec<Vec<f32>>,
    /// The height-field lattice and its heights at every `FIELD_EVERY`-th sample.
    field: Vec<Gauge>,
    fields: Vec<Vec<f32>>,
    next_sample: f64,
    /// SPH-treated particles (SPH + MIXA) summed over steps, and the most in one step.
    treated: f64,
    treated_max: usize,
    /// The most columns the band had dropped below `l` in one step.
    dropped_max: usize,
}

impl Side {
    fn new(path: &Path, mode: Mode, fixed_band: bool) -> Side {
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        scene.spec.mode = mode;
        if fixed_band {
            if let Some(m) = scene.spec.mixed.as_mut() {
                m.follow = None;
            }
        }
        scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
        let world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
        let n = world.stages().len();
        let g = world.gauge_heights();
        // Lattice points at the centres of an N × N split of the floor, clear of the walls.
        let c = world.walls.container;
        let field: Vec<Gauge> = (0..FIELD_N * FIELD_N)
            .map(|k| {
                let (a, b) = ((k % FIELD_N) as f32 + 0.5, (k / FIELD_N) as f32 + 0.5);
                let spec = GaugeSpec {
                    name: format!("f{k}"),
                    x: c.min.x + (c.max.x - c.min.x) * a / FIELD_N as f32,
                    z: c.min.z + (c.max.z - c.min.z) * b / FIELD_N as f32,
                };
                Gauge::new(&spec, &world.boundary, &world.kernel)
            })
            .collect();
        let fields = vec![field.iter().map(|f| f.height(&world)).collect()];
        Side {
            world,
            wall: 0.0,
            steps: 0,
            stage_ms: vec![0.0; n],
            grid: [0.0; 4],
            gauges: vec![g],
            field,
            fields,
            next_sample: SAMPLE,
            treated: 0.0,
            treated_max: 0,
            dropped_max: 0,
        }
    }

    fn turn(&mut self, until: f64) {
        for _ in 0..TURN {
            if self.world.time >= until {
                return;
            }
            let t0 = Instant::now();
            self.world.step().unwrap_or_else(|e| panic!("{e}"));
            self.wall += t0.elapsed().as_secs_f64();
            self.steps += 1;
            let counts = self.world.class_counts();
            self.treated += (counts[0] + counts[1]) as f64;
            self.treated_max = self.treated_max.max(counts[0] + counts[1]);
            if let Some(c) = self.world.coupling() {
                self.dropped_max = self.dropped_max.max(c.band.dropped_columns());
            }
            for (acc, ms) in self.stage_ms.iter_mut().zip(self.world.stage_ms()) {
                *acc += ms;
            }
            if let Some(st) = self.world.mac_stats() {
                self.grid[0] += st.time_momentum;
                self.grid[1] += st.time_poisson;
                self.grid[2] += st.time_projection;
                self.grid[3] += st.poisson_iterations as f64;
            }
            if self.world.time >= self.next_sample - 1e-12 {
                self.gauges.push(self.world.gauge_heights());
                if self.gauges.len() % FIELD_EVERY == 1 {
                    let w = &self.world;
                    self.fields
                        .push(self.field.iter().map(|f| f.height(w)).collect());
                }
                self.next_sample += SAMPLE;
            }
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let scene = args.first().cloned().unwrap_or_else(|| "drop.toml".into());
    let until: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(&scene);
    // `--fixed-band`: the mixed run keeps its limit at `l` even if the scene asks the band to
    // follow the surface.
    let fixed_band = std::env::args().any(|a| a == "--fixed-band");
    let mut sph = Side::new(&path, Mode::Sph, fixed_band);
    let mut mixed = Side::new(&path, Mode::Mixed, fixed_band);
    let follows = mixed
        .world
        .coupling()
        .is_some_and(|c| c.layout.follow.is_some());
    let counts = mixed.world.class_counts();
    println!(
        "{scene}: {} particles; mixed classes at start: {} SPH, {} MIXA, {} MIXB, {} MAC ({} SPH-treated); until t = {until} s",
        sph.world.len(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        counts[0] + counts[1]
    );
    while sph.world.time < until || mixed.world.time < until {
        if sph.world.time <= mixed.world.time && sph.world.time < until {
            sph.turn(until);
        } else {
            mixed.turn(until);
        }
    }
    println!(
        "{:<6} {:>8} {:>10} {:>12} {:>14}",
        "mode", "steps", "wall s", "ms/step", "wall s/sim s"
    );
    for (name, s) in [("sph", &sph), ("mixed", &mixed)] {
        println!(
            "{name:<6} {:>8} {:>10.2} {:>12.2} {:>14.2}",
            s.steps,
            s.wall,
            s.wall * 1e3 / s.steps as f64,
            s.wall / s.world.time
        );
    }
    println!(
        "mixed: band {}; SPH-treated particles per step {:.0} on average, {} at most{}",
        if follows {
            "follows the surface"
        } else {
            "fixed at l"
        },
        mixed.treated / mixed.steps.max(1) as f64,
        mixed.treated_max,
        if follows {
            format!("; at most {} columns dropped", mixed.dropped_max)
        } else {
            String::new()
        }
    );
    println!(
        "speed-up per simulated second: {:.3}×; per step: {:.3}×",
        (sph.wall / sph.world.time) / (mixed.wall / mixed.world.time),
        (sph.wall / sph.steps as f64) / (mixed.wall / mixed.steps as f64)
    );
    for (name, s) in [("sph", &sph), ("mixed", &mixed)] {
        println!("{name} stages (mean ms/step):");
        for (info, ms) in s.world.stages().iter().zip(&s.stage_ms) {
            println!("    {:<22} {:>8.3}", info.stage.name(), ms / s.steps as f64);
        }
        if s.grid[3] > 0.0 {
            let per = |x: f64| x * 1e3 / s.steps as f64;
            println!(
                "    (grid: momentum {:.3}, poisson {:.3}, projection {:.3} ms/step; {:.1} Poisson iterations/step)",
                per(s.grid[0]),
                per(s.grid[1]),
                per(s.grid[2]),
                s.grid[3] / s.steps as f64
            );
        }
    }
    let n = sph.gauges.len().min(mixed.gauges.len());
    if std::env::var("MIXED_VS_SPH_SERIES").is_ok() {
        let names: Vec<&str> = sph.world.gauges.iter().map(|g| g.name.as_str()).collect();
        println!(
            "t, {}",
            names
                .iter()
                .map(|n| format!("{n}_sph, {n}_mixed"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        for i in 0..n {
            let cols: Vec<String> = (0..names.len())
                .map(|k| format!("{:.4}, {:.4}", sph.gauges[i][k], mixed.gauges[i][k]))
                .collect();
            println!("{:.2}, {}", i as f64 * SAMPLE, cols.join(", "));
        }
    }
    for (k, g) in sph.world.gauges.iter().enumerate() {
        let (mut worst, mut worst_rel, mut at) = (0.0f32, 0.0f32, 0.0);
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for i in 0..n {
            let (a, b) = (sph.gauges[i][k], mixed.gauges[i][k]);
            lo = lo.min(a);
            hi = hi.max(a);
            let d = (a - b).abs();
            if d > worst {
                worst = d;
                at = i as f64 * SAMPLE;
            }
            worst_rel = worst_rel.max(d / a.max(1e-6));
        }
        println!(
            "gauge {:<8} sph range [{lo:.4}, {hi:.4}] m; largest |mixed − sph| {:.2} mm at t = {at:.2} s = {:.2} % of the height, {:.1} % of the sph range",
            g.name,
            worst * 1e3,
            worst_rel * 100.0,
            100.0 * worst / (hi - lo).max(1e-6)
        );
    }
    // The surface height field: RMS and largest |mixed − sph| over the lattice and the samples.
    let m = sph.fields.len().min(mixed.fields.len());
    let (mut sq, mut worst, mut count, mut depth) = (0.0f64, 0.0f32, 0usize, 0.0f64);
    for (a, b) in sph.fields[..m].iter().zip(&mixed.fields[..m]) {
        for (&ya, &yb) in a.iter().zip(b) {
            let d = (ya - yb).abs();
            sq += (d as f64).powi(2);
            worst = worst.max(d);
            depth += ya as f64;
            count += 1;
        }
    }
    let (rms, mean) = (
        (sq / count.max(1) as f64).sqrt(),
        depth / count.max(1) as f64,
    );
    println!(
        "surface height field ({FIELD_N}×{FIELD_N} points, {m} samples): RMS |mixed − sph| {:.2} mm = {:.2} % of the mean height {:.4} m, largest {:.2} mm",
        rms * 1e3,
        100.0 * rms / mean,
        mean,
        worst * 1e3
    );
}
