//! The violent splash's deep flow, against the flow the equations allow.
//!
//! `scenes/hard/mixed_splash.toml` (a 0.1 m drop into a 0.36 m pool at 10 m/s) is the hard case
//! whose MAC markers should rise into MIXA (`tests/hard_cases.rs`). This bench runs it in pure
//! SPH and in the mixed model and reports, over the scene's end: the crater's floor (the drop's
//! lowest particle), the deep liquid's highest point (the particles that start below the
//! scene's MIXB/MAC boundary) and the most of them above its MIXA/MIXB boundary at once.
//!
//! At `--at T` (default 0.04 s, before the drop's liquid passes 0.25 m) it also reports the mean
//! vertical velocity in four columns `L/6` square (corner, mid-edge, between the two, centre,
//! each averaged over the square's four or eight symmetric copies) at five heights, and the
//! irrotational flow those velocities at a plane (`--plane Y`, one of the heights, default
//! 0.25 m) drive below it. The liquid under the plane has
//! been at rest and untouched, so in an inviscid, incompressible flow it is irrotational and
//! the vertical velocity across the plane alone fixes its velocity: the bench fits the four
//! columns' velocities at the plane to the square's three lowest modes of the drop's symmetry,
//! `cos(mπx/L)·cos(nπz/L)` with `(m, n)` = (2, 0) + (0, 2), (2, 2), (4, 0) + (0, 4), and carries
//! each down by `sinh(k·y)/sinh(k·Y)`, `k = (π/L)·√(m² + n²)`.
//!
//! `cargo bench --bench splash_flow -- [SCENE] [--only sph|mixed] [--sound C] [--alpha A]
//! [--cells C] [--thickness T] [--follow] [--at T] [--plane Y]`: `--sound` sets the speed of sound (m/s)
//! and leaves `α` as it is, so the artificial viscosity `α·h·c0/10` grows with it; `--alpha` sets
//! `α`; `--cells` the MAC cell edge (m); `--thickness` a thin band (m) in place of the scene's
//! `[mixed]` limit; `--follow` adds `[mixed.follow]` with its defaults. The scene's own run
//! takes about a minute on 2 cores in each mode, four times that at `--sound 400`.
//! `docs/accuracy.md` ("The violent splash across the interface") holds the figures.

use std::path::{Path, PathBuf};

use macsph::scene::{FollowParams, MixedParams, Mode, Scene, ViscositySpec};
use macsph::world::World;

/// The heights the columns are read at, m, each over ± `HALF`; the plane is one of them.
const HEIGHTS: [f32; 5] = [0.05, 0.1, 0.15, 0.2, 0.25];
const HALF: f32 = 0.025;
/// The columns, in the folded quarter `[0, L/2]²` of the floor, in units of `L/6`: the
/// `x` and `z` ranges of one copy (the other copy is the same with `x` and `z` swapped).
const COLUMNS: [(&str, [f32; 2], [f32; 2]); 4] = [
    ("corner", [0.0, 1.0], [0.0, 1.0]),
    ("mid-edge", [2.5, 3.0], [0.0, 1.0]),
    ("between", [1.5, 2.5], [2.5, 3.0]),
    ("centre", [2.5, 3.0], [2.5, 3.0]),
];
/// Each column's centre in the quarter, in units of `L/6` (where the modes are evaluated).
const CENTRES: [[f32; 2]; 4] = [[0.5, 0.5], [3.0, 0.5], [2.0, 3.0], [3.0, 3.0]];
/// The modes `(m, n)` fitted at the plane.
const MODES: [(f32, f32); 3] = [(2.0, 0.0), (2.0, 2.0), (4.0, 0.0)];

struct Options {
    scene: PathBuf,
    modes: Vec<Mode>,
    sound: Option<f32>,
    alpha: Option<f32>,
    cell: Option<f64>,
    thickness: Option<f32>,
    follow: bool,
    at: f64,
    /// The index in `HEIGHTS` of the plane the irrotational flow is driven from.
    plane: usize,
}

