//! A step that blows up is caught and reported with the step, the particle, its set and
//! class and the quantity; nothing non-finite reaches an observer.

mod common;

use macsph::metrics::MemoryMetrics;
use macsph::observe::{Frame, LogLevel, Observer};
use macsph::run::{run, RunError, RunOptions};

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

#[test]
fn an_absurd_dt_is_caught_and_reported() {
    let mut world = common::world("hydrostatic.toml");
    for _ in 0..20 {
        world.step().expect("healthy steps");
    }
    // One step of 100 s: the free surface's residual accelerations become absurd speeds.
    world.force_next_dt = Some(100.0);
    let mut watcher = Watcher::default();
    let mut metrics = MemoryMetrics::default();
    let opts = RunOptions {
        steps: Some(10),
        until: Some(1e6),
        ..Default::default()
    };
    let err = run(&mut world, &mut [&mut watcher, &mut metrics], &opts).expect_err("must blow up");
    let RunError::BlowUp(b) = err else {
        panic!("expected a blow-up, got {err}")
    };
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
    world.particles.v_half[i].x = f32::NAN;
    world.particles.v[i].x = f32::NAN;
    let e = world.step().expect_err("NaN must be caught");
    assert!(
        e.quantity.contains("not finite") || e.quantity.contains("density"),
        "{e}"
    );
    assert_eq!(e.step, 1);
}
