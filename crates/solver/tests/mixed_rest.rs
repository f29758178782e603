//! A deep tank at rest in mixed mode: after settling, the pressure is continuous across the
//! interface, the particles there are still, and probes in the MAC region (on the floor, a side
//! wall, a corner) read the grid's hydrostatic pressure.

mod common;

use common::scene::tank;
use macsph_solver::particles::ParticleClass;
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// 0.3 × 0.4 m of water, quasi-2D (5 particles, 2 MAC cells thick), spacing 0.01 m; the
/// SPH/MIXA limit 0.15 m below the surface: 12 × 12 × 2 MAC cells hold the bulk under it.
fn tank_scene() -> String {
    tank([0.3, 0.45, 0.05], 0.01)
        .mode("mixed")
        // 10 × sqrt(2·g·H)
        .sound(30.0)
        .block("water", [0.0, 0.0, 0.0], [0.3, 0.4, 0.05])
        .end(1.0)
        .gravity()
        .viscosity(0.05)
        .field("mixed", "depth = 0.15")
        .field("mac", "cell_size = 0.025")
        .gauge("centre", 0.15, 0.025)
        .probe("floor", [0.15, 0.0, 0.025], Some(0.2))
        .probe("wall", [0.0, 0.1, 0.025], Some(0.2))
        .probe("corner", [0.3, 0.0, 0.05], Some(0.2))
        .text()
}

/// Mean of `p − ρ0·g·(η − y)` over the particles of `class` with `lo ≤ y < hi`, and their count.
fn excess(world: &World, class: ParticleClass, lo: f32, hi: f32, surface: f32) -> (f64, usize) {
    let p = world.particles();
    let rho_g = (world.tait().rho0 * 9.81) as f64;
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..p.len() {
        let y = p.x[i].y;
        if p.class[i] == class && y >= lo && y < hi {
            sum += p.p[i] as f64 - rho_g * (surface - y) as f64;
            n += 1;
        }
    }
    (sum / n.max(1) as f64, n)
}

/// After 1 s of settling: the mean pressure (less `ρ0·g·depth` under the gauged surface) of the
/// particle layers on either side of each layer boundary differs by less than 2 % of `ρ0·g·depth`
/// at the interface, MIXB (grid pressure) against MIXA (SPH pressure) and MIXA against SPH; every
/// particle within `2h` above `l` down to the bottom of MIXB moves slower than 1 % of
/// `sqrt(g·H)`, and so does the grid; particle count and mass are unchanged.
#[test]
fn deep_tank_at_rest_is_continuous_across_the_interface() {
    let scene = Scene::from_text(&tank_scene()).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let layers = world.layers().expect("mixed mode");
    let counts = world.class_counts();
    assert!(
        counts.iter().all(|&n| n > 0),
        "every class present: {counts:?}"
    );
    let (n0, mass0) = (world.len(), world.total_mass());
    let t0 = std::time::Instant::now();
    while world.time() < 1.0 {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    println!(
        "{} steps to t = {:.3} s in {:.1} s",
        world.step_count(),
        world.time(),
        t0.elapsed().as_secs_f64()
    );
    assert_eq!(world.len(), n0);
    assert_eq!(world.total_mass(), mass0);

    let g = 9.81f32;
    let height = 0.4f32;
    let surface = world.gauge_heights()[0];
    assert!(
        (surface - height).abs() < 0.01,
        "surface at {surface} m, expected about {height} m"
    );
    let (l, ab, bm) = (layers.sph_mixa, layers.mixa_mixb, layers.mixb_mac);
    let s = world.params().spacing;
    let h = world.kernel().h;
    let depth = (surface - ab) as f64;
    let tol = 0.02 * (world.tait().rho0 * g) as f64 * depth;
    // The lattice layer on each side of each boundary.
    let mixb_top = excess(&world, ParticleClass::MixB, ab - s, ab, surface);
    let mixa_bottom = excess(&world, ParticleClass::MixA, ab, ab + s, surface);
    let mixa_top = excess(&world, ParticleClass::MixA, l - s, l, surface);
    let sph_bottom = excess(&world, ParticleClass::Sph, l, l + s, surface);
    let bands = [
        ("MIXB", excess(&world, ParticleClass::MixB, bm, ab, surface)),
        ("MIXA", excess(&world, ParticleClass::MixA, ab, l, surface)),
        (
            "SPH within 2h",
            excess(&world, ParticleClass::Sph, l, l + 2.0 * h, surface),
        ),
    ];
    for (name, (e, n)) in bands {
        println!("{name}: {n} particles, mean p − ρg(η − y) = {e:+.2} Pa");
    }
    println!(
        "across MIXB|MIXA: {:+.2} | {:+.2} Pa; across MIXA|SPH: {:+.2} | {:+.2} Pa; 2 % of ρg·depth = {tol:.1} Pa",
        mixb_top.0, mixa_bottom.0, mixa_top.0, sph_bottom.0
    );
    for (a, b) in [(mixb_top, mixa_bottom), (mixa_top, sph_bottom)] {
        assert!(a.1 > 50 && b.1 > 50, "layers too thin: {a:?} {b:?}");
        assert!(
            (a.0 - b.0).abs() < tol,
            "pressure jumps by {:.2} Pa across the interface (2 % of ρ·g·depth = {tol:.2} Pa)",
            (a.0 - b.0).abs()
        );
    }

    // The probes lie in the MAC region and read the grid: ρ0·g·(η − y) within 1 % of ρ0·g·η.
    let rho_g = (world.tait().rho0 * g) as f64;
    for probe in world.probes() {
        let expected = rho_g * (surface - probe.at.y) as f64;
        let error = (probe.value() - expected) / (rho_g * surface as f64);
        println!(
            "probe {} at {:?}: {:.1} Pa against ρ0·g·(η − y) = {expected:.1} Pa ({:+.2} %)",
            probe.name,
            probe.at.to_array(),
            probe.value(),
            100.0 * error
        );
        assert!(probe.at.y < bm, "probe {} in the MAC region", probe.name);
        assert!(
            error.abs() <= 0.01,
            "probe {} reads {:.1} Pa against {expected:.1} Pa ({:+.2} % of ρ0·g·η)",
            probe.name,
            probe.value(),
            100.0 * error
        );
    }

    let vmax_allowed = 0.01 * (g * height).sqrt();
    let p = world.particles();
    let mut vmax = 0.0f32;
    let mut checked = 0;
    for i in 0..p.len() {
        let y = p.x[i].y;
        if y >= bm && y < l + 2.0 * h {
            vmax = vmax.max(p.v[i].length());
            checked += 1;
        }
    }
    let grid = world.mac_grid().unwrap();
    let gmax = grid.max_velocity_components().max_element() as f32;
    println!(
        "interface: {checked} particles, fastest {vmax:.2e} m/s; grid fastest {gmax:.2e} m/s; \
         limit {vmax_allowed:.2e} m/s"
    );
    assert!(checked > 1000);
    assert!(
        vmax < vmax_allowed,
        "an interface particle moves at {vmax} m/s (≥ 1 % of sqrt(gH))"
    );
    assert!(gmax < vmax_allowed, "the grid moves at {gmax} m/s");
}
