//! The collapsing column in every layout against pure SPH, side by side: where the whole bulk
//! moves, does the mixed model fall as pure SPH does, and does any run gain energy?
//!
//! `cargo bench --bench collapse -- [SCENE] [--until T] [--spacing S] [--cells C]
//! [--depth D1,D2,…] [--thickness T1,T2,…] [--only NAME] [--probe]`
//!
//! Runs `SCENE` (default `collapse.toml`) in pure SPH, in `mixed` with the scene's own
//! `[mixed]` table, with a fixed limit `D` m under the initial surface for every depth of
//! `--depth`, and with the thin band for every thickness of `--thickness`, the runs advancing in
//! turns so that all see the same machine load; `--only NAME` keeps pure SPH and the runs whose
//! name starts with `NAME` (`mixed`, `fixed`, `thin`). `--spacing S` rescales the particles
//! (`h = 1.2·S`), `--cells C` sets the MAC cell edge.
//!
//! Every 0.05 s it prints, per run, the potential energy over its start (`PE/PE0`, gravity's,
//! from the floor), the energy budget's energy over its start (`E/E0`: kinetic, gravity's and the
//! elastic energy of compression over every particle, [`macsph_solver::budget`]) and the
//! surge front (the furthest particle along `+x` with a neighbour within `2h`); then per run the
//! largest `|ΔPE/PE0|` from pure SPH, the largest front error relative to pure SPH's front while
//! that is past the column and short of the far wall, the highest `E/E0`, its wall time a step
//! and its mean share of SPH-treated particles.
//!
//! `--probe` adds, until 0.3 s, the mean horizontal velocity of the particles within half a
//! spacing of the column's front plane (`x = 0.6` m) below 0.25 m: how fast the liquid at the
//! column's foot flows out (the grid's markers carry the grid's velocity).

use std::path::Path;
use std::time::Instant;

mod shared;
use shared::Args;

use macsph_solver::scene::{MixedParams, Mode, Scene};
use macsph_solver::world::World;

/// Steps per turn.
const TURN: usize = 10;
/// Sampling interval, simulated seconds.
const SAMPLE: f64 = 0.05;
/// The column's front at the start, metres.
const FRONT0: f64 = 0.6;

struct Run {
    name: String,
    world: World,
    wall: f64,
    steps: u64,
    treated: f64,
    pe0: f64,
    e0: f64,
    floor: f64,
    next: f64,
    /// Per sample: time, PE/PE0, E/E0, front.
    rows: Vec<[f64; 4]>,
    /// Per sample until 0.3 s (`--probe`): mean horizontal velocity through the front plane.
    probe: Vec<f64>,
}

