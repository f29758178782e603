//! The hard cases' run and its checks, shared by the quick tier (`tests/hard_cases.rs`: each
//! case's violent phase) and the long tier (`crates/validation/tests/hard_cases.rs`: every case
//! for its whole run). After every step of a run:
//! - every position, velocity, density and pressure is finite;
//! - no fluid particle is outside the container or inside a solid;
//! - the maximum density error (SPH-treated particles) stays below `density_bound`;
//! - kinetic plus potential energy never exceeds its start plus the work of the applied
//!   forces (`World::scripted_work`), beyond a slack of `ENERGY_SLACK` of the case's energy
//!   scale (leap-frog's whole-step kinetic energy is an estimate, `v^{n+1/2} + ½dt·a^n`, and
//!   wobbles at O(dt²) around the conserved one). The potential energy is gravity's plus the
//!   elastic energy of compression (`Tait::elastic_energy`): a weakly compressible liquid
//!   starts compressed by its own weight and gives that energy back as it expands;
//! - the total mass and the particle count are unchanged.
//!
//! No case sets `dt`: where a case needs a smaller step the adaptive step finds it. Each run
//! prints one row of the table in docs/validation.md.

use std::time::Instant;

use macsph_solver::particles::ParticleClass;
use macsph_solver::scene::Mode;
use macsph_solver::world::World;

/// Allowed excess of `E_kin + E_pot` over `E_0 + W`, as a fraction of the energy scale
/// `E_kin,0 + (E_pot,0 − E_pot,floor) + max |W|` (all the mechanical energy the run has).
pub const ENERGY_SLACK: f64 = 1e-3;

/// The density-error bound after a step: three times the water-hammer compression
/// `Δρ/ρ0 ≈ v/c0` of the fastest flow seen so far in the run (linear acoustics gives at most
/// `√3·v/c0` for a flow stopped in a corner of three walls; the rest is for a sheet squeezed
/// into a corner), plus 5 % for the continuity density of single particles in splashes and
/// thin sheets. One rule for every case. The speed is the run's own: a sheet focused in a
/// corner leaves it several times faster than it came (in `corner_jet.toml` a 4 m/s sheet
/// climbs the box face and hits the lid at 18 m/s), which an estimate from the scene misses.
/// A speed that runs away is caught by the energy budget, not by this bound.
pub fn density_bound(c0: f32, fastest: f32) -> f64 {
    3.0 * fastest as f64 / c0 as f64 + 0.05
}

/// How long a case runs.
pub enum Span {
    Until(f64),
    Steps(u64),
}

/// What a case measured over its whole run.
#[derive(Debug)]
pub struct Report {
    pub steps: u64,
    pub max_density_error: f64,
    /// Largest `(E − E_0 − W)/scale` seen (the asserted quantity).
    pub max_energy_excess: f64,
    /// `(E − E_0 − W)/scale` at the end (negative: dissipated).
    pub final_energy_drift: f64,
    pub ms_per_step: f64,
    pub min_dt: f32,
    pub max_wall_corrections: usize,
}

/// Gravity's potential energy plus the elastic energy of compression, J.
pub fn potential(world: &World) -> f64 {
    let p = world.particles();
    let elastic: f64 = (0..p.len())
        .map(|i| p.mass[i] as f64 * world.tait().elastic_energy(p.rho[i]))
        .sum();
    world.potential_energy() + elastic
}

/// `Σ m g·(x − floor)` as the potential energy at the floor: the energy origin of the scale.
pub fn floor_potential(world: &World) -> f64 {
    let g = world.gravity().map_or(0.0, |g| -g.g.y as f64);
    let floor = world.walls().container.min.y as f64;
    world.total_mass() * g * floor
}

pub fn check_finite(world: &World, context: &str) {
    let p = world.particles();
    for i in 0..p.len() {
        assert!(
            p.x[i].is_finite()
                && p.v[i].is_finite()
                && p.v_half[i].is_finite()
                && p.rho[i].is_finite()
                && p.p[i].is_finite(),
            "{context}: particle {} has a non-finite value: x {:?} v {:?} rho {} p {}",
            p.id[i],
            p.x[i],
            p.v[i],
            p.rho[i],
            p.p[i]
        );
    }
}

