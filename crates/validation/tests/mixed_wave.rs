//! A wave made at the surface above the interface, in mixed mode beside the same tank in pure
//! SPH: it travels along the tank and decays, the energy never grows, and the interface below it
//! does not reflect it (the mixed run's surface follows the pure-SPH run's). Long tier: two runs
//! of 0.8 s, a coupling validation beside the standing wave's (the quick tier rings the standing
//! wave over the interface: `crates/solver/tests/standing_wave.rs`).
//!
//! The tank is quasi-2D (0.6 m long, 0.25 m of water, 5 particles thick). A bump of water
//! 0.1 × 0.04 m lies on the surface at the left wall and collapses at `t = 0`: the waves it
//! sheds are about 0.2–0.4 m long, so their motion reaches the interface 0.08 m below the
//! surface (at `e^{−k·0.08}` ≈ 8–30 % of the surface's). A reflecting interface would send back
//! part of that motion and the mixed run's gauges would leave the pure-SPH run's.

use macsph_solver::scene::{Mode, Scene};
use macsph_solver::world::World;

const TANK: &str = r#"
mode = "mixed"

[container]
min = [0.0, 0.0, 0.0]
max = [0.6, 0.4, 0.05]

[particles]
spacing = 0.01

[fluid]
speed_of_sound = 25.0      # 10 × sqrt(2·g·0.3)

[[block]]
name = "water"
box = { min = [0.0, 0.0, 0.0], max = [0.6, 0.25, 0.05] }

[[block]]
name = "bump"
box = { min = [0.0, 0.25, 0.0], max = [0.1, 0.29, 0.05] }

[effects]
gravity = {}
viscosity = { model = "artificial", alpha = 0.02 }

[mixed]
depth = 0.08

[mac]
cell_size = 0.025
wall = "free_slip"

[[gauge]]
name = "g15"
x = 0.15
z = 0.025

[[gauge]]
name = "g30"
x = 0.3
z = 0.025

[[gauge]]
name = "g45"
x = 0.45
z = 0.025

[[gauge]]
name = "g55"
x = 0.55
z = 0.025
"#;

/// Simulated time, s.
const UNTIL: f64 = 0.8;
/// Gauge sampling interval, s.
const SAMPLE: f64 = 0.01;
/// The wave's first passage: its front reaches the far wall (0.6 m) at about 0.55 s.
const FIRST_PASSAGE: f64 = 0.5;

struct Run {
    /// Gauge heights at each sample.
    gauges: Vec<Vec<f32>>,
    /// `KE + PE` at each sample, J.
    energy: Vec<f64>,
    /// Largest excess of `KE + PE` over its start plus the start's elastic energy, J (≤ 0 when
    /// energy never grew).
    worst_gain: f64,
}

fn run(mode: Mode) -> Run {
    let mut scene = Scene::from_text(TANK).unwrap_or_else(|e| panic!("{e}"));
    scene.spec.mode = mode;
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    if mode == Mode::Mixed {
        let c = world.class_counts();
        assert!(c.iter().all(|&n| n > 0), "every class present: {c:?}");
    }
    let e0 = world.kinetic_energy() + world.potential_energy();
    let budget = e0 + world.elastic_energy();
    let (n0, m0) = (world.len(), world.total_mass());
    let mut out = Run {
        gauges: vec![world.gauge_heights()],
        energy: vec![e0],
        worst_gain: f64::NEG_INFINITY,
    };
    let mut next = SAMPLE;
    while world.time() < UNTIL {
        world.step().unwrap_or_else(|e| panic!("{mode:?}: {e}"));
        let e = world.kinetic_energy() + world.potential_energy();
        out.worst_gain = out.worst_gain.max(e - budget);
        if world.time() >= next - 1e-9 {
            next += SAMPLE;
            out.gauges.push(world.gauge_heights());
            out.energy.push(e);
        }
    }
    assert_eq!(world.len(), n0);
    assert_eq!(world.total_mass(), m0);
    out
}

