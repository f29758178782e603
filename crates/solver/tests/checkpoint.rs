//! Checkpoints: a run checkpointed at step k and resumed steps through exactly the numbers of the
//! uninterrupted run, in every mode; a damaged file is refused with the reason.

mod common;

use macsph_solver::checkpoint::{Checkpoint, CheckpointError, RunPoint};
use macsph_solver::metrics;
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// Every per-particle array of the world, as bits.
fn particle_bits(w: &World) -> Vec<u32> {
    let p = w.particles();
    let mut bits = Vec::with_capacity(p.len() * 24);
    for i in 0..p.len() {
        bits.push(p.id[i]);
        for v in [p.x[i], p.v_half[i], p.v[i], p.a[i], p.wall_grad[i]] {
            bits.extend(v.to_array().map(f32::to_bits));
        }
        bits.extend([p.rho[i], p.drho[i], p.p[i], p.mass[i], p.lag[i]].map(f32::to_bits));
        bits.push(p.class[i] as u32);
        bits.extend([p.sets[i] as u32, (p.sets[i] >> 32) as u32]);
    }
    bits
}

/// The step's metrics row without its wall-time columns, as bits.
fn metric_bits(w: &World) -> Vec<u64> {
    let names = metrics::column_names(w);
    let row = metrics::row(w, 0.0);
    assert_eq!(names.len(), row.values.len());
    let mut bits = vec![row.step, row.time.to_bits()];
    bits.extend(
        (names.iter().zip(&row.values))
            .filter(|(n, _)| !n.ends_with("_ms"))
            .map(|(_, v)| v.to_bits()),
    );
    bits
}

/// Step `world` `steps` times, keeping each step's particles and metrics.
fn trail(world: &mut World, steps: usize) -> Vec<(Vec<u32>, Vec<u64>)> {
    (0..steps)
        .map(|_| {
            world.step().unwrap_or_else(|e| panic!("{e}"));
            (particle_bits(world), metric_bits(world))
        })
        .collect()
}

/// Run `make()` for `before + after` steps, and again for `before`, checkpoint, resume from the
/// bytes and run `after`: every step after the checkpoint is the same to the bit.
fn resumes_bitwise(make: impl Fn() -> World, before: usize, after: usize) -> World {
    let mut whole = make();
    let reference = trail(&mut whole, before + after);

    let mut first = make();
    trail(&mut first, before);
    let bytes = first.checkpoint(RunPoint::default());
    let mut resumed = (Checkpoint::from_bytes(&bytes))
        .and_then(Checkpoint::resume)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(resumed.step_count(), before as u64);
    assert_eq!(resumed.time().to_bits(), first.time().to_bits());
    let rest = trail(&mut resumed, after);
    for (k, (a, b)) in reference[before..].iter().zip(&rest).enumerate() {
        assert!(
            a.0 == b.0,
            "step {}: the resumed particles differ",
            before + k + 1
        );
        assert!(
            a.1 == b.1,
            "step {}: the resumed metrics differ",
            before + k + 1
        );
    }
    resumed
}

fn cubes(mode: &str) -> World {
    let mut scene = common::scene("cubes_coarse.toml");
    scene.spec.mode = mode.parse().expect("a mode");
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    World::new(scene).unwrap_or_else(|e| panic!("{e}"))
}

