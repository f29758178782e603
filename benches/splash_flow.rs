//! The violent splash's deep flow, against the flow the equations allow.
//!
//! `scenes/hard/mixed_splash.toml` (a 0.1 m drop into a 0.36 m pool at 10 m/s) is the hard case
//! whose MAC markers should rise into MIXA (`crates/solver/tests/hard_cases.rs`). This bench runs it in pure
//! SPH and in the mixed model and reports, over the scene's end: the crater's floor (the drop's
//! lowest particle), the deep liquid's highest point (the particles that start below the
//! scene's MIXB/MAC boundary) and the most of them above its MIXA/MIXB boundary at once.
//!
//! At `--at T` (default 0.04 s) it also reports the mean vertical velocity in four columns
//! `L/6` square (corner, mid-edge, between the two, centre, each over its four or eight
//! symmetric copies) at four heights, beside the irrotational flow that the vertical velocity
//! across a plane (`--plane Y`, default 0.225 m, under the drop's liquid at 0.04 s) drives below
//! it, averaged over the same particles. Why that flow: in an inviscid, incompressible liquid
//! started from rest, liquid that no vorticity has reached stays irrotational (Kelvin's
//! circulation theorem), and in the region between the plane, the side walls and the floor its
//! potential is fixed by the normal velocity across the plane (the Neumann problem's
//! uniqueness; Lamb, *Hydrodynamics*, §§ 17–41). On the square box of side `L` with its floor
//! at `y = 0` that potential is `Σ A_mn·cos(mπx/L)·cos(nπz/L)·cosh(k·y)/(k·sinh(k·Y))`,
//! `k = (π/L)·√(m² + n²)`, so the vertical velocity is
//! `v(x, y, z) = Σ A_mn·cos(mπx/L)·cos(nπz/L)·sinh(k·y)/sinh(k·Y)`. The bench takes the `A_mn`
//! (`m`, `n` even up to `MODE_MAX`, the drop's symmetry; not `(0, 0)`, which carries no flux
//! into a closed incompressible region) by least squares over every particle within `SLAB` of
//! the plane, and prints the fit's residual beside the plane's own RMS velocity: what the modes
//! leave out. Particle velocities are used in both modes; a MAC marker's is up to
//! `MARKER_CADENCE` steps old (well under a millisecond here).
//!
//! `cargo bench --bench splash_flow -- [SCENE] [--only sph|mixed] [--sound C] [--alpha A]
//! [--cells C] [--thickness T] [--follow] [--at T] [--plane Y]`: `--sound` sets the speed of
//! sound (m/s, the Tait `P0` following it) and leaves `α` as it is, so the artificial viscosity
//! `α·h·c0/10` grows with it; `--alpha` sets `α`; `--cells` the MAC cell edge (m); `--thickness`
//! a thin band (m) in place of the scene's whole `[mixed]` table; `--follow` adds
//! `[mixed.follow]` with its defaults. The scene's own run takes about a minute on 2 cores in
//! each mode, four times that at `--sound 400`.
//! `docs/accuracy.md` ("The violent splash across the interface") holds the figures.

use std::path::{Path, PathBuf};

use macsph_solver::scene::{FollowParams, MixedParams, Mode, Scene, ViscositySpec};
use macsph_solver::world::World;

mod shared;
use shared::Args;

/// The heights the columns are read at, m, each over ± `HALF`.
const HEIGHTS: [f32; 4] = [0.05, 0.1, 0.15, 0.2];
const HALF: f32 = 0.025;
/// The particles within this distance of the plane carry its vertical velocity, m.
const SLAB: f32 = 0.0125;
/// The highest mode number fitted along each side (even numbers only).
const MODE_MAX: u32 = 8;
/// The columns, in the folded quarter `[0, L/2]²` of the floor, in units of `L/6`: the
/// `x` and `z` ranges of one copy (the other copy is the same with `x` and `z` swapped).
const COLUMNS: [(&str, [f32; 2], [f32; 2]); 4] = [
    ("corner", [0.0, 1.0], [0.0, 1.0]),
    ("mid-edge", [2.5, 3.0], [0.0, 1.0]),
    ("between", [1.5, 2.5], [2.5, 3.0]),
    ("centre", [2.5, 3.0], [2.5, 3.0]),
];

struct Options {
    scene: PathBuf,
    modes: Vec<Mode>,
    sound: Option<f32>,
    alpha: Option<f32>,
    cell: Option<f64>,
    thickness: Option<f32>,
    follow: bool,
    at: f64,
    /// The plane the irrotational flow is driven from, m.
    plane: f32,
}

