//! The paper's two scenes in mixed mode for 2 s of simulated time: no NaN, no escaped particle,
//! particle count and total mass unchanged, kinetic plus potential energy never above its start
//! (with the elastic energy the compressed liquid holds at the start) plus the work of the
//! scripted forces, and no velocity jump when a particle changes class.
//!
//! The bundled scenes (71 724 and 68 400 particles) cost about 40 ms per step and need 23 000
//! steps for 2 s, a quarter of an hour each on two cores. So the tests run the same scenes at
//! twice the particle spacing (8× fewer particles, steps twice as long: about 9 000 particles),
//! with the MAC cell at 0.025 m: about two minutes each on a quiet machine. The coarse runs hold
//! the whole story: the drop's impact at 0.16 s, its crater, jet and waves; the cubes raised,
//! held, dropped at 0.65 s and splashing back at about 0.9 s. The full-resolution scenes are exercised
//! by `benches/mixed_vs_sph.rs`.

mod common;

use glam::Vec3;
use macsph::particles::ParticleClass;
use macsph::world::World;

/// The bundled scene at spacing 0.02 m in mixed mode.
fn coarse(name: &str) -> World {
    common::coarse_world(name, "mixed", |text| text)
}

/// Per-id snapshot of the state at the start of a step.
struct Snapshot {
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    class: Vec<ParticleClass>,
}

impl Snapshot {
    fn take(world: &World, s: &mut Snapshot) {
        let p = world.particles();
        for i in 0..p.len() {
            let id = p.id[i] as usize;
            s.x[id] = p.x[i];
            s.v[id] = p.v[i];
            s.class[id] = p.class[i];
        }
    }
}

struct Outcome {
    transitions: usize,
    worst_jump_ratio: f32,
    energy_margin: f64,
    total_margin: f64,
}

/// Run `world` to `until`, checking every step.
fn run(mut world: World, until: f64) -> Outcome {
    let n0 = world.len();
    let mass0 = world.total_mass();
    let e0 = world.kinetic_energy() + world.potential_energy();
    let el0 = world.elastic_energy();
    let g = world.gravity().map_or(0.0, |g| g.g.length());
    let counts = world.class_counts();
    println!(
        "{}: {} particles, classes at start {:?} ({} SPH-treated), layers {:?}",
        world.scene().name,
        n0,
        counts,
        counts[0] + counts[1],
        world.layers()
    );
    assert!(
        counts.iter().all(|&c| c > 0),
        "every class present: {counts:?}"
    );
    let mut snap = Snapshot {
        x: vec![Vec3::ZERO; n0],
        v: vec![Vec3::ZERO; n0],
        class: vec![ParticleClass::Sph; n0],
    };
    let support2 = world.kernel().support2;
    let mut out = Outcome {
        transitions: 0,
        worst_jump_ratio: 0.0,
        energy_margin: f64::INFINITY,
        total_margin: f64::INFINITY,
    };
    let t0 = std::time::Instant::now();
    let mut next_report = 0.25;
    while world.time() < until {
        Snapshot::take(&world, &mut snap);
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let dt = world.dt();
        let p = world.particles();
        // Class changes: the speed changes by less than dt·g plus the spread of the neighbours'
        // velocities (the largest |v_j − v_i| within 2h at the start of the step).
        let grid = world.neighbour_grid();
        for i in 0..p.len() {
            let id = p.id[i] as usize;
            if p.class[i] == snap.class[id] {
                continue;
            }
            out.transitions += 1;
            let (xi, vi) = (snap.x[id], snap.v[id]);
            let mut spread = 0.0f32;
            grid.for_each_candidate(xi, |j| {
                let jd = p.id[j as usize] as usize;
                if (snap.x[jd] - xi).length_squared() < support2 {
                    spread = spread.max((snap.v[jd] - vi).length());
                }
            });
            let jump = (p.v[i].length() - vi.length()).abs();
            let bound = dt * g + spread;
            out.worst_jump_ratio = out.worst_jump_ratio.max(jump / bound.max(1e-12));
            assert!(
                jump <= bound,
                "step {}: particle {id} went {:?} → {:?} and its speed changed by {jump} m/s \
                 (bound dt·g + neighbour spread = {bound} m/s)",
                world.step_count(),
                snap.class[id],
                p.class[i]
            );
        }
        // Energy: never above the start plus the scripted work. The start counts the elastic
        // energy the compressed liquid holds (a weakly compressible liquid at rest gives some of
        // it back as it settles, before anything else happens).
        let e = world.kinetic_energy() + world.potential_energy();
        let margin = e0 + el0 + world.scripted_work() - e;
        out.energy_margin = out.energy_margin.min(margin);
        out.total_margin = out
            .total_margin
            .min(e0 + el0 + world.scripted_work() - e - world.elastic_energy());
        assert!(
            margin >= 0.0,
            "t = {:.4} s: KE + PE = {e:.6} J above its start {e0:.6} J plus the elastic energy {el0:.6} J and the scripted work {:.6} J",
            world.time(),
            world.scripted_work()
        );
        if world.time() >= next_report {
            next_report += 0.25;
            println!(
                "  t = {:.2} s: KE {:.4} J, PE − PE0 {:+.4} J, scripted work {:.4} J, margin {:.4} J, classes {:?}, max speed {:.3} m/s, {:.0} s",
                world.time(),
                world.kinetic_energy(),
                e - e0 - world.kinetic_energy(),
                world.scripted_work(),
                margin,
                world.class_counts(),
                world.max_speed(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let p = world.particles();
    assert_eq!(world.len(), n0, "particle count changed");
    assert_eq!(world.total_mass(), mass0, "total mass changed");
    for i in 0..p.len() {
        assert!(
            p.x[i].is_finite() && p.v[i].is_finite() && p.rho[i].is_finite() && p.p[i].is_finite(),
            "particle {} is not finite",
            p.id[i]
        );
        assert!(
            world.walls().is_fluid(p.x[i]),
            "particle {} escaped to {:?}",
            p.id[i],
            p.x[i]
        );
    }
    println!(
        "{}: {} steps to t = {:.3} s in {:.1} s; {} class changes, worst speed jump {:.3} of its \
         bound; smallest energy margin {:.4} J of E0 = {e0:.3} J (+ {el0:.4} J elastic); with the \
         elastic energy counted at every step, {:.4} J",
        world.scene().name,
        world.step_count(),
        world.time(),
        t0.elapsed().as_secs_f64(),
        out.transitions,
        out.worst_jump_ratio,
        out.energy_margin,
        out.total_margin
    );
    out
}

/// The drop falling into the pool, coarsened (see the module), mixed mode, 2 s.
#[test]
fn drop_runs_mixed() {
    let world = coarse("drop.toml");
    let out = run(world, 2.0);
    assert!(
        out.transitions > 100,
        "only {} class changes",
        out.transitions
    );
}

/// The two cubes raised, held and dropped, coarsened (see the module), mixed mode, 2 s; the
/// energy budget counts the work of the scripted forces.
#[test]
fn cubes_run_mixed() {
    let world = coarse("cubes.toml");
    let out = run(world, 2.0);
    assert!(
        out.transitions > 100,
        "only {} class changes",
        out.transitions
    );
}