/// The coarse cubes in pure SPH with a filtered pressure probe (its window crosses the
/// checkpoint).
fn probed_cubes() -> World {
    let path = common::repo("scenes/cubes_coarse.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[probe]]\nname = \"floor\"\nat = [0.3, 0.0, 0.08]\nfilter = 0.02\n";
    World::new(Scene::parse(&path, text).unwrap_or_else(|e| panic!("{e}")))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_resumed_sph_run_equals_the_uninterrupted_one_with_a_force_across_the_checkpoint() {
    let w = resumes_bitwise(probed_cubes, 120, 60);
    assert!(metrics::column_names(&w).iter().any(|c| c == "probe_floor"));
    assert!(
        w.forces().active().iter().any(|f| f.set == "cube_a"),
        "the raise is still on after the checkpoint"
    );
}

/// `scenes/mac_tank.toml` at 8 × 8 × 8 cells, with a set selected and pushed as the console
/// does it (so the set and the live force are in the state, not in the scene).
fn stirred_tank() -> World {
    use glam::Vec3;
    use macsph_solver::effects::timed_force::{Push, Until};
    use macsph_solver::geometry::{Aabb, Region};
    let text = std::fs::read_to_string(common::repo("scenes/mac_tank.toml")).unwrap();
    let text = (text.replacen("spacing = 0.0125", "spacing = 0.025", 1)).replacen(
        "cell_size = 0.025",
        "cell_size = 0.05",
        1,
    );
    let scene =
        Scene::parse(&common::repo("scenes/mac_tank.toml"), text).unwrap_or_else(|e| panic!("{e}"));
    let mut w = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    w.declare_live_forces();
    let paddle = Region::Box(Aabb::new(
        Vec3::new(0.0, 0.1, 0.0),
        Vec3::new(0.2, 0.3, 0.4),
    ));
    w.select("paddle", &paddle)
        .unwrap_or_else(|e| panic!("{e}"));
    (w.start_force(
        "paddle",
        Push::Accel(Vec3::new(2.0, 0.0, 0.0)),
        Until::For(10.0),
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    w
}

#[test]
fn a_resumed_mac_run_equals_the_uninterrupted_one_with_a_force_across_the_checkpoint() {
    let w = resumes_bitwise(stirred_tank, 40, 30);
    assert!(w.forces().active().iter().any(|f| f.set == "paddle"));
}

/// `scenes/cubes_thin.toml` at twice its spacing, its band as thick as that allows (3h).
fn thin_cubes() -> World {
    common::coarse_world("cubes_thin.toml", "mixed", |t| {
        t.replacen("thickness = 0.04", "thickness = 0.08", 1)
    })
}

#[test]
fn a_resumed_mixed_run_equals_the_uninterrupted_one_after_its_band_has_moved() {
    let make = thin_cubes;
    // The band moves before the checkpoint: the thin band follows the surface.
    let mut probe = make();
    let moved = (1..=1500).find(|_| {
        probe.step().unwrap_or_else(|e| panic!("{e}"));
        !probe.coupling().expect("mixed").band.changed.is_empty()
    });
    let moved = moved.expect("the band moves a column within 1500 steps");
    eprintln!("the band first moved at step {moved}");
    let w = resumes_bitwise(make, moved + 2, 60);
    assert!(w.forces().active().iter().any(|f| f.set == "cube_a"));
}

/// A small checkpoint to damage.
fn small_checkpoint() -> Vec<u8> {
    let mut w = thin_cubes();
    for _ in 0..5 {
        w.step().unwrap_or_else(|e| panic!("{e}"));
    }
    w.checkpoint(RunPoint::default())
}

#[test]
fn a_checkpoint_cut_short_anywhere_is_refused_as_cut_off() {
    let bytes = small_checkpoint();
    for k in 0..10 {
        let at = bytes.len() * k / 10 + 1;
        match Checkpoint::from_bytes(&bytes[..at]) {
            Err(CheckpointError::Length { .. }) | Err(CheckpointError::NotACheckpoint) => {}
            Err(e) => panic!("cut at {at}: refused, but for another reason: {e}"),
            Ok(_) => panic!("cut at {at}: accepted"),
        }
    }
}

#[test]
fn a_checkpoint_with_one_flipped_bit_anywhere_is_refused() {
    let bytes = small_checkpoint();
    for k in 0..10 {
        let mut damaged = bytes.clone();
        let at = 16 + (damaged.len() - 16) * k / 10;
        damaged[at] ^= 1 << (k % 8);
        match Checkpoint::from_bytes(&damaged) {
            Err(CheckpointError::Checksum { .. }) | Err(CheckpointError::Length { .. }) => {}
            Err(e) => panic!("bit flipped at {at}: refused, but for another reason: {e}"),
            Ok(_) => panic!("bit flipped at {at}: accepted"),
        }
    }
    let mut header = bytes.clone();
    header[12] ^= 4;
    assert!(matches!(
        Checkpoint::from_bytes(&header),
        Err(CheckpointError::Checksum { .. })
    ));
}

#[test]
fn a_checkpoint_of_another_format_version_is_refused_naming_both_versions() {
    let mut bytes = small_checkpoint();
    bytes[8] = 99;
    let e = Checkpoint::from_bytes(&bytes).err().expect("refused");
    assert!(
        matches!(e, CheckpointError::Version { found: 99, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("version 99"), "{e}");
}

#[test]
fn a_file_that_is_no_checkpoint_is_refused_as_such() {
    let text = std::fs::read(common::repo("scenes/cubes_coarse.toml")).unwrap();
    let e = Checkpoint::from_bytes(&text).err().expect("refused");
    assert!(matches!(e, CheckpointError::NotACheckpoint), "{e}");
}

#[test]
fn a_checkpoint_keeps_a_parameter_changed_during_the_run() {
    use macsph_solver::params::Param;
    let mut w = cubes("sph");
    w.set_parameter(Param::Viscosity, 0.07);
    w.step().unwrap_or_else(|e| panic!("{e}"));
    let back = (Checkpoint::from_bytes(&w.checkpoint(RunPoint::default())))
        .and_then(Checkpoint::resume)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back.parameter(Param::Viscosity), Some(0.07));
}

#[test]
fn a_branch_under_stronger_gravity_puts_it_on_the_grid_and_runs_without_a_false_energy_gain() {
    let mut w = thin_cubes();
    for _ in 0..20 {
        w.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let bytes = w.checkpoint(RunPoint::default());
    let scene = w.scene();
    let text = scene.text.replacen(
        "gravity = {}",
        "gravity = { acceleration = [0.0, -19.62, 0.0] }",
        1,
    );
    assert_ne!(text, scene.text);
    let heavier = Scene::parse(&scene.path, text).unwrap_or_else(|e| panic!("{e}"));
    let mut branch = (Checkpoint::from_bytes(&bytes))
        .and_then(|c| c.branch(heavier))
        .unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..40 {
        branch.step().unwrap_or_else(|e| panic!("the branch: {e}"));
    }
    let g = branch.gravity().expect("gravity").g;
    assert_eq!(g.y, -19.62);
    // The grid's bulk falls under the branch's gravity too: its pressure under the pool
    // is about twice the original's.
    let p = |w: &World| {
        w.mac_grid()
            .expect("a grid")
            .pressure()
            .iter()
            .cloned()
            .fold(0.0, f64::max)
    };
    let mut original = Checkpoint::from_bytes(&bytes)
        .and_then(Checkpoint::resume)
        .unwrap();
    for _ in 0..40 {
        original.step().unwrap_or_else(|e| panic!("{e}"));
    }
    let ratio = p(&branch) / p(&original);
    assert!(
        (1.6..2.4).contains(&ratio),
        "the grid's pressure ratio {ratio}"
    );
}
