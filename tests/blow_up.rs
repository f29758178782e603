//! A step that blows up is caught and reported with the step, the particle, its set and
//! class and the quantity; nothing non-finite reaches an observer.

mod common;

use macsph_solver::metrics::MemoryMetrics;
use macsph_solver::observe::{Frame, LogLevel, Observer};
use macsph_solver::run::{run, RunError, RunOptions};
use macsph_solver::sph::check::BlowUp;
use macsph_solver::world::World;

/// Records frames and log lines, asserting every frame is finite as it arrives.
#[derive(Default)]
struct Watcher {
    frames: usize,
    errors: Vec<String>,
    finished: bool,
}

impl Observer for Watcher {
    fn wants_frames(&self) -> bool {
        true
    }
    fn frame(&mut self, f: &Frame) -> anyhow::Result<()> {
        assert!(
            f.positions.iter().flatten().all(|c| c.is_finite()),
            "non-finite position written at step {}",
            f.step
        );
        self.frames += 1;
        Ok(())
    }
    fn log(&mut self, _step: u64, _time: f64, level: LogLevel, text: &str) {
        if level == LogLevel::Error {
            self.errors.push(text.to_string());
        }
    }
    fn finish(&mut self) -> anyhow::Result<()> {
        self.finished = true;
        Ok(())
    }
}

/// The hydrostatic tank after 20 healthy steps, its next step forced to 100 s: the free
/// surface's residual accelerations become absurd speeds.
fn about_to_blow_up() -> World {
    let mut world = common::world("hydrostatic.toml");
    for _ in 0..20 {
        world.step().expect("healthy steps");
    }
    world.set_next_dt(100.0);
    world
}

/// Runs `world` (at most 10 steps) to its blow-up.
fn run_to_blow_up(world: &mut World, observers: &mut [&mut dyn Observer]) -> BlowUp {
    let opts = RunOptions {
        steps: Some(10),
        until: Some(1e6),
        ..Default::default()
    };
    match run(world, observers, &opts) {
        Err(RunError::BlowUp(b)) => b,
        Err(e) => panic!("expected a blow-up, got {e}"),
        Ok(s) => panic!("expected a blow-up, the run ended after {} steps", s.steps),
    }
}

#[test]
fn an_absurd_dt_is_caught_and_reported() {
    let mut world = about_to_blow_up();
    let mut watcher = Watcher::default();
    let mut metrics = MemoryMetrics::default();
    let b = run_to_blow_up(&mut world, &mut [&mut watcher, &mut metrics]);
    assert_eq!(b.step, 20, "{b}");
    assert_eq!(b.sets, vec!["water".to_string()]);
    let msg = b.to_string();
    assert!(
        msg.contains("step 20")
            && msg.contains("particle")
            && msg.contains("set water")
            && msg.contains("class sph"),
        "{msg}"
    );
    assert!(
        ["displacement", "speed", "density", "position", "velocity"]
            .iter()
            .any(|q| msg.contains(q)),
        "{msg}"
    );
    // The recording side was told, finished, and never saw a NaN.
    assert!(watcher.finished && watcher.frames >= 1);
    assert_eq!(watcher.errors.len(), 1);
    assert!(watcher.errors[0].contains("blow-up"));
    assert!(metrics
        .rows
        .iter()
        .all(|r| r.values.iter().all(|v| v.is_finite())));
    assert!(
        metrics.rows.is_empty(),
        "the failed step must not produce a metrics row"
    );
}

#[test]
fn nan_velocity_is_named_as_such() {
    let mut world = common::world("hydrostatic.toml");
    world.step().expect("first step");
    let i = 123;
    world.particles_mut().v_half[i].x = f32::NAN;
    world.particles_mut().v[i].x = f32::NAN;
    let e = world.step().expect_err("NaN must be caught");
    assert!(
        e.quantity.contains("not finite") || e.quantity.contains("density"),
        "{e}"
    );
    assert_eq!(e.step, 1);
}

/// A recording of a run that blows up marks the particle the report names (`fluid/blow_up`) at
/// the position the last recorded frame has it, labelled with the step, the id and the
/// quantity, and logs the report.
#[test]
fn the_recording_marks_the_blown_up_particle_in_its_last_frame() {
    use macsph::stream::{self, decode_rrd, layout, StreamArgs};
    let mut world = about_to_blow_up();
    let rrd = std::env::temp_dir().join(format!("macsph-blow-up-{}.rrd", std::process::id()));
    let args = StreamArgs {
        save: Some(rrd.clone()),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().expect("an observer");
    let b = run_to_blow_up(&mut world, &mut [obs.as_mut()]);
    let s = decode_rrd(&rrd).unwrap();
    let _ = std::fs::remove_file(&rrd);

    let marker = s.entity(layout::BLOW_UP).expect("no fluid/blow_up entity");
    let rows: Vec<_> = marker.rows.iter().filter(|r| !r.is_static).collect();
    assert_eq!(rows.len(), 1, "{marker:?}");
    let m = rows[0];
    assert_eq!(m.times["step"], b.step as i64);
    assert_eq!(m.positions.len(), 1);
    assert_eq!(m.numbers["id"], vec![b.particle as f64]);
    let label = m.texts.join(" ");
    assert!(
        label.contains(&format!("step {}", b.step))
            && label.contains(&format!("particle {}", b.particle))
            && label.contains(&b.quantity),
        "label {label:?} for {b}"
    );

    // The last frame of the particle's class holds it where the marker is.
    let cloud = s
        .entity(&layout::class_path(b.class))
        .expect("the particle's class cloud");
    let last = cloud
        .rows
        .iter()
        .filter(|r| !r.is_static && r.numbers.contains_key("id"))
        .max_by_key(|r| r.times["step"])
        .expect("a frame");
    assert!(last.times["step"] <= m.times["step"]);
    let k = last.numbers["id"]
        .iter()
        .position(|&id| id == b.particle as f64)
        .unwrap_or_else(|| panic!("particle {} not in the last frame", b.particle));
    assert_eq!(m.positions[0], last.positions[k]);
    // No other point of that frame is where the marker is: it names one particle.
    assert_eq!(
        last.positions
            .iter()
            .filter(|&&p| p == m.positions[0])
            .count(),
        1
    );
    assert!(
        s.entity(layout::LOG)
            .unwrap()
            .texts()
            .iter()
            .any(|t| t.contains("blow-up") && t.contains(&format!("particle {}", b.particle))),
        "no report in the log"
    );
}