fn options() -> Options {
    let args = Args::from_env(
        "splash_flow -- [SCENE] [--only sph|mixed] [--sound C] [--alpha A] [--cells C] \
         [--thickness T] [--at T] [--plane Y] [--follow]",
        &[
            ("--only", "sph or mixed"),
            ("--sound", "a speed of sound in m/s"),
            ("--alpha", "a positive α"),
            ("--cells", "a cell edge in m"),
            ("--thickness", "a thickness in m"),
            ("--at", "a time in s"),
            ("--plane", "a height in m"),
        ],
        &["--follow"],
    );
    let modes = match args.text("--only") {
        None => vec![Mode::Sph, Mode::Mixed],
        Some("sph") => vec![Mode::Sph],
        Some("mixed") => vec![Mode::Mixed],
        Some(m) => args.fail(&format!("--only takes sph or mixed, got {m:?}")),
    };
    let default_scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/mixed_splash.toml");
    Options {
        scene: args
            .positional()
            .first()
            .map_or(default_scene, PathBuf::from),
        modes,
        sound: args.positive("--sound").map(|c| c as f32),
        alpha: args.positive("--alpha").map(|a| a as f32),
        cell: args.positive("--cells"),
        thickness: args.positive("--thickness").map(|t| t as f32),
        follow: args.switch("--follow"),
        at: args.positive("--at").unwrap_or(0.04),
        plane: args.positive("--plane").map_or(0.225, |y| y as f32),
    }
}

/// The scene as the options change it, in `mode`.
fn scene(o: &Options, mode: Mode) -> Scene {
    let mut scene = Scene::load(&o.scene).unwrap_or_else(|e| panic!("{e}"));
    let spec = &mut scene.spec;
    spec.mode = mode;
    if let Some(c) = o.sound {
        spec.fluid.speed_of_sound = Some(c);
        spec.fluid.p0 = None;
    }
    if let Some(a) = o.alpha {
        match spec.effects.viscosity.as_mut() {
            Some(ViscositySpec::Artificial { alpha }) => *alpha = a,
            _ => panic!("--alpha: the scene has no artificial viscosity"),
        }
    }
    if let Some(c) = o.cell {
        spec.mac.cell_size = Some(c);
    }
    if let Some(t) = o.thickness {
        spec.mixed = Some(MixedParams {
            thickness: Some(t),
            ..Default::default()
        });
    }
    if o.follow {
        let m = spec
            .mixed
            .as_mut()
            .expect("--follow: the scene has no [mixed] table");
        m.follow = Some(FollowParams::default());
    }
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    scene
}

/// What one run measured.
struct Run {
    label: String,
    crater: f32,
    deep_highest: f32,
    most_above: usize,
    /// The drop's lowest particle at `--at`, m.
    crater_at: f32,
    /// Every particle's position and vertical velocity at `--at`.
    snapshot: Vec<([f32; 3], f32)>,
    /// The container's side `L`, m.
    side: f32,
    wall: f64,
}

/// The column a point of the floor falls in (folded into the quarter), if any.
fn column(x: f32, z: f32, side: f32) -> Option<usize> {
    let unit = side / 6.0;
    let (a, b) = (x.min(side - x) / unit, z.min(side - z) / unit);
    let inside = |p: f32, r: [f32; 2]| p >= r[0] && p < r[1];
    COLUMNS.iter().position(|(_, rx, rz)| {
        (inside(a, *rx) && inside(b, *rz)) || (inside(b, *rx) && inside(a, *rz))
    })
}

