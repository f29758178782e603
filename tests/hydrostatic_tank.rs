//! A tank at rest: after settling, interior pressure within 2 % of ρ·g·depth and every
//! particle slow against sqrt(g·H).

mod common;

use macsph::observe::NoopObserver;
use macsph::run::{run, RunOptions};

#[test]
fn hydrostatic_tank_settles_to_rho_g_depth() {
    let mut world = common::world("hydrostatic.toml");
    let opts = RunOptions {
        until: Some(0.6),
        ..Default::default()
    };
    run(&mut world, &mut [&mut NoopObserver], &opts).expect("run");

    let g = 9.81f32;
    let rho0 = world.tait.rho0;
    let surface = world.gauge_heights()[0];
    let h0 = 0.2f32;
    assert!(
        (surface - h0).abs() < 0.01,
        "surface at {surface} m, expected about {h0} m"
    );

    let speed_scale = (g * h0).sqrt();
    let vmax = world
        .particles
        .v
        .iter()
        .map(|v| v.length())
        .fold(0.0f32, f32::max);
    assert!(
        vmax < 0.05 * speed_scale,
        "fastest particle {vmax} m/s against sqrt(gH) = {speed_scale} m/s"
    );

    // Interior: deeper than 2h below the surface and further than 2h from the walls.
    let c = world.walls.container;
    let margin = world.kernel.support;
    let mut checked = 0;
    let mut worst = 0.0f32;
    for (x, p) in world.particles.x.iter().zip(&world.particles.p) {
        let depth = surface - x.y;
        let interior = depth > margin
            && x.y > c.min.y + margin
            && x.x > c.min.x + margin
            && x.x < c.max.x - margin;
        if !interior {
            continue;
        }
        let expect = rho0 * g * depth;
        let err = (p - expect).abs() / expect;
        worst = worst.max(err);
        checked += 1;
    }
    assert!(checked > 1000, "only {checked} interior particles");
    assert!(
        worst < 0.02,
        "worst interior pressure error {:.2} % of rho·g·depth",
        worst * 100.0
    );
}
