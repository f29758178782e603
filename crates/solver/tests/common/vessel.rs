//! Water at rest in `scenes/tilted_vessel.toml` (the vessel mesh turned 30°, filled to a level
//! surface): how level its surface stays and how close its pressure at depth is to `ρ·g·depth`,
//! shared by the quick tier (`tests/solids.rs`, at 1.5 cm) and the long tier
//! (`crates/validation/tests/solids.rs`, at the scene's 1 cm).

use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// What the vessel at rest did over its averaging window.
#[derive(Debug)]
pub struct AtRest {
    /// The largest tilt of the surface the two gauges read (0.16 m apart), degrees.
    pub tilt: f64,
    /// `Σp / Σρ·g·depth − 1` over the particles more than `2h` from the vessel and `2h` under
    /// the surface (the gauges' mean), summed over the window's samples.
    pub pressure_error: f64,
    pub samples: usize,
    pub particles: usize,
    /// The lowest and highest height either gauge read, metres (the level is 0.22 m).
    pub surface: (f32, f32),
}

/// The bundled vessel at `spacing`, run to `settle` seconds, then read every 20 steps to
/// `settle + window`; every particle contained at every reading. Both gauges stand over the
/// vessel's wall above dry ground: they read the liquid resting on the solid.
pub fn at_rest(spacing: f32, settle: f64, window: f64) -> AtRest {
    let path = super::repo("scenes/tilted_vessel.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replacen("spacing = 0.01\n", &format!("spacing = {spacing:?}\n"), 1);
    let scene = Scene::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(world.params().spacing, spacing, "the vessel at {spacing} m");
    while world.time() < settle {
        world.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let support = world.kernel().support as f64;
    let rho_g = (world.tait().rho0 * 9.81) as f64;
    let gauges = world.gauges().to_vec();
    let dx = (gauges[1].x - gauges[0].x) as f64;
    let (mut sum_p, mut sum_rgd, mut tilt, mut samples) = (0.0, 0.0, 0.0f64, 0);
    let mut surface_range = (f32::INFINITY, f32::NEG_INFINITY);
    while world.time() < settle + window {
        for _ in 0..20 {
            world.step().unwrap_or_else(|e| panic!("{e}"));
        }
        super::assert_contained(&world, "tilted vessel");
        let h = world.gauge_heights();
        for &y in &h {
            surface_range = (surface_range.0.min(y), surface_range.1.max(y));
        }
        let angle = ((h[1] - h[0]) as f64 / dx).atan().to_degrees();
        if angle.abs() > tilt.abs() {
            tilt = angle;
        }
        let surface = 0.5 * (h[0] + h[1]) as f64;
        sample_pressure(&world, surface, support, rho_g, &mut sum_p, &mut sum_rgd);
        samples += 1;
    }
    AtRest {
        tilt,
        pressure_error: sum_p / sum_rgd - 1.0,
        samples,
        particles: world.len(),
        surface: surface_range,
    }
}

fn sample_pressure(w: &World, surface: f64, support: f64, rho_g: f64, p: &mut f64, rgd: &mut f64) {
    let parts = w.particles();
    for i in 0..parts.len() {
        let depth = surface - parts.x[i].y as f64;
        let clear = (w.walls().solids.iter()).all(|s| s.distance(parts.x[i]) as f64 > support);
        if depth > support && clear {
            *p += parts.p[i] as f64;
            *rgd += rho_g * depth;
        }
    }
}