/// Run `scene` (in its own mode, or `mode`), asserting the invariants after every step;
/// `per_step` sees the world after each step.
pub fn run_case(
    name: &str,
    mode: Option<Mode>,
    span: Span,
    mut per_step: impl FnMut(&World),
) -> Report {
    let mut scene = super::scene(&format!("hard/{name}"));
    if let Some(m) = mode {
        scene.spec.mode = m;
        scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    }
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let n0 = world.len();
    let mass0 = world.total_mass();
    let e0 = world.kinetic_energy() + potential(&world);
    let e_floor = floor_potential(&world);
    let scale0 = world.kinetic_energy() + (potential(&world) - e_floor);
    let (until, max_steps) = match span {
        Span::Until(t) => (t, u64::MAX),
        Span::Steps(n) => (f64::INFINITY, n),
    };
    let mut report = Report {
        steps: 0,
        max_density_error: 0.0,
        max_energy_excess: f64::NEG_INFINITY,
        final_energy_drift: 0.0,
        ms_per_step: 0.0,
        min_dt: f32::INFINITY,
        max_wall_corrections: 0,
    };
    let mut max_work: f64 = 0.0;
    let mut fastest = world.max_speed();
    let mut step_seconds = 0.0;
    while world.time() < until && report.steps < max_steps {
        let t0 = Instant::now();
        world
            .step()
            .unwrap_or_else(|e| panic!("{name}: {e} (after {} steps)", report.steps));
        step_seconds += t0.elapsed().as_secs_f64();
        report.steps += 1;
        let context = format!(
            "{name} step {} (t = {:.4} s)",
            world.step_count(),
            world.time()
        );

        check_finite(&world, &context);
        super::assert_contained(&world, &context);

        fastest = fastest.max(world.max_speed());
        let bound = density_bound(world.params().c0, fastest);
        let (max_err, _) = world.density_error();
        assert!(
            max_err <= bound,
            "{context}: density error {max_err:.4} above {bound:.4} (fastest flow so far \
             {fastest:.2} m/s)"
        );
        report.max_density_error = report.max_density_error.max(max_err);

        let w = world.scripted_work();
        max_work = max_work.max(w.abs());
        let scale = scale0 + max_work;
        let excess = (world.kinetic_energy() + potential(&world) - e0 - w) / scale;
        assert!(
            excess <= ENERGY_SLACK,
            "{context}: E_kin + E_pot exceeds its start plus the forces' work ({w:.4} J) by \
             {:.3} % of the energy scale {scale:.4} J",
            100.0 * excess
        );
        report.max_energy_excess = report.max_energy_excess.max(excess);
        report.final_energy_drift = excess;

        assert_eq!(world.len(), n0, "{context}: particle count changed");
        let mass = world.total_mass();
        assert!(
            ((mass - mass0) / mass0).abs() < 1e-12,
            "{context}: total mass {mass} kg, {mass0} kg at the start"
        );
        report.min_dt = report.min_dt.min(world.dt());
        report.max_wall_corrections = report.max_wall_corrections.max(world.wall_corrections());
        per_step(&world);
    }
    report.ms_per_step = 1e3 * step_seconds / report.steps.max(1) as f64;
    eprintln!(
        "| {name} ({}) | {} | {} | {:.2} % (bound {:.0} %) | {:+.3} % / {:+.3} % | {:.2} ms | \
         {:.2e} s | {:.1} m/s | {} |",
        world.mode().name(),
        n0,
        report.steps,
        100.0 * report.max_density_error,
        100.0 * density_bound(world.params().c0, fastest),
        100.0 * report.max_energy_excess,
        100.0 * report.final_energy_drift,
        report.ms_per_step,
        report.min_dt,
        fastest,
        report.max_wall_corrections
    );
    report
}

/// What `mixed_splash.toml` did (stable, as every case): how deep the drop's particles went, how
/// high the initial MAC markers rose, the interface's MIXA/MIXB boundary `l − 2h` (metres), the
/// most columns released at once and how many of the drop's particles ever were MAC markers.
pub struct Splash {
    pub deepest_drop: f32,
    pub highest_marker: f32,
    pub mixa_mixb: f32,
    pub released: usize,
    pub drop_markers: usize,
}

/// `mixed_splash.toml` to `until`, seconds.
pub fn mixed_splash(until: f64) -> Splash {
    let world = World::new(super::scene("hard/mixed_splash.toml")).unwrap();
    let layers = world.layers().expect("mixed layers");
    // Initial roles by stable id.
    let mut was_mac = vec![false; world.len()];
    let mut in_drop = vec![false; world.len()];
    for i in 0..world.len() {
        let id = world.particles().id[i] as usize;
        was_mac[id] = world.particles().class[i] == ParticleClass::Mac;
        in_drop[id] = world.particles().sets[i] & 0b10 != 0;
    }
    let mut marked = vec![false; world.len()];
    let mut s = Splash {
        deepest_drop: f32::INFINITY,
        highest_marker: f32::NEG_INFINITY,
        mixa_mixb: layers.mixa_mixb,
        released: 0,
        drop_markers: 0,
    };
    run_case("mixed_splash.toml", None, Span::Until(until), |w| {
        let p = w.particles();
        for i in 0..p.len() {
            let id = p.id[i] as usize;
            if in_drop[id] {
                s.deepest_drop = s.deepest_drop.min(p.x[i].y);
                marked[id] |= p.class[i] == ParticleClass::Mac;
            }
            if was_mac[id] {
                s.highest_marker = s.highest_marker.max(p.x[i].y);
            }
        }
        s.released = s
            .released
            .max(w.coupling().unwrap().band.released_columns());
    });
    s.drop_markers = marked.iter().filter(|&&m| m).count();
    eprintln!(
        "mixed splash: drop down to {} m, markers up to {} m, MIXA/MIXB at {} m, {} columns \
         released, {} drop particles were markers",
        s.deepest_drop, s.highest_marker, s.mixa_mixb, s.released, s.drop_markers
    );
    s
}

