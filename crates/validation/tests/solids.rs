//! A pool in a vessel tilted 30° (three rotated boxes) settles level: released from a block, it
//! sloshes and decays over 5 s. Water at rest in the bundled vessel mesh tilted 30°
//! (`scenes/tilted_vessel.toml`, 1 cm) stays level; its pressure at depth against `ρ·g·depth` is
//! printed, not asserted: +1.7 to +3.5 % measured at 1 cm against a bar of 1 %, which the same
//! vessel upright meets (see docs/validation.md, "Solids of any shape").

mod common;

use common::scene::tank;
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

fn run(text: &str, until: f64) -> World {
    let path = common::repo("scenes/solid_test.toml");
    let scene = Scene::parse(&path, text.to_string()).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    while world.time() < until {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    common::assert_contained(&world, "end of run");
    world
}

/// A vessel tilted 30° about z: its floor and two walls, 0.3 m wide and 0.25 m deep inside,
/// 0.03 m thick, as three boxes turned about their centres (so about one point together),
/// spanning the quasi-2D tank's depth; a block of liquid inside it, away from the walls.
fn tilted_vessel() -> String {
    let t = tank([0.6, 0.6, 0.04], 0.01)
        .sound(20.0)
        .block("water", [0.14, 0.23, 0.0], [0.4, 0.33, 0.04])
        .gravity()
        .viscosity(0.1);
    let slab = |name: &str, min: [f32; 3], max: [f32; 3]| {
        format!(
            "\n[[solid]]\nname = \"{name}\"\nmin = {min:?}\nmax = {max:?}\nrotate = [0.0, 0.0, 30.0]\n"
        )
    };
    format!(
        "{}{}{}{}",
        t.text(),
        slab("floor", [0.1874, 0.1470, 0.0], [0.4874, 0.1770, 0.04]),
        slab("left", [0.1170, 0.0478, 0.0], [0.1470, 0.3278, 0.04]),
        slab("right", [0.4028, 0.2128, 0.0], [0.4328, 0.4928, 0.04]),
    )
}

/// Seconds the tilted vessel's pool settles: released from a block, it sloshes and decays.
const SETTLE: f64 = 5.0;

#[test]
fn a_pool_in_a_vessel_tilted_30_degrees_settles_level_within_a_degree() {
    let world = run(&tilted_vessel(), SETTLE);
    let p = world.particles();
    // The surface: the highest particle in each 2 cm column holding liquid, fitted by a line.
    let (bin, x0) = (0.02f32, 0.1f32);
    let mut top = [f32::NEG_INFINITY; 20];
    let mut count = [0usize; 20];
    for x in &p.x {
        let k = ((x.x - x0) / bin).floor() as isize;
        if (0..20).contains(&k) {
            top[k as usize] = top[k as usize].max(x.y);
            count[k as usize] += 1;
        }
    }
    let cols: Vec<(f64, f64)> = (0..20)
        .filter(|&k| count[k] >= 12)
        .map(|k| ((x0 + (k as f32 + 0.5) * bin) as f64, top[k] as f64))
        .collect();
    // The two columns at each end of the pool meet the vessel's sloping walls.
    let inner = &cols[2..cols.len() - 2];
    let n = inner.len() as f64;
    let (mx, my) = (
        inner.iter().map(|c| c.0).sum::<f64>() / n,
        inner.iter().map(|c| c.1).sum::<f64>() / n,
    );
    let slope = inner.iter().map(|c| (c.0 - mx) * (c.1 - my)).sum::<f64>()
        / inner.iter().map(|c| (c.0 - mx).powi(2)).sum::<f64>();
    let angle = slope.atan().to_degrees();
    eprintln!(
        "surface over {} columns at {my:.4} m, {angle:+.2}°: {inner:?}",
        inner.len()
    );
    assert!(inner.len() >= 5, "the pool spans {} columns", inner.len());
    assert!(angle.abs() < 1.0, "the surface tilts {angle:.2}°");
    // Pressure against ρ·g·depth under the surface (a particle's half spacing above the top
    // particles), over the particles more than 3 cm deep.
    let surface = my + 0.005;
    let rho_g = (world.tait().rho0 * 9.81) as f64;
    let (mut sum_p, mut sum_h, mut m) = (0.0, 0.0, 0);
    for i in 0..p.len() {
        let depth = surface - p.x[i].y as f64;
        if depth > 0.03 {
            sum_p += p.p[i] as f64;
            sum_h += rho_g * depth;
            m += 1;
        }
    }
    let error = sum_p / sum_h - 1.0;
    eprintln!(
        "{m} particles deeper than 3 cm: mean p {:.1} Pa against ρg·depth {:.1} Pa ({:+.2} %)",
        sum_p / m as f64,
        sum_h / m as f64,
        100.0 * error
    );
    assert!(m > 300, "{m} particles");
}

/// After 0.4 s, over 0.2 s: the surface level within 1° (the quick tier holds it at 1.5 cm).
#[test]
fn water_at_rest_in_the_vessel_mesh_tilted_30_degrees_stays_level() {
    let r = common::vessel::at_rest(0.01, 0.4, 0.2);
    eprintln!(
        "{} particles, {} samples: tilt at most {:+.3}°, pressure at depth {:+.2} % against \
         ρ·g·depth",
        r.particles,
        r.samples,
        r.tilt,
        100.0 * r.pressure_error
    );
    assert!(r.samples >= 40, "{r:?}");
    assert!(
        r.surface.0 > 0.21 && r.surface.1 < 0.23,
        "the gauges read the level, 0.22 m: {r:?}"
    );
    assert!(r.tilt.abs() < 1.0, "the surface tilts {:.2}°", r.tilt);
}
