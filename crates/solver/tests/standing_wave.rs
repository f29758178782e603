//! The first sloshing mode of a closed tank against linear theory, `ω² = g·k·tanh(k·d)` with
//! `k = π/L` (Lamb 1932, §257), in pure SPH at two resolutions, and in mixed mode at four interface
//! depths beside pure SPH at 20 and 40 particles per depth.
//!
//! The tank is `scenes/standing_wave.toml`: quasi-2D, `L` = 0.4 m long, still depth 0.2 m,
//! four particles thick between free-slip walls that carry the liquid's pressure gradient along
//! themselves (the default `wall_pressure`). A uniform horizontal push of 0.5 m/s² for 0.1 s
//! rings it (amplitude about 4 % of the depth: linear), then it swings freely. Two gauges 0.02 m
//! from the end walls read the surface; `metrics::sloshing` fits the first mode to their
//! antisymmetric half and measures their symmetric half, which a standing wave of finite
//! amplitude has some of at second order: the mixed runs are held to pure SPH's, not to zero.

use std::sync::OnceLock;

use macsph_solver::metrics::sloshing::{Ringing, Schedule, Sloshing};
use macsph_solver::scene::{Mode, Scene};
use macsph_solver::validation::Setting;
use macsph_solver::world::World;

mod common;

/// Tank length, m (`scenes/standing_wave.toml`).
const LENGTH: f64 = 0.4;
const G: f64 = 9.81;
/// The push ends at 0.1 s; the fit starts a little later.
const FIT_FROM: f64 = 0.15;
/// Gauge sampling interval, s.
const SAMPLE: f64 = 0.005;

/// The bundled tank at `spacing` (four particles thick, `h` = 1.5 × spacing); in mixed mode the
/// SPH/MIXA limit `interface` under the surface, on a grid of cells twice the spacing.
fn tank(spacing: f64, mode: Mode, interface: f64) -> Scene {
    tank_with(spacing, mode, Setting::MixedDepth(interface as f32))
}

/// The bundled tank at `spacing`, in `mode`, its `[mixed]` table set by `band`.
fn tank_with(spacing: f64, mode: Mode, band: Setting) -> Scene {
    let path = common::repo("scenes/standing_wave.toml");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    for s in [
        Setting::Spacing(spacing as f32),
        Setting::CellSize(2.0 * spacing),
        Setting::Mode(mode),
        band,
    ] {
        s.apply(&mut scene.spec, Some(4));
    }
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    scene
}

/// Run the tank for `periods` linear periods and fit the gauges (the study's schedule).
fn ring(scene: Scene, periods: f64) -> Ringing {
    ring_watched(scene, periods, |_| {})
}

/// [`ring`], with `watch` called at every gauge sample.
fn ring_watched(scene: Scene, periods: f64, mut watch: impl FnMut(&World)) -> Ringing {
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let schedule = Schedule {
        fit_from: FIT_FROM,
        periods,
        sample: SAMPLE,
    };
    Sloshing::new(LENGTH, DEPTH, G)
        .ring(&mut world, &schedule, |w, t| {
            while w.time() < t - 1e-12 {
                w.step().map_err(|e| e.to_string())?;
            }
            watch(w);
            Ok(())
        })
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The first mode's period in linear theory, s.
fn linear_period() -> f64 {
    macsph_solver::metrics::sloshing::linear_period(LENGTH, DEPTH, G, 1)
}

/// Still depth of the tank, m: `k·d = π/2`.
const DEPTH: f64 = 0.2;

/// Pure SPH at 20 particles per depth (both tests compare with it).
fn pure_sph_fine() -> &'static Ringing {
    static RUN: OnceLock<Ringing> = OnceLock::new();
    RUN.get_or_init(|| ring(tank(0.01, Mode::Sph, 0.0), 2.0))
}

#[test]
fn pure_sph_rings_at_the_linear_period_and_closer_at_finer_spacing() {
    let coarse = ring(tank(0.02, Mode::Sph, 0.0), 2.0);
    let fine = pure_sph_fine();
    let (e10, e20) = (coarse.period_error(), fine.period_error());
    eprintln!(
        "linear period {:.4} s; 10 per depth {:.4} s ({:+.2} %), 20 per depth {:.4} s ({:+.2} %)",
        linear_period(),
        coarse.period,
        100.0 * e10,
        fine.period,
        100.0 * e20
    );
    assert!(fine.amplitude > 0.003, "the push rang the tank: {fine:?}");
    assert!(
        coarse.amplitude > 0.003,
        "the push rang the tank: {coarse:?}"
    );
    assert!(
        e20.abs() <= 0.02,
        "20 particles per depth: {:+.2} %",
        100.0 * e20
    );
    assert!(
        e20.abs() < e10.abs(),
        "finer is closer: {:+.2} % at 10 per depth, {:+.2} % at 20",
        100.0 * e10,
        100.0 * e20
    );
}

/// From the shallowest SPH/MIXA limit these resolutions can lay out (the nodes need `2h` of
/// liquid above them: 0.06 m under the surface at 20 particles per depth) to the deepest (the
/// MIXB band's foot at the floor), as fractions of the still depth.
const INTERFACES: [f64; 4] = [0.3, 0.4, 0.55, 0.7];

/// The mixed tank at `spacing` with the limit at each of [`INTERFACES`].
fn mixed_runs(spacing: f64) -> Vec<(f64, Ringing)> {
    INTERFACES
        .iter()
        .map(|&f| (f, ring(tank(spacing, Mode::Mixed, f * DEPTH), 2.0)))
        .collect()
}

/// The mixed tank at 20 particles per depth (two tests read it).
fn mixed_fine() -> &'static [(f64, Ringing)] {
    static RUNS: OnceLock<Vec<(f64, Ringing)>> = OnceLock::new();
    RUNS.get_or_init(|| mixed_runs(0.01))
}