#[test]
fn surface_wave_crosses_the_tank_over_the_interface_without_reflection_or_energy_gain() {
    let sph = run(Mode::Sph);
    let mixed = run(Mode::Mixed);
    let rest = 0.25 + 0.1 * 0.04 / 0.6; // the level once the bump has spread
                                        // The energy the wave is made with: the potential energy of the tank with its bump less
                                        // that of the same water at rest at `rest`, `ρ·g·W·½(Σ y² dx)` over the columns, J.
    let (rho_g_w, len) = (1000.0 * 9.81 * 0.05, 0.6);
    let column = |x: f64, top: f64| x * top * top / 2.0;
    let available = rho_g_w
        * (column(len, 0.25) + column(0.1, 0.29) - column(0.1, 0.25) - column(len, rest as f64));
    let gauges = sph.gauges[0].len();
    for (name, r) in [("sph", &sph), ("mixed", &mixed)] {
        // Energy never above its start (plus the elastic energy held at the start), and the
        // wave gives up at least a fifth of the energy it was made with by the end.
        assert!(
            r.worst_gain <= 0.0,
            "{name}: KE + PE rose {:.3e} J above its start",
            r.worst_gain
        );
        let (start, last) = (r.energy[0], *r.energy.last().unwrap());
        println!(
            "{name}: KE + PE {start:.4} J at the start, {last:.4} J at the end: {:.1} % of the \
             wave's {available:.4} J lost",
            100.0 * (start - last) / available
        );
        assert!(
            start - last > 0.2 * available,
            "{name}: the wave did not decay"
        );
        // The wave travels: every gauge, the far one too, sees the surface rise at least 5 mm
        // above the final level.
        for k in 0..gauges {
            let crest = r.gauges.iter().map(|g| g[k]).fold(f32::MIN, f32::max);
            assert!(
                crest > rest + 0.005,
                "{name}: gauge {k} saw no wave (highest {crest:.4} m, level {rest:.4} m)"
            );
        }
    }
    // No reflection: on its first passage, before it comes back from the far wall, the mixed
    // surface follows the pure-SPH one. Per gauge, the RMS difference of the two series (each
    // less its own mean: the two mean levels differ by up to 1.5 mm, the compressible SPH bulk
    // settling where the incompressible MAC bulk does not) is a small part of the RMS of the
    // wave (the SPH surface's departure from its mean). A grid that acted as a floor 0.08 m under
    // the surface
    // would make a shallow-water wave of it, faster and steeper. (Later the two runs part: the
    // whole tank sloshes, and pure SPH damps that motion faster than the MAC bulk does.)
    let first = (FIRST_PASSAGE / SAMPLE) as usize + 1;
    for k in 0..gauges - 1 {
        let mean =
            |r: &Run| r.gauges[..first].iter().map(|g| g[k] as f64).sum::<f64>() / first as f64;
        let (ms, mm) = (mean(&sph), mean(&mixed));
        let (mut diff, mut wave) = (0.0f64, 0.0f64);
        for i in 0..first {
            let (a, b) = (sph.gauges[i][k] as f64 - ms, mixed.gauges[i][k] as f64 - mm);
            diff += (a - b).powi(2);
            wave += a * a;
        }
        let ratio = (diff / wave).sqrt();
        println!(
            "gauge {k}, t ≤ {FIRST_PASSAGE} s: mean level sph {:.2} mm, mixed {:.2} mm; RMS wave \
             {:.2} mm, RMS mixed − sph {:.2} mm ({:.0} %)",
            ms * 1e3,
            mm * 1e3,
            (wave / first as f64).sqrt() * 1e3,
            (diff / first as f64).sqrt() * 1e3,
            ratio * 100.0
        );
        assert!(
            ratio < 0.25,
            "gauge {k}: the mixed surface differs from the pure-SPH one by {:.0} % of the wave",
            ratio * 100.0
        );
    }
}
