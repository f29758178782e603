//! A step taken stage by stage (`step --stages`) is in the recording: on the `stage` timeline,
//! one entry of `stages/particles` per stage with every particle and the fields the stage
//! wrote, and its name in `stages/log`, in the step's order; ordinary frames stay off that
//! timeline, and a run without such a step records nothing there.

mod common;

use std::path::PathBuf;
use std::thread;

use macsph::stream::{self, decode_rrd, layout, StreamArgs};
use macsph_solver::control::{self, Source};
use macsph_solver::observe::Observer;
use macsph_solver::run::{run_controlled, RunOptions};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-stages-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A small pool recorded to `path`: paused, then `line` and 2 steps in all.
fn record(path: &PathBuf, line: &str) -> (Vec<String>, usize) {
    let mut world = common::world_from(&common::scene::pool_with_left());
    let n = world.len();
    let (remote, inbox) = control::channel();
    let mut c = control::Controller::new(Some(inbox));
    c.set_paused(true);
    let path = path.clone();
    let h = thread::spawn(move || {
        let mut obs = stream::open(&StreamArgs {
            save: Some(path),
            ..StreamArgs::default()
        })
        .unwrap()
        .expect("an observer");
        let opts = RunOptions {
            steps: Some(2),
            ..RunOptions::default()
        };
        run_controlled(
            &mut world,
            c,
            &mut [obs.as_mut() as &mut dyn Observer],
            &opts,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        world
    });
    let reply = remote.submit(line, Source::Console);
    assert!(reply.starts_with("ok"), "{reply}");
    drop(remote);
    // The stages as the run assembled them (a live controller adds the forces stage).
    let world = h.join().unwrap();
    let planned = world
        .stages()
        .iter()
        .map(|s| s.name().to_string())
        .collect();
    (planned, n)
}

#[test]
fn a_staged_step_is_one_entry_per_stage_on_the_stage_timeline() {
    let path = tmp("staged.rrd");
    let (planned, n) = record(&path, "step --stages");
    let s = decode_rrd(&path).unwrap_or_else(|e| panic!("{e:#}"));
    let particles = s.entity(layout::STAGE_PARTICLES).expect("stage entries");
    let times: Vec<i64> = particles.times[layout::TIMELINE_STAGE]
        .iter()
        .copied()
        .collect();
    let expected: Vec<i64> = (0..planned.len())
        .map(|k| layout::stage_sequence(0, k))
        .collect();
    assert_eq!(times, expected);
    assert!(particles.rows.iter().all(|r| r.positions.len() == n));
    let at = |name: &str| {
        let k = planned.iter().position(|p| p == name).unwrap();
        let t = layout::stage_sequence(0, k);
        (particles.rows.iter())
            .find(|r| r.times.get(layout::TIMELINE_STAGE) == Some(&t))
            .unwrap_or_else(|| panic!("no entry for {name}"))
    };
    let pressure = at("pressure");
    assert_eq!(
        pressure.numbers.get("pressure").map(Vec::len),
        Some(n),
        "the pressure stage's entry carries the pressures: {:?}",
        pressure.numbers.keys().collect::<Vec<_>>()
    );
    assert!(!at("neighbours").numbers.contains_key("pressure"));
    let log = s.entity(layout::STAGE_LOG).expect("stage names");
    let texts = log.texts();
    assert_eq!(texts.len(), planned.len());
    for (text, name) in texts.iter().zip(&planned) {
        assert!(
            text.contains(&format!(": {name} (")),
            "{text} is not {name}"
        );
    }
    let sph = s.entity("fluid/sph").expect("frames");
    assert!(
        !sph.times.contains_key(layout::TIMELINE_STAGE),
        "ordinary frames are off the stage timeline"
    );
}

#[test]
fn a_run_without_a_staged_step_records_no_stage() {
    let path = tmp("plain.rrd");
    record(&path, "step 2");
    let s = decode_rrd(&path).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(s.entity(layout::STAGE_PARTICLES).is_none());
    assert!(s.entity(layout::STAGE_LOG).is_none());
}
