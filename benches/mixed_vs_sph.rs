//! `mixed` against `sph` on the same scene, same particles, same resolution, measured side by
//! side in one run: the two worlds advance in turns of a few steps, whichever is behind in
//! simulated time going next, so both see the same machine load. Reports wall time per simulated
//! second and per step, per-stage times, and how close the surface gauges stay.
//!
//! `cargo bench --bench mixed_vs_sph -- [scene.toml] [seconds]` (default `drop.toml`, 0.5 s);
//! with `MIXED_VS_SPH_SERIES=1` it also prints the gauge series, one row per sample. Where the
//! scene's band follows the surface (`[mixed.follow]`), a third run, `fixed`, holds the band at
//! `l` (the paper's model), so both mixed runs are measured against sph under the same load;
//! `--follow-only` leaves it out. A thin band's scene (`[mixed] thickness`, `drop_thin.toml`,
//! `cubes_thin.toml`) runs as `thin`, with no fixed counterpart. Each mixed run reports its mean
//! SPH-treated share and the ceiling `N / N_treated` that share puts on its speed-up.
//!
//! With `--spread`, one more run, `sph_dt`, is pure SPH again with the Courant factor 10 %
//! smaller: its distance from `sph` is how far the reference itself moves under a change of
//! time step that no one would call a different model, the floor under the mixed runs' figures.
//!
//! `--sound C` runs every side with the speed of sound `C` m/s instead of the scene's, and the
//! artificial viscosity's `α` scaled by the old speed over the new, so that its effective
//! viscosity `α·h·c0/10` stays the same: a stiffer pure-SPH reference is closer to the
//! incompressible liquid the grid models.
//!
//! With `--nudge`, one more run, `sph_nudge`, is pure SPH again with the Courant factor larger
//! by one part in two million, a change at the level of rounding: where the gauges are chaotic
//! (a jet's tip, a splash in a corner), its distance from `sph` is what no model can beat.
//!
//! `--cfl-scale S` runs every side with the scene's Courant factor times `S`. With `S` within a
//! few parts in ten million of 1 it draws another realization of a chaotic flow from the same
//! model, for both sides at once: a jet's tip or a splash compared sample by sample is one draw.
//!
//! `--thickness T1,T2,…` adds one thin-band run per thickness, `thin_T` (`[mixed] thickness = T`
//! m in place of the scene's `[mixed]` table), all beside the same pure-SPH run: what a thinner
//! band buys in speed and costs in accuracy, under one machine load.
//!
//! `--cells C1,C2,…` adds one run of the scene's band per MAC cell edge, `cells_C` (`[mac]
//! cell_size = C` m): how the grid's and the coupling's shares of the step grow with the number
//! of MAC cells. Every mixed run reports its mesh, its mean fluid cells, the grid's time and the
//! coupling stages' time a step.
//!
//! With `--apart`, one more run, `apart`, is the first mixed run with its grid step and its
//! neighbour pass one after the other instead of side by side (the same results, bit for bit):
//! what running them together gains, and each of the two stages timed alone.

use std::path::Path;
use std::time::Instant;

use macsph_solver::gauge::Gauge;
use macsph_solver::mac::{CellKind, MacGrid};
use macsph_solver::scene::{GaugeSpec, MixedParams, Mode, Scene, ViscositySpec};
use macsph_solver::stage::Stage;
use macsph_solver::world::World;

mod shared;
use shared::Args;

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
    /// The grid's fluid cells summed over steps.
    fluid_cells: f64,
}

/// How one side's scene differs from the scene file.
#[derive(Clone, Copy)]
struct Variant {
    mode: Mode,
    /// Hold the band at `l` (drop `[mixed.follow]`).
    fixed_band: bool,
    /// Factor on the Courant number.
    cfl_scale: f32,
    /// Speed of sound, m/s, instead of the scene's (`--sound`).
    sound: Option<f32>,
    /// The grid step beside the far share of the neighbour pass (off: `--apart`).
    beside: bool,
    /// A thin band this many metres thick instead of the scene's `[mixed]` table
    /// (`--thickness`).
    thickness: Option<f32>,
    /// The MAC cell edge, metres, instead of the scene's (`--cells`).
    cell: Option<f64>,
}

