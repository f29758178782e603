//! A recording survives the ways a run can end early: a numerical blow-up leaves an `.rrd`
//! that decodes, with every frame before the failure, the report in its log and no NaN; and
//! Ctrl-C (SIGINT) on the command line finishes the `.rrd` with every frame written so far.

mod common;

use common::scene::tank;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use macsph::stream::{self, decode_rrd, layout, StreamArgs};
use macsph_solver::observe::Observer;
use macsph_solver::run::{run, RunError, RunOptions};

/// A quasi-2D dam break of about 800 particles.
fn scene() -> String {
    tank([0.4, 0.3, 0.04], 0.01)
        .sound(30.0)
        .block("column", [0.0, 0.0, 0.0], [0.1, 0.2, 0.04])
        .end(100.0)
        .gravity()
        .field("output", "fps = 200")
        .text()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-survives-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Frames the run loop emits for a run through the simulated `times` (the start first): one
/// whenever the time reaches the next output time, never two for one step.
fn expected_frames(times: &[f64], fps: f64) -> usize {
    let frame_dt = 1.0 / fps;
    let (mut next, mut frames) = (0.0, 0);
    for &t in times {
        if t + 1e-12 >= next {
            frames += 1;
            next += frame_dt;
            while next <= t {
                next += frame_dt;
            }
        }
    }
    frames
}

#[test]
fn a_blow_up_leaves_a_readable_recording_without_nan() {
    // 40 healthy steps, then one of 100 s forced by the test hook.
    let path = tmp("blow_up.rrd");
    let mut world = common::world_from(&scene());
    for _ in 0..40 {
        world.step().unwrap();
    }
    world.set_next_dt(100.0);
    let mut obs = stream::open(&StreamArgs {
        save: Some(path.clone()),
        ..StreamArgs::default()
    })
    .unwrap()
    .expect("an observer");
    let err = run(
        &mut world,
        &mut [obs.as_mut() as &mut dyn Observer],
        &RunOptions::default(),
    )
    .expect_err("the hook's dt must blow up");
    let RunError::BlowUp(b) = err else {
        panic!("expected a blow-up, got {err}")
    };
    assert_eq!(b.step, 40, "{b}");

    let s = decode_rrd(&path).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(s.has_footer, "the recording is finalised after a blow-up");
    // The run began at step 40: one frame of that state, and nothing of the failed step.
    let sph = s.entity("fluid/sph").expect("particles recorded");
    assert_eq!(sph.frames(layout::TIMELINE_STEP), 1);
    assert_eq!(
        sph.times[layout::TIMELINE_STEP]
            .iter()
            .copied()
            .collect::<Vec<_>>(),
        vec![40]
    );
    let log = s.entity("log").expect("a log");
    assert!(
        log.texts()
            .iter()
            .any(|t| t.contains("blow-up") && t.contains("step 40") && t.contains("column")),
        "{:?}",
        log.texts()
    );
    for (p, e) in &s.entities {
        assert!(
            e.scalars().iter().all(|v| v.is_finite()),
            "{p} holds a non-finite value"
        );
    }
    assert!(
        s.entity("metrics/dt")
            .is_none_or(|e| e.frames(layout::TIMELINE_STEP) == 0),
        "the failed step wrote no metrics row"
    );
}

/// Wait until `path` exists and is not empty, or panic after `limit`.
fn wait_for_file(path: &Path, limit: Duration) {
    let t0 = Instant::now();
    while !std::fs::metadata(path).is_ok_and(|m| m.len() > 0) {
        assert!(t0.elapsed() < limit, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn ctrl_c_finishes_the_recording_with_every_frame_so_far() {
    let scene_path = tmp("sigint.toml");
    std::fs::write(&scene_path, scene()).unwrap();
    let rrd = tmp("sigint.rrd");
    let csv = tmp("sigint.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene_path)
        .arg("--save")
        .arg(&rrd)
        .arg("--metrics")
        .arg(&csv)
        .arg("--quiet")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the macsph binary");
    wait_for_file(&rrd, Duration::from_secs(60));
    // Let it run a while: the scene lasts 100 s of simulated time, far beyond this.
    std::thread::sleep(Duration::from_secs(2));
    let status = Command::new("kill")
        .arg("-INT")
        .arg(child.id().to_string())
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "a stopped run exits cleanly: {:?}\n{stderr}",
        out.status
    );

    // The metrics say which steps ran; the recording must hold every frame of them.
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c_step, c_time) = (col("step"), col("time"));
    let rows: Vec<(i64, f64)> = lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[c_step].parse().unwrap(), v[c_time].parse().unwrap())
        })
        .collect();
    assert!(rows.len() > 10, "the run took only {} steps", rows.len());
    let mut times = vec![0.0];
    times.extend(rows.iter().map(|r| r.1));

    let s = decode_rrd(&rrd).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(s.has_footer, "Ctrl-C finalises the recording");
    let sph = s.entity("fluid/sph").expect("particles recorded");
    assert_eq!(
        sph.frames(layout::TIMELINE_STEP),
        expected_frames(&times, 200.0),
        "every frame up to the stop"
    );
    let dt = s.entity("metrics/dt").expect("metrics recorded");
    assert_eq!(
        dt.frames(layout::TIMELINE_STEP),
        rows.len(),
        "every metrics row"
    );
    assert!(
        s.entity("log")
            .is_some_and(|l| l.texts().iter().any(|t| t.contains("stopped on request"))),
        "the stop is logged"
    );
}