fn run(o: &Options, mode: Mode, deep_below: f32, above: f32) -> Run {
    let mut world = World::new(scene(o, mode)).unwrap_or_else(|e| panic!("{e}"));
    let c = world.walls().container;
    let side = c.max.x - c.min.x;
    assert!(
        ((c.max.z - c.min.z) - side).abs() < 1e-5
            && c.min.x == 0.0
            && c.min.y == 0.0
            && c.min.z == 0.0,
        "the bench reads a square container with its floor and corner at the origin"
    );
    let drop_bit = world
        .sets()
        .iter()
        .position(|s| s == "drop")
        .map(|b| 1u64 << b)
        .expect("the scene has a block named `drop`");
    let n = world.len();
    let (mut deep, mut in_drop) = (vec![false; n], vec![false; n]);
    for i in 0..n {
        let id = world.particles().id[i] as usize;
        deep[id] = world.particles().x[i].y < deep_below;
        in_drop[id] = world.particles().sets[i] & drop_bit != 0;
    }
    let end = world.scene().spec.time.end;
    let (mut crater, mut highest, mut most) = (f32::INFINITY, f32::NEG_INFINITY, 0usize);
    let mut snapshot = None;
    let start = std::time::Instant::now();
    while world.time() < end - 1e-9 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let p = world.particles();
        let mut now_above = 0;
        for i in 0..p.len() {
            let id = p.id[i] as usize;
            let y = p.x[i].y;
            if in_drop[id] {
                crater = crater.min(y);
            }
            if deep[id] {
                highest = highest.max(y);
                now_above += (y > above) as usize;
            }
        }
        most = most.max(now_above);
        if snapshot.is_none() && world.time() >= o.at {
            let low = (0..p.len())
                .filter(|&i| in_drop[p.id[i] as usize])
                .map(|i| p.x[i].y)
                .fold(f32::INFINITY, f32::min);
            let all = (0..p.len())
                .map(|i| (p.x[i].to_array(), p.v[i].y))
                .collect::<Vec<_>>();
            snapshot = Some((low, all));
        }
    }
    let mut label = mode.name().to_string();
    for (flag, set) in [
        (format!(" c0 {}", o.sound.unwrap_or(0.0)), o.sound.is_some()),
        (
            format!(" alpha {}", o.alpha.unwrap_or(0.0)),
            o.alpha.is_some(),
        ),
        (
            format!(" cells {}", o.cell.unwrap_or(0.0)),
            o.cell.is_some() && mode == Mode::Mixed,
        ),
        (
            format!(" thin {}", o.thickness.unwrap_or(0.0)),
            o.thickness.is_some() && mode == Mode::Mixed,
        ),
        (" follow".to_string(), o.follow && mode == Mode::Mixed),
    ] {
        if set {
            label += &flag;
        }
    }
    let (crater_at, snapshot) = snapshot.expect("the run reaches --at");
    Run {
        label,
        crater,
        deep_highest: highest,
        most_above: most,
        crater_at,
        snapshot,
        side,
        wall: start.elapsed().as_secs_f64(),
    }
}

/// The fitted modes `(m, n)`: even numbers up to `MODE_MAX`, not `(0, 0)`.
fn modes() -> Vec<(u32, u32)> {
    let even = (0..=MODE_MAX).step_by(2);
    even.clone()
        .flat_map(|m| even.clone().map(move |n| (m, n)))
        .filter(|&mn| mn != (0, 0))
        .collect()
}

/// The irrotational flow below the plane. Per column and height: the run's mean vertical
/// velocity and the irrotational flow's at the same particles, m/s; and the plane's RMS
/// vertical velocity and the fit's RMS residual there.
struct Flow {
    run: [[f64; HEIGHTS.len()]; COLUMNS.len()],
    irrotational: [[f64; HEIGHTS.len()]; COLUMNS.len()],
    plane_rms: f64,
    residual_rms: f64,
    plane_particles: usize,
}

