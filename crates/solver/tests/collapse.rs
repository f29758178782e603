//! The mixed model where the bulk itself moves: a column 0.6 × 0.6 × 0.4 m collapsing into a
//! 2 m tank (spacing 0.04 m), in `mixed` with a fixed limit (`scenes/collapse.toml`) and with
//! the thin band (`scenes/collapse_thin.toml`), against the same column in pure SPH. Through
//! the first second:
//! - the potential energy over its start within 0.03 of pure SPH's at every 0.05 s;
//! - the surge front within 5 % of pure SPH's while it crosses the tank;
//! - the energy (the budget's: kinetic, gravity's, elastic) never above its start by 0.1 %.
//!
//! A grid that holds the column up misses the first bar by an order of magnitude
//! (docs/validation.md, the collapsing column).

mod common;

use std::sync::OnceLock;

use macsph_solver::metrics::surge_front;
use macsph_solver::scene::Mode;
use macsph_solver::world::World;

/// Sampling interval, seconds, and the run's length.
const SAMPLE: f64 = 0.05;
const UNTIL: f64 = 1.0;

/// One run's readings at every sample: `PE/PE0` (gravity's, from the floor) and the front, m;
/// and the highest `E/E0` over every step.
struct Run {
    pe: Vec<f64>,
    front: Vec<f64>,
    highest_energy: f64,
}

/// Run the bundled scene `name` in `mode`.
fn run(name: &str, mode: Mode) -> Run {
    let mut scene = common::scene(name);
    scene.spec.mode = mode;
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let g = world.gravity().map_or(0.0, |g| -g.g.y as f64);
    let floor = world.walls().container.min.y as f64;
    let pe = |w: &World| w.potential_energy() + g * floor * w.total_mass();
    let (pe0, e0) = (pe(&world), world.energy_budget().energy());
    let mut r = Run {
        pe: Vec::new(),
        front: Vec::new(),
        highest_energy: 1.0,
    };
    let mut next = SAMPLE;
    while world.time() < UNTIL - 1e-9 {
        world
            .step()
            .unwrap_or_else(|e| panic!("{name} ({mode:?}): {e}"));
        r.highest_energy = r.highest_energy.max(world.energy_budget().energy() / e0);
        if world.time() >= next - 1e-9 {
            r.pe.push(pe(&world) / pe0);
            r.front.push(surge_front(&world) as f64);
            next += SAMPLE;
        }
    }
    r
}

fn sph() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| run("collapse.toml", Mode::Sph))
}

/// Assert the mixed run `r` against pure SPH, and print its figures.
fn falls_as_pure_sph(name: &str, r: &Run) {
    let sph = sph();
    assert_eq!(r.pe.len(), sph.pe.len());
    let mut worst_pe: f64 = 0.0;
    let mut worst_front: f64 = 0.0;
    for (k, (&pe, &pe_sph)) in r.pe.iter().zip(&sph.pe).enumerate() {
        let t = (k + 1) as f64 * SAMPLE;
        worst_pe = worst_pe.max((pe - pe_sph).abs());
        assert!(
            (pe - pe_sph).abs() <= 0.03,
            "{name}: PE/PE0 {pe:.3} at {t:.2} s, pure SPH's {pe_sph:.3}"
        );
        // While the front crosses the tank: past the column's face, short of the far wall.
        let (front, front_sph) = (r.front[k], sph.front[k]);
        if front_sph > 0.65 && front_sph < 1.9 {
            let off = front / front_sph - 1.0;
            worst_front = worst_front.max(off.abs());
            assert!(
                off.abs() <= 0.05,
                "{name}: front {front:.3} m at {t:.2} s, pure SPH's {front_sph:.3} m"
            );
        }
    }
    assert!(
        r.highest_energy <= 1.001,
        "{name}: the energy rose to {:.5} of its start",
        r.highest_energy
    );
    println!(
        "{name}: PE/PE0 within {worst_pe:.4} of pure SPH's, front within {:.2} %, E/E0 at most \
         {:.5} (pure SPH {:.5})",
        100.0 * worst_front,
        r.highest_energy,
        sph.highest_energy
    );
}

#[test]
fn the_collapsing_column_falls_as_in_pure_sph_with_a_fixed_limit() {
    falls_as_pure_sph("fixed limit", &run("collapse.toml", Mode::Mixed));
}

#[test]
fn the_collapsing_column_falls_as_in_pure_sph_with_the_thin_band() {
    falls_as_pure_sph("thin band", &run("collapse_thin.toml", Mode::Mixed));
}