/// The splash to `until` hands its crater's columns to SPH and no drop particle to the grid.
pub fn assert_the_splash_keeps_its_drop_in_sph(until: f64) {
    let s = mixed_splash(until);
    assert!(s.released > 0, "no column released under the crater");
    assert_eq!(s.drop_markers, 0, "the grid took drop particles as markers");
}

/// What a collapsing column in mixed mode did (stable, as every case): the most columns it
/// released at once, and the fewest SPH-treated particles at a step after 0.3 s (when the surge
/// has crossed the tank) against all of them.
pub struct Collapse {
    pub released: usize,
    pub fewest_treated: usize,
    pub particles: usize,
}

/// The collapsing column `name` to `until`, seconds.
pub fn mixed_collapse(name: &str, until: f64) -> Collapse {
    let mut r = Collapse {
        released: 0,
        fewest_treated: usize::MAX,
        particles: 0,
    };
    run_case(name, None, Span::Until(until), |w| {
        let c = w.coupling().expect("a mixed run");
        r.released = r.released.max(c.band.released_columns());
        r.particles = w.len();
        if w.time() > 0.3 {
            let n = w.class_counts();
            r.fewest_treated = r.fewest_treated.min(n[0] + n[1]);
        }
    });
    r
}

/// The grid hands the whole surge to SPH: from 0.3 s to `until` every particle is SPH-treated.
pub fn assert_the_surge_is_sph(name: &str, until: f64) {
    assert!(until > 0.3, "the surge is read after 0.3 s");
    let r = mixed_collapse(name, until);
    assert!(r.released > 0, "{name}: no column released");
    assert_eq!(
        r.fewest_treated, r.particles,
        "{name}: the moving liquid stays with SPH after 0.3 s"
    );
}

/// The force of `force_50g.toml` does work on its set, to `until`.
pub fn assert_the_force_works(until: f64) {
    let mut worked = false;
    run_case("force_50g.toml", None, Span::Until(until), |w| {
        worked |= w.scripted_work() > 0.0;
    });
    assert!(worked, "the force did work on the set");
}

/// The two halves of `tear_apart.toml` part by `until`: no particle is left in a band a kernel
/// support wide round the middle.
pub fn assert_the_halves_part(until: f64) {
    let mut parted = false;
    run_case("tear_apart.toml", None, Span::Until(until), |w| {
        let mid = 0.25;
        parted |= w.time() > 0.1
            && w.particles()
                .x
                .iter()
                .all(|x| (x.x - mid).abs() > w.kernel().support);
    });
    assert!(parted, "the two halves separate");
}

/// The thin band's crater in `mixed_splash_thin.toml` drives some column's band down by `until`.
pub fn assert_the_crater_drives_the_thin_band_down(until: f64) {
    let mut dropped = 0;
    run_case("mixed_splash_thin.toml", None, Span::Until(until), |w| {
        let c = w.coupling().expect("a mixed run");
        dropped = dropped.max(c.band.deepest());
    });
    assert!(dropped > 0, "the crater drove no column's band down");
}

/// `low_sound_speed.toml` sits at the validator's floor (1 % lower is refused) and runs to
/// `until`.
pub fn assert_the_lowest_sound_speed_runs(until: f64) {
    let mut scene = super::scene("hard/low_sound_speed.toml");
    scene.spec.fluid.speed_of_sound = Some(0.99 * scene.spec.fluid.c0());
    let e = scene
        .revalidate()
        .expect_err("c0 must be the lowest the validator allows");
    assert_eq!(e.field, "fluid.speed_of_sound", "{e}");
    run_case("low_sound_speed.toml", None, Span::Until(until), |_| {});
}

/// `drop_long.toml` in mixed mode for `steps` steps.
pub fn assert_the_long_drop_runs(steps: u64) {
    let r = run_case(
        "drop_long.toml",
        Some(Mode::Mixed),
        Span::Steps(steps),
        |_| {},
    );
    assert_eq!(r.steps, steps);
}
