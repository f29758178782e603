//! A tank at rest in pure SPH (`scenes/hydrostatic.toml`, 8 000 particles): after settling for
//! 0.6 s, the interior pressure profile, averaged over 0.2 s of acoustic ringing, within 1 % of
//! ρ·g·depth, and every particle slow against sqrt(g·H). Long tier: the bound needs the
//! resolution (30 interior layers) and the settling. The quick tier holds the grid's and the
//! mixed model's tanks at rest (`crates/solver/tests/mac_hydrostatic.rs`,
//! `crates/solver/tests/mixed_rest.rs`).

mod common;

use macsph_solver::observe::NoopObserver;
use macsph_solver::run::{run, RunOptions};
use macsph_solver::validation::errors::{hydrostatic_error, PressureProfile};

#[test]
fn hydrostatic_tank_settles_to_rho_g_depth() {
    let mut world = common::world("hydrostatic.toml");
    let opts = RunOptions {
        until: Some(0.6),
        ..Default::default()
    };
    run(&mut world, &mut [&mut NoopObserver], &opts).expect("run");
    // Weakly compressible pressure keeps ringing acoustically (±2 % here) around the
    // hydrostatic state; the state is its time average, taken over the next 0.2 s.
    let t_end = world.time() + 0.2;

    let g = 9.81f32;
    let rho0 = world.tait().rho0;
    let surface = world.gauge_heights()[0];
    let h0 = 0.2f32;
    assert!(
        (surface - h0).abs() < 0.01,
        "surface at {surface} m, expected about {h0} m"
    );

    let speed_scale = (g * h0).sqrt();

    // The interior pressure field, layer by layer: particles further than 2h from the
    // side walls and the floor and deeper than 2h, binned by depth in layers one spacing thick;
    // each layer's mean pressure against ρ0·g·(its mean depth).
    let margin = world.kernel().support;
    let mut profile = PressureProfile::new(world.params().spacing as f64, h0 as f64);
    let mut vmax = 0.0f32;
    while world.time() < t_end {
        for _ in 0..10 {
            world.step().expect("step");
        }
        vmax = vmax.max(world.max_speed());
        profile.sample(&world, surface, margin);
    }
    let samples = profile.samples;
    assert!(
        vmax < 0.05 * speed_scale,
        "fastest particle {vmax} m/s against sqrt(gH) = {speed_scale} m/s"
    );
    assert!(samples >= 20);
    // Deeper than two kernel supports the pressure must be within 1 % of ρ0·g·depth. The top
    // 2h of a free surface are one-sided (their pressure is clamped at zero) and the next 2h
    // see them, so there the bound is 2 % of the bottom pressure ρ0·g·H.
    let p_bottom = (rho0 * g * h0) as f64;
    let layers = profile.layers(10);
    let rho_g = (rho0 * g) as f64;
    for l in &layers {
        let expect = rho_g * l.depth;
        eprintln!(
            "depth {:.4} m: p = {:.1} Pa, rho·g·depth = {expect:.1} Pa, error {:.2} %",
            l.depth,
            l.pressure,
            (l.pressure - expect).abs() / expect * 100.0
        );
    }
    let deep = 2.0 * margin as f64;
    let (_, worst) = hydrostatic_error(&layers, rho_g, deep);
    let worst_near = layers
        .iter()
        .filter(|l| l.depth <= deep)
        .map(|l| (l.pressure - rho_g * l.depth).abs() / p_bottom)
        .fold(0.0, f64::max);
    let layers = layers.len();
    eprintln!(
        "surface {surface:.4} m, fastest {vmax:.4} m/s, worst deep layer {:.3} % of rho·g·depth, worst shallow layer {:.3} % of rho·g·H, {layers} layers",
        worst * 100.0,
        worst_near * 100.0
    );
    assert!(layers >= 30, "only {layers} interior layers");
    assert!(
        worst < 0.01,
        "worst interior pressure error {:.2} % of rho·g·depth",
        worst * 100.0
    );
    assert!(
        worst_near < 0.02,
        "near the surface the pressure is off by {:.2} % of rho·g·H",
        worst_near * 100.0
    );
}