impl Run {
    fn new(name: &str, scene: Scene) -> Run {
        let world = World::new(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
        let floor = world.walls().container.min.y as f64;
        let pe0 = gravity_pe(&world, floor);
        let e0 = energy(&world);
        let mut run = Run {
            name: name.into(),
            world,
            wall: 0.0,
            steps: 0,
            treated: 0.0,
            pe0,
            e0,
            floor,
            next: 0.0,
            rows: Vec::new(),
            probe: Vec::new(),
        };
        run.sample(false);
        run
    }

    fn sample(&mut self, probe: bool) {
        let w = &self.world;
        let front = macsph_solver::metrics::surge_front(w) as f64;
        self.rows.push([
            w.time(),
            gravity_pe(w, self.floor) / self.pe0,
            energy(w) / self.e0,
            front,
        ]);
        if probe && w.time() <= 0.3 + 1e-9 {
            self.probe.push(front_flow(w));
        }
        self.next += SAMPLE;
    }

    fn turn(&mut self, until: f64, probe: bool) {
        for _ in 0..TURN {
            if self.world.time() >= until - 1e-12 {
                return;
            }
            let t0 = Instant::now();
            self.world
                .step()
                .unwrap_or_else(|e| panic!("{}: {e}", self.name));
            self.wall += t0.elapsed().as_secs_f64();
            self.steps += 1;
            let c = self.world.class_counts();
            self.treated += (c[0] + c[1]) as f64 / self.world.len() as f64;
            if self.world.time() >= self.next - 1e-12 {
                self.sample(probe);
            }
        }
    }
}

/// Gravity's potential energy from the floor, J.
fn gravity_pe(w: &World, floor: f64) -> f64 {
    let g = w.gravity().map_or(0.0, |g| -g.g.y as f64);
    w.potential_energy() + g * floor * w.total_mass()
}

/// The energy budget's energy (kinetic, gravity's and elastic over every particle), J.
fn energy(w: &World) -> f64 {
    w.energy_budget().energy()
}

/// The mean horizontal velocity of the particles within half a spacing of the plane
/// `x = FRONT0` below `y = 0.25` m (the grid's markers carry its velocity), m/s.
fn front_flow(w: &World) -> f64 {
    let half = 0.5 * w.params().spacing as f64;
    let p = w.particles();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..p.len() {
        let x = p.x[i];
        if ((x.x as f64) - FRONT0).abs() < half && (x.y as f64) < 0.25 {
            sum += p.v[i].x as f64;
            n += 1;
        }
    }
    if n > 0 {
        sum / n as f64
    } else {
        0.0
    }
}

fn main() {
    let args = Args::from_env(
        "collapse -- [SCENE] [--until T] [--spacing S] [--cells C] [--depth D1,D2,…] \
         [--thickness T1,T2,…] [--only NAME] [--probe]",
        &[
            ("--until", "a simulated time in s"),
            ("--spacing", "a particle spacing in m"),
            ("--cells", "a MAC cell edge in m"),
            ("--depth", "limit depths in m, comma-separated"),
            ("--thickness", "thin-band thicknesses in m, comma-separated"),
            ("--only", "the start of a run's name (mixed, fixed, thin)"),
        ],
        &["--probe"],
    );
    let until = args.positive("--until").unwrap_or(1.0);
    let spacing = args.positive("--spacing");
    let cells = args.positive("--cells");
    let probe = args.switch("--probe");
    let only = args.text("--only").map(str::to_string);
    let thicknesses: Vec<f32> = args
        .list("--thickness")
        .into_iter()
        .map(|t| t as f32)
        .collect();
    let depths: Vec<f32> = args.list("--depth").into_iter().map(|d| d as f32).collect();
    let scene_name = args.at(0, "a scene under scenes/", "collapse.toml".to_string());
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(&scene_name);
    let base = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let scene = |mode: Mode, mixed: Option<MixedParams>| {
        let mut s = base.clone();
        s.spec.mode = mode;
        if let Some(sp) = spacing {
            s.spec.particles.spacing = sp as f32;
            s.spec.particles.h = Some(1.2 * sp as f32);
        }
        if let Some(c) = cells {
            s.spec.mac.cell_size = Some(c);
        }
        if mixed.is_some() {
            s.spec.mixed = mixed;
        }
        s.revalidate().unwrap_or_else(|e| panic!("{e}"));
        s
    };
    let mut plan: Vec<(String, Scene)> = vec![("sph".into(), scene(Mode::Sph, None))];
    if base.spec.mixed.is_some() {
        plan.push(("mixed".into(), scene(Mode::Mixed, None)));
    }
    for d in &depths {
        plan.push((
            format!("fixed_{d}"),
            scene(
                Mode::Mixed,
                Some(MixedParams {
                    depth: Some(*d),
                    ..Default::default()
                }),
            ),
        ));
    }
    for t in &thicknesses {
        plan.push((
            format!("thin_{t}"),
            scene(
                Mode::Mixed,
                Some(MixedParams {
                    thickness: Some(*t),
                    ..Default::default()
                }),
            ),
        ));
    }
    if let Some(o) = &only {
        plan.retain(|(n, _)| n == "sph" || n.starts_with(o.as_str()));
    }
    let mut runs: Vec<Run> = plan.into_iter().map(|(n, s)| Run::new(&n, s)).collect();
    println!(
        "{scene_name}: {} particles, spacing {} m, MAC cells {} m, to {until} s",
        runs[0].world.len(),
        runs[0].world.params().spacing,
        runs.get(1)
            .and_then(|r| r.world.mac_grid())
            .map_or(0.0, |g| g.cell_size())
    );
    while let Some(r) = runs
        .iter_mut()
        .filter(|r| r.world.time() < until - 1e-12)
        .min_by(|a, b| a.world.time().total_cmp(&b.world.time()))
    {
        r.turn(until, probe);
    }

    let names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
    println!(
        "\n| t (s) | {} |",
        names.join(" PE/PE0 · E/E0 · front (m) | ")
    );
    let n = runs.iter().map(|r| r.rows.len()).min().unwrap_or(0);
    for k in 0..n {
        let cells: Vec<String> = runs
            .iter()
            .map(|r| {
                let [_, pe, e, f] = r.rows[k];
                format!("{pe:.3} · {e:.4} · {f:.3}")
            })
            .collect();
        println!("| {:.2} | {} |", runs[0].rows[k][0], cells.join(" | "));
    }
    if probe {
        println!("\nmean horizontal velocity through x = {FRONT0} m below 0.25 m (m/s):");
        for k in 0..runs.iter().map(|r| r.probe.len()).min().unwrap_or(0) {
            let cells: Vec<String> = runs.iter().map(|r| format!("{:+.3}", r.probe[k])).collect();
            println!("  t {:.2}: {}", (k + 1) as f64 * SAMPLE, cells.join("  "));
        }
    }
    let reference = &runs[0];
    let far = reference.world.walls().container.max.x as f64;
    println!("\n| run | max abs ΔPE/PE0 | max front error | max E/E0 | ms a step | steps | SPH-treated |");
    println!("|---|---|---|---|---|---|---|");
    for r in &runs {
        let (mut dpe, mut dfront, mut emax) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..n {
            let (a, b) = (r.rows[k], reference.rows[k]);
            dpe = dpe.max((a[1] - b[1]).abs());
            emax = emax.max(a[2]);
            if b[3] > FRONT0 + 0.05 && b[3] < far - 0.1 {
                dfront = dfront.max((a[3] / b[3] - 1.0).abs());
            }
        }
        println!(
            "| {} | {:.4} | {:.2} % | {:.4} | {:.3} | {} | {:.3} |",
            r.name,
            dpe,
            100.0 * dfront,
            emax,
            1e3 * r.wall / r.steps.max(1) as f64,
            r.steps,
            r.treated / r.steps.max(1) as f64
        );
    }
}