fn flow(r: &Run, plane: f32) -> Flow {
    let side = r.side;
    let pi_l = std::f64::consts::PI / side as f64;
    let modes = modes();
    let shape = |x: [f32; 3], (m, n): (u32, u32)| {
        (m as f64 * pi_l * x[0] as f64).cos() * (n as f64 * pi_l * x[2] as f64).cos()
    };
    let k = |(m, n): (u32, u32)| pi_l * ((m * m + n * n) as f64).sqrt();
    // Least squares over the plane's particles: normal equations.
    let slab: Vec<&([f32; 3], f32)> = r
        .snapshot
        .iter()
        .filter(|(x, _)| (x[1] - plane).abs() < SLAB)
        .collect();
    let nm = modes.len();
    let mut ata = vec![vec![0.0; nm]; nm];
    let mut atb = vec![0.0; nm];
    for (x, v) in &slab {
        let phi: Vec<f64> = modes.iter().map(|&mn| shape(*x, mn)).collect();
        for i in 0..nm {
            atb[i] += phi[i] * *v as f64;
            for j in 0..nm {
                ata[i][j] += phi[i] * phi[j];
            }
        }
    }
    let amp = solve(ata, atb);
    let at_plane = |x: [f32; 3]| -> f64 {
        modes
            .iter()
            .zip(&amp)
            .map(|(&mn, a)| a * shape(x, mn))
            .sum()
    };
    let sq = |f: &dyn Fn(&([f32; 3], f32)) -> f64| {
        (slab.iter().map(|p| f(p).powi(2)).sum::<f64>() / slab.len() as f64).sqrt()
    };
    let plane_rms = sq(&|(_, v)| *v as f64);
    let residual_rms = sq(&|(x, v)| *v as f64 - at_plane(*x));
    let mut sum = [[(0.0, 0.0, 0usize); HEIGHTS.len()]; COLUMNS.len()];
    for (x, v) in &r.snapshot {
        let Some(q) = column(x[0], x[2], side) else {
            continue;
        };
        for (h, &y) in HEIGHTS.iter().enumerate() {
            if (x[1] - y).abs() < HALF && x[1] < plane {
                let irr: f64 = modes
                    .iter()
                    .zip(&amp)
                    .map(|(&mn, a)| {
                        let kk = k(mn);
                        a * shape(*x, mn) * (kk * x[1] as f64).sinh() / (kk * plane as f64).sinh()
                    })
                    .sum();
                let s = &mut sum[q][h];
                (s.0, s.1, s.2) = (s.0 + *v as f64, s.1 + irr, s.2 + 1);
            }
        }
    }
    let mean = |i: usize| {
        sum.map(|row| {
            row.map(|s| match s.2 {
                0 => f64::NAN,
                count => [s.0, s.1][i] / count as f64,
            })
        })
    };
    Flow {
        run: mean(0),
        irrotational: mean(1),
        plane_rms,
        residual_rms,
        plane_particles: slab.len(),
    }
}

/// `x` with `a·x = b`, by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("a non-empty system");
        assert!(
            a[p][c].abs() > 1e-12,
            "the modes' fit is singular: too few particles at the plane"
        );
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

fn main() {
    let o = options();
    // The claim's bands are the scene's own (fixed) layout's, whatever the run's band.
    let layout_scene = {
        let mut s = Scene::load(&o.scene).unwrap_or_else(|e| panic!("{e}"));
        s.spec.mode = Mode::Mixed;
        s
    };
    let layers = World::new(layout_scene)
        .unwrap_or_else(|e| panic!("{e}"))
        .layers()
        .expect("a mixed layout");
    let (deep_below, above) = (layers.mixb_mac, layers.mixa_mixb);
    println!(
        "{}: deep liquid below {deep_below:.3} m, MIXA's foot at {above:.3} m; velocities at t = {} s",
        o.scene.display(),
        o.at
    );
    let runs: Vec<Run> = o
        .modes
        .iter()
        .map(|&m| run(&o, m, deep_below, above))
        .collect();
    println!("\n| run | crater's lowest point | deep liquid's highest | deep particles above {above:.3} m | wall time |");
    println!("|---|---|---|---|---|");
    for r in &runs {
        println!(
            "| {} | {:.3} m | {:.3} m | {} | {:.0} s |",
            r.label, r.crater, r.deep_highest, r.most_above, r.wall
        );
    }
    let heights: Vec<String> = HEIGHTS.iter().map(|h| format!("{h} m")).collect();
    println!(
        "\nMean vertical velocity at t = {} s, m/s: the run's (the irrotational flow's that the \
         velocity across {} m drives, over the same particles)\n",
        o.at, o.plane
    );
    let flows: Vec<Flow> = runs.iter().map(|r| flow(r, o.plane)).collect();
    for (r, f) in runs.iter().zip(&flows) {
        println!(
            "{}: the drop's lowest particle at {:.3} m; {} particles within {SLAB} m of the plane, \
             RMS vertical velocity {:.3} m/s, left by {} modes {:.3} m/s",
            r.label,
            r.crater_at,
            f.plane_particles,
            f.plane_rms,
            modes().len(),
            f.residual_rms
        );
    }
    println!("\n| run | column | {} |", heights.join(" | "));
    println!("|---|---|{}", "---|".repeat(HEIGHTS.len()));
    for (r, f) in runs.iter().zip(&flows) {
        for (q, (name, _, _)) in COLUMNS.iter().enumerate() {
            let cells: Vec<String> = (0..HEIGHTS.len())
                .map(|h| format!("{:+.3} ({:+.3})", f.run[q][h], f.irrotational[q][h]))
                .collect();
            println!("| {} | {name} | {} |", r.label, cells.join(" | "));
        }
    }
}