/// Spacing at 40 particles per depth, m.
const FINER: f64 = DEPTH / 40.0;

/// `mixed` against `sph`, one line per interface depth; returns the largest period shift.
fn compare(label: &str, sph: &Ringing, mixed: &[(f64, Ringing)]) -> f64 {
    let mut worst = 0.0f64;
    for (fraction, m) in mixed {
        let shift = m.period / sph.period - 1.0;
        worst = worst.max(shift.abs());
        eprintln!(
            "{label}, interface at {fraction} of the depth: mixed {:.4} s against pure SPH \
             {:.4} s ({:+.2} %); asymmetry {:.2} % of the amplitude (pure SPH {:.2} %)",
            m.period,
            sph.period,
            100.0 * shift,
            100.0 * m.relative_asymmetry(),
            100.0 * sph.relative_asymmetry()
        );
    }
    worst
}

/// The bar of the coupling: at every interface depth the period within 1 % of pure SPH's and
/// the ends as much mirror images as pure SPH's (its asymmetry + 1 point of the amplitude).
fn assert_coupling_keeps_the_period(label: &str, sph: &Ringing, mixed: &[(f64, Ringing)]) {
    for (fraction, m) in mixed {
        let shift = m.period / sph.period - 1.0;
        assert!(m.amplitude > 0.003, "the push rang the tank: {m:?}");
        assert!(
            shift.abs() <= 0.01,
            "{label}, interface at {fraction} of the depth: the period moves {:+.2} %",
            100.0 * shift
        );
        assert!(
            m.relative_asymmetry() <= sph.relative_asymmetry() + 0.01,
            "{label}, interface at {fraction} of the depth: the ends stop mirroring each other \
             ({m:?} against {sph:?})"
        );
    }
}

#[test]
fn mixed_rings_within_three_percent_of_linear_theory_at_every_interface_depth() {
    for (fraction, mixed) in mixed_fine() {
        let e = mixed.period_error();
        eprintln!(
            "interface at {fraction} of the depth: mixed {:.4} s ({:+.2} % against linear \
             theory); asymmetry {:.2} % of the amplitude",
            mixed.period,
            100.0 * e,
            100.0 * mixed.relative_asymmetry()
        );
        assert!(mixed.amplitude > 0.003, "the push rang the tank: {mixed:?}");
        assert!(
            e.abs() <= 0.03,
            "interface at {fraction} of the depth: {:+.2} % against linear theory",
            100.0 * e
        );
    }
}

/// Pure SPH at 40 particles per depth (two tests compare with it).
fn pure_sph_finer() -> &'static Ringing {
    static RUN: OnceLock<Ringing> = OnceLock::new();
    RUN.get_or_init(|| ring(tank(FINER, Mode::Sph, 0.0), 2.0))
}

#[test]
fn the_coupling_keeps_the_pure_sph_period_at_40_per_depth_and_closer_than_at_20() {
    let sph40 = pure_sph_finer();
    let mixed40 = mixed_runs(FINER);
    let worst20 = compare("20 per depth", pure_sph_fine(), mixed_fine());
    let worst40 = compare("40 per depth", sph40, &mixed40);
    eprintln!(
        "largest period shift: {:.2} % at 20 per depth, {:.2} % at 40",
        100.0 * worst20,
        100.0 * worst40
    );
    assert_coupling_keeps_the_period("40 per depth", sph40, &mixed40);
    assert!(
        worst40 < worst20,
        "the coupling's period shift does not fall with the spacing: {:.2} % at 20 per depth, \
         {:.2} % at 40",
        100.0 * worst20,
        100.0 * worst40
    );
}

#[test]
fn the_coupling_keeps_the_pure_sph_period_at_20_per_depth() {
    let worst = compare("20 per depth", pure_sph_fine(), mixed_fine());
    eprintln!("largest period shift: {:.2} %", 100.0 * worst);
    assert_coupling_keeps_the_period("20 per depth", pure_sph_fine(), mixed_fine());
}

/// The thin band at 40 particles per depth (`h` = 0.0075 m, cells of 0.01 m): every column's limit
/// 0.025 m (3.3h) under its own surface, riding the standing wave's crests and troughs (two
/// waves travelling opposite ways) down to a grid under an eighth of the depth.
const THIN: f32 = 0.025;

#[test]
fn the_thin_band_keeps_the_pure_sph_period_and_rides_the_surface_within_a_cell() {
    let scene = tank_with(FINER, Mode::Mixed, Setting::Thickness(THIN));
    let cell = 2.0 * FINER as f32;
    let (mut gauges, mut lo, mut hi, mut samples) = (Vec::new(), 0.0f32, 0.0f32, 0);
    let thin = ring_watched(scene, 2.0, |w| {
        if gauges.is_empty() {
            gauges = common::column_gauges(w);
        }
        for off in common::thin_band_offsets(w, &gauges) {
            (lo, hi) = (lo.min(off), hi.max(off));
        }
        samples += 1;
    });
    let sph = pure_sph_finer();
    let thin = [(0.0, thin)];
    compare("40 per depth, thin band", sph, &thin);
    eprintln!(
        "thin band over {samples} samples: limit − (surface − {THIN} m) from {:.2} to {:.2} mm \
         (a cell: {:.0} mm)",
        1e3 * lo,
        1e3 * hi,
        1e3 * cell
    );
    assert!(samples > 200, "{samples} samples");
    assert!(
        lo >= -cell && hi <= cell,
        "a column's limit strays more than a cell from its surface less the thickness: \
         {lo} to {hi} m"
    );
    assert_coupling_keeps_the_period("40 per depth, thin band", sph, &thin);
}