fn options() -> Options {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let mut o = Options {
        scene: Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/mixed_splash.toml"),
        modes: vec![Mode::Sph, Mode::Mixed],
        sound: None,
        alpha: None,
        cell: None,
        thickness: None,
        follow: false,
        at: 0.04,
        plane: HEIGHTS.len() - 1,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut number = |what: &str| -> f64 {
            let v = it.next().unwrap_or_else(|| panic!("{a} needs {what}"));
            v.parse()
                .ok()
                .filter(|x: &f64| x.is_finite() && *x > 0.0)
                .unwrap_or_else(|| panic!("{a}: `{v}` is not {what}"))
        };
        match a.as_str() {
            "--only" => {
                let m = it.next().expect("--only needs sph or mixed");
                o.modes = vec![match m.as_str() {
                    "sph" => Mode::Sph,
                    "mixed" => Mode::Mixed,
                    _ => panic!("--only: `{m}` is not sph or mixed"),
                }];
            }
            "--sound" => o.sound = Some(number("a speed in m/s") as f32),
            "--alpha" => o.alpha = Some(number("a positive α") as f32),
            "--cells" => o.cell = Some(number("a cell edge in m")),
            "--thickness" => o.thickness = Some(number("a thickness in m") as f32),
            "--at" => o.at = number("a time in s"),
            "--plane" => {
                let y = number("a height in m") as f32;
                o.plane = HEIGHTS
                    .iter()
                    .position(|&h| (h - y).abs() < 1e-6)
                    .unwrap_or_else(|| panic!("--plane: {y} is not one of {HEIGHTS:?}"));
            }
            "--follow" => o.follow = true,
            s if s.starts_with("--") => panic!("unknown flag {s}"),
            s => o.scene = PathBuf::from(s),
        }
    }
    o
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
    /// Mean vertical velocity per column and height at `--at`, m/s.
    columns: [[f32; HEIGHTS.len()]; COLUMNS.len()],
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
        ((c.max.z - c.min.z) - side).abs() < 1e-5 && c.min.x == 0.0 && c.min.z == 0.0,
        "the bench reads a square container from the origin"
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
    let mut columns = None;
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
        if columns.is_none() && world.time() >= o.at {
            let mut sum = [[(0.0f64, 0usize); HEIGHTS.len()]; COLUMNS.len()];
            for i in 0..p.len() {
                let x = p.x[i];
                let Some(q) = column(x.x, x.z, side) else {
                    continue;
                };
                for (k, &y) in HEIGHTS.iter().enumerate() {
                    if (x.y - y).abs() < HALF {
                        sum[q][k].0 += p.v[i].y as f64;
                        sum[q][k].1 += 1;
                    }
                }
            }
            columns = Some(sum.map(|row| {
                row.map(|(s, c)| {
                    if c > 0 {
                        (s / c as f64) as f32
                    } else {
                        f32::NAN
                    }
                })
            }));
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
    Run {
        label,
        crater,
        deep_highest: highest,
        most_above: most,
        columns: columns.expect("the run reaches --at"),
        wall: start.elapsed().as_secs_f64(),
    }
}

/// The irrotational flow at every height, per column, that the columns' velocities at
/// `HEIGHTS[plane]` drive (least squares on `MODES`; meaningful below the plane).
fn irrotational(r: &Run, side: f32, plane: usize) -> [[f64; HEIGHTS.len()]; COLUMNS.len()] {
    let unit = (side / 6.0) as f64;
    let pattern = |(m, n): (f32, f32), c: [f32; 2]| {
        let (x, z) = (c[0] as f64 * unit, c[1] as f64 * unit);
        let f = |a: f32, b: f32| {
            (a as f64 * std::f64::consts::PI * x / side as f64).cos()
                * (b as f64 * std::f64::consts::PI * z / side as f64).cos()
        };
        if m == n {
            f(m, n)
        } else {
            f(m, n) + f(n, m)
        }
    };
    // Normal equations of the 4 × 3 least-squares fit.
    let a: Vec<[f64; 3]> = CENTRES
        .iter()
        .map(|&c| {
            [
                pattern(MODES[0], c),
                pattern(MODES[1], c),
                pattern(MODES[2], c),
            ]
        })
        .collect();
    let y0 = HEIGHTS[plane] as f64;
    let b: Vec<f64> = (0..COLUMNS.len())
        .map(|q| r.columns[q][plane] as f64)
        .collect();
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for (row, &bq) in a.iter().zip(&b) {
        for i in 0..3 {
            atb[i] += row[i] * bq;
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
        }
    }
    let amp = solve3(ata, atb);
    let k =
        |(m, n): (f32, f32)| std::f64::consts::PI / side as f64 * ((m * m + n * n) as f64).sqrt();
    let mut out = [[0.0; HEIGHTS.len()]; COLUMNS.len()];
    for (q, row) in a.iter().enumerate() {
        for (h, &y) in HEIGHTS.iter().enumerate() {
            out[q][h] = (0..3)
                .map(|i| {
                    let ki = k(MODES[i]);
                    amp[i] * row[i] * (ki * y as f64).sinh() / (ki * y0).sinh()
                })
                .sum();
        }
    }
    out
}

/// `x` with `a·x = b`, by Cramer's rule (a 3 × 3 system).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    assert!(d.abs() > 1e-12, "the modes' fit is singular");
    std::array::from_fn(|c| {
        let mut m = a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        det(m) / d
    })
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
    let side = {
        let s = scene(&o, o.modes[0]);
        s.spec.container.max[0] - s.spec.container.min[0]
    };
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
        "\nMean vertical velocity at t = {} s, m/s, run (irrotational from {} m):\n\n| run | column | {} |",
        o.at,
        HEIGHTS[o.plane],
        heights.join(" | ")
    );
    println!("|---|---|{}", "---|".repeat(HEIGHTS.len()));
    for r in &runs {
        let irr = irrotational(r, side, o.plane);
        for (q, (name, _, _)) in COLUMNS.iter().enumerate() {
            let cells: Vec<String> = (0..HEIGHTS.len())
                .map(|h| {
                    if h >= o.plane {
                        format!("{:+.2}", r.columns[q][h])
                    } else {
                        format!("{:+.2} ({:+.3})", r.columns[q][h], irr[q][h])
                    }
                })
                .collect();
            println!("| {} | {name} | {} |", r.label, cells.join(" | "));
        }
    }
}