impl Side {
    fn new(path: &Path, var: Variant) -> Side {
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        scene.spec.mode = var.mode;
        scene.spec.time.cfl *= var.cfl_scale;
        if let Some(c) = var.sound {
            let old = scene.spec.fluid.c0();
            scene.spec.fluid.speed_of_sound = Some(c);
            scene.spec.fluid.p0 = None;
            if let Some(ViscositySpec::Artificial { alpha }) = scene.spec.effects.viscosity.as_mut()
            {
                *alpha *= old / c;
            }
        }
        if let Some(t) = var.thickness {
            scene.spec.mixed = Some(MixedParams {
                thickness: Some(t),
                ..Default::default()
            });
        }
        if let Some(c) = var.cell {
            scene.spec.mac.cell_size = Some(c);
        }
        if var.fixed_band {
            if let Some(m) = scene.spec.mixed.as_mut() {
                m.follow = None;
            }
        }
        scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
        let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
        world.set_grid_beside_forces(var.beside);
        let n = world.stages().len();
        let g = world.gauge_heights();
        // Lattice points at the centres of an N × N split of the floor, clear of the walls.
        let c = world.walls().container;
        let field: Vec<Gauge> = (0..FIELD_N * FIELD_N)
            .map(|k| {
                let (a, b) = ((k % FIELD_N) as f32 + 0.5, (k / FIELD_N) as f32 + 0.5);
                let spec = GaugeSpec::at(
                    format!("f{k}"),
                    c.min.x + (c.max.x - c.min.x) * a / FIELD_N as f32,
                    c.min.z + (c.max.z - c.min.z) * b / FIELD_N as f32,
                );
                Gauge::new(&spec, world.boundary(), &world.gauge_frame())
            })
            .collect();
        let fields = vec![field.iter().map(|f| world.gauge_height(f)).collect()];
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
            fluid_cells: 0.0,
        }
    }

    fn turn(&mut self, until: f64) {
        for _ in 0..TURN {
            if self.world.time() >= until {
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
            if let Some(g) = self.world.mac_grid() {
                self.fluid_cells += fluid_cells(g) as f64;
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
            if self.world.time() >= self.next_sample - 1e-12 {
                self.gauges.push(self.world.gauge_heights());
                if self.gauges.len() % FIELD_EVERY == 1 {
                    let w = &self.world;
                    self.fields
                        .push(self.field.iter().map(|f| w.gauge_height(f)).collect());
                }
                self.next_sample += SAMPLE;
            }
        }
    }
}

fn main() {
    let args = Args::from_env(
        "mixed_vs_sph -- [SCENE] [SECONDS] [--sound C] [--cfl-scale S] [--thickness T1,T2,…] \
         [--cells C1,C2,…] [--follow-only] [--apart] [--spread] [--nudge]",
        &[
            ("--sound", "a speed of sound in m/s"),
            ("--cfl-scale", "a factor on the Courant number"),
            ("--thickness", "thin-band thicknesses in m, comma-separated"),
            ("--cells", "MAC cell edges in m, comma-separated"),
        ],
        &["--follow-only", "--apart", "--spread", "--nudge"],
    );
    let sound = args.positive("--sound").map(|c| c as f32);
    let cfl_scale = args.positive("--cfl-scale").map_or(1.0, |c| c as f32);
    let thicknesses = args.list("--thickness");
    let cells = args.list("--cells");
    let scene = args.at(0, "a scene under scenes/", "drop.toml".to_string());
    let until: f64 = args.at(1, "a simulated time in s", 0.5);
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(&scene);
    // Where the scene's band follows the surface, the mixed run with the band held at `l` runs
    // beside it (unless `--follow-only`), so both are measured against sph under the same load.
    let follow_only = args.switch("--follow-only");
    let sph = Variant {
        mode: Mode::Sph,
        fixed_band: false,
        cfl_scale,
        sound,
        beside: true,
        thickness: None,
        cell: None,
    };
    let mixed = Variant {
        mode: Mode::Mixed,
        ..sph
    };
    let mut sides: Vec<(String, Side)> = vec![
        ("sph".into(), Side::new(&path, sph)),
        ("mixed".into(), Side::new(&path, mixed)),
    ];
    let follows = sides[1]
        .1
        .world
        .coupling()
        .is_some_and(|c| c.layout().follow.is_some());
    // A thin band (`[mixed] thickness`) has no fixed counterpart in the scene.
    let thin = sides[1]
        .1
        .world
        .coupling()
        .is_some_and(|c| c.layout().thickness.is_some());
    if follows {
        sides[1].0 = if thin { "thin" } else { "follow" }.into();
        if !follow_only && !thin {
            sides.push((
                "fixed".into(),
                Side::new(
                    &path,
                    Variant {
                        fixed_band: true,
                        ..mixed
                    },
                ),
            ));
        }
    }
    if args.switch("--apart") {
        sides.push((
            "apart".into(),
            Side::new(
                &path,
                Variant {
                    beside: false,
                    ..mixed
                },
            ),
        ));
    }
    if args.switch("--spread") {
        sides.push((
            "sph_dt".into(),
            Side::new(
                &path,
                Variant {
                    cfl_scale: 0.9 * cfl_scale,
                    ..sph
                },
            ),
        ));
    }
    // One part in two million: a change at the level of rounding, no change of model at all.
    if args.switch("--nudge") {
        sides.push((
            "sph_nudge".into(),
            Side::new(
                &path,
                Variant {
                    cfl_scale: (1.0 + 5e-7) * cfl_scale,
                    ..sph
                },
            ),
        ));
    }
    for &t in &thicknesses {
        let var = Variant {
            thickness: Some(t as f32),
            ..mixed
        };
        sides.push((format!("thin_{t}"), Side::new(&path, var)));
    }
    for &c in &cells {
        let var = Variant {
            cell: Some(c),
            ..mixed
        };
        sides.push((format!("cells_{c}"), Side::new(&path, var)));
    }
    let counts = sides[1].1.world.class_counts();
    println!(
        "{scene}: {} particles; mixed classes at start: {} SPH, {} MIXA, {} MIXB, {} MAC ({} SPH-treated); until t = {until} s; Courant factor {}",
        sides[0].1.world.len(),
        counts[0],
        counts[1],
        counts[2],
        counts[3],
        counts[0] + counts[1],
        sides[0].1.world.params().cfl
    );
    loop {
        let next = sides
            .iter_mut()
            .filter(|(_, s)| s.world.time() < until)
            .min_by(|a, b| a.1.world.time().total_cmp(&b.1.world.time()));
        match next {
            Some((_, s)) => s.turn(until),
            None => break,
        }
    }
    println!(
        "{:<10} {:>8} {:>10} {:>12} {:>14} {:>12} {:>10}",
        "mode", "steps", "wall s", "ms/step", "wall s/sim s", "treated avg", "max"
    );
    for (name, s) in &sides {
        println!(
            "{name:<10} {:>8} {:>10.2} {:>12.2} {:>14.2} {:>12.0} {:>10}",
            s.steps,
            s.wall,
            s.wall * 1e3 / s.steps as f64,
            s.wall / s.world.time(),
            s.treated / s.steps.max(1) as f64,
            s.treated_max
        );
    }
    let sph = &sides[0].1;
    for (name, s) in &sides[1..] {
        println!(
            "{name}: speed-up per simulated second: {:.3}×; per step: {:.3}×; SPH-treated {:.1} % \
             of the particles on average (ceiling N / N_treated = {:.2}×){}",
            (sph.wall / sph.world.time()) / (s.wall / s.world.time()),
            (sph.wall / sph.steps as f64) / (s.wall / s.steps as f64),
            100.0 * s.treated / s.steps.max(1) as f64 / s.world.len() as f64,
            s.world.len() as f64 * s.steps.max(1) as f64 / s.treated.max(1.0),
            if *name == "follow" {
                format!("; at most {} columns dropped", s.dropped_max)
            } else {
                String::new()
            }
        );
    }
    for (name, s) in &sides {
        println!("{name} stages (mean ms/step):");
        for (info, ms) in s.world.plan().stages.iter().zip(&s.stage_ms) {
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
    // The grid and the coupling against the step, per mixed run. The grid runs on its own
    // thread beside the pass, so its share is of the machine's work, not of the wall time.
    for (name, s) in &sides[1..] {
        let Some(g) = s.world.mac_grid() else {
            continue;
        };
        let steps = s.steps.max(1) as f64;
        let step_ms = s.wall * 1e3 / steps;
        let grid_ms = (s.grid[0] + s.grid[1] + s.grid[2]) * 1e3 / steps;
        let coupling_ms: f64 = s
            .world
            .plan()
            .stages
            .iter()
            .zip(&s.stage_ms)
            .filter(|(info, _)| is_coupling(info.stage))
            .map(|(_, ms)| ms / steps)
            .sum();
        let [nx, ny, nz] = g.dims();
        println!(
            "{name}: grid {nx}×{ny}×{nz} = {} cells of {:.4} m, {:.0} fluid on average; grid {grid_ms:.2} ms a step ({:.1} % of the step, {:.1} Poisson iterations), coupling stages {coupling_ms:.2} ms ({:.1} %)",
            nx * ny * nz,
            g.cell_size(),
            s.fluid_cells / steps,
            100.0 * grid_ms / step_ms,
            s.grid[3] / steps,
            100.0 * coupling_ms / step_ms,
        );
    }
    let n = sides.iter().map(|(_, s)| s.gauges.len()).min().unwrap_or(0);
    let names: Vec<&str> = sph.world.gauges().iter().map(|g| g.name.as_str()).collect();
    if std::env::var("MIXED_VS_SPH_SERIES").is_ok() {
        let mut head = Vec::new();
        for g in &names {
            for (name, _) in &sides {
                head.push(format!("{g}_{name}"));
            }
        }
        println!("t, {}", head.join(", "));
        for i in 0..n {
            let mut cols = Vec::new();
            for k in 0..names.len() {
                for (_, s) in &sides {
                    cols.push(format!("{:.4}", s.gauges[i][k]));
                }
            }
            println!("{:.2}, {}", i as f64 * SAMPLE, cols.join(", "));
        }
    }
    for (name, s) in &sides[1..] {
        for (k, g) in names.iter().enumerate() {
            let (mut worst, mut worst_rel, mut at) = (0.0f32, 0.0f32, 0.0);
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            let mut lowest = f32::INFINITY;
            for i in 0..n {
                let (a, b) = (sph.gauges[i][k], s.gauges[i][k]);
                lo = lo.min(a);
                hi = hi.max(a);
                lowest = lowest.min(b);
                let d = (a - b).abs();
                if d > worst {
                    worst = d;
                    at = i as f64 * SAMPLE;
                }
                worst_rel = worst_rel.max(d / a.max(1e-6));
            }
            println!(
                "{name}: gauge {g:<8} sph range [{lo:.4}, {hi:.4}] m; largest |{name} − sph| {:.2} mm at t = {at:.2} s = {:.2} % of the height, {:.1} % of the sph range; lowest {lowest:.4} m ({:+.1} mm from sph's: the crater under a drop)",
                worst * 1e3,
                worst_rel * 100.0,
                100.0 * worst / (hi - lo).max(1e-6),
                (lowest - lo) * 1e3
            );
        }
        // The surface height field: RMS and largest |mixed − sph| over the lattice and samples.
        let m = sph.fields.len().min(s.fields.len());
        let (mut sq, mut worst, mut count, mut depth) = (0.0f64, 0.0f32, 0usize, 0.0f64);
        for (a, b) in sph.fields[..m].iter().zip(&s.fields[..m]) {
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
            "{name}: surface height field ({FIELD_N}×{FIELD_N} points, {m} samples): RMS |{name} − sph| {:.2} mm = {:.2} % of the mean height {:.4} m, largest {:.2} mm",
            rms * 1e3,
            100.0 * rms / mean,
            mean,
            worst * 1e3
        );
    }
}

/// The grid's fluid cells.
fn fluid_cells(g: &MacGrid) -> usize {
    let [nx, ny, nz] = g.dims();
    let mut n = 0;
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx {
                n += usize::from(g.cell_kind(i, j, k) == CellKind::Fluid);
            }
        }
    }
    n
}

/// The stages that couple the grid and the particles (the band, the classes, both directions
/// of eq. 9–11, the markers). The nodes' stage holds the neighbour pass's gather too, which pure
/// SPH counts in its `sph_forces`.
fn is_coupling(stage: Stage) -> bool {
    matches!(
        stage,
        Stage::Band
            | Stage::Classify
            | Stage::Nodes
            | Stage::MixbFromGrid
            | Stage::MixaBlend
            | Stage::Markers
            | Stage::MixPressureDensity
    )
}
