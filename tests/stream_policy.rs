//! The channel policies: `drop-oldest` never makes the simulation wait, even with the recorder
//! held, counts what it drops and says so in the recording; metric rows are kept.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use macsph::stream::{self, decode_rrd, layout, testing, StreamArgs, StreamPolicy};
use macsph_solver::observe::{LogLevel, Observer};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-stream-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn drop_oldest_never_blocks_and_reports_drops() {
    let path = tmp("drop.rrd");
    let args = StreamArgs {
        save: Some(path.clone()),
        stream_policy: Some(StreamPolicy::DropOldest),
        stream_queue: 3,
        ..StreamArgs::default()
    };
    let mut obs = stream::open_rerun(&args).unwrap().unwrap();
    let pause = obs.pause_handle();
    obs.begin(&testing::run_info()).unwrap();
    pause.pause();

    // A deliberately blocked consumer: nothing is recorded while paused.
    let frames: Vec<_> = (0..60).map(|k| testing::frame(k, 20_000)).collect();
    let mut worst = Duration::ZERO;
    let start = Instant::now();
    for f in &frames {
        let t = Instant::now();
        obs.frame(f).unwrap();
        obs.metrics(&testing::metrics_row(f.step, f.time, f))
            .unwrap();
        worst = worst.max(t.elapsed());
    }
    obs.log(590, 2.36, LogLevel::Info, "last line");
    let total = start.elapsed();
    // 20k particles are a ~0.5 MB copy: far below the time a blocked send would take.
    assert!(
        worst < Duration::from_millis(100),
        "a frame() call took {worst:?} with drop-oldest"
    );
    assert!(total < Duration::from_secs(3), "60 frames took {total:?}");
    let held = obs.stats();
    assert_eq!(held.frames_sent, 60);
    assert!(
        held.frames_dropped >= 60 - 3 - 1,
        "with the recorder held, all but the queue must be dropped: {held:?}"
    );

    pause.resume();
    obs.finish().unwrap();
    let st = obs.stats();
    assert_eq!(
        st.frames_recorded + st.frames_dropped,
        st.frames_sent,
        "{st:?}"
    );
    assert_eq!(st.rows_recorded, 60, "metric rows are not dropped: {st:?}");
    assert_eq!(st.events_dropped, 0);

    let s = decode_rrd(&path).unwrap();
    let e = s.entity("fluid/sph").unwrap();
    assert_eq!(e.frames(layout::TIMELINE_STEP) as u64, st.frames_recorded);
    // The newest frames survive: the last one sent is in the recording.
    assert!(e.times[layout::TIMELINE_STEP].contains(&590));
    assert_eq!(
        s.entity("metrics/dt")
            .unwrap()
            .frames(layout::TIMELINE_STEP),
        60
    );
    // The drops are in the recording: a warning and the running count.
    let warnings: Vec<&str> = s.entity("log").unwrap().texts();
    assert!(
        warnings
            .iter()
            .any(|t| t.contains("dropped") && t.contains(&st.frames_dropped.to_string())),
        "{warnings:?}"
    );
    assert!(warnings.contains(&"last line"));
    let counts = s.entity(layout::DROPPED_FRAMES).unwrap().scalars();
    assert_eq!(
        counts.iter().copied().fold(0.0, f64::max),
        st.frames_dropped as f64
    );
}

#[test]
fn drop_oldest_keeps_up_when_the_recorder_does() {
    // Frames spaced like a slow simulation: nothing is dropped.
    let path = tmp("paced.rrd");
    let args = StreamArgs {
        save: Some(path.clone()),
        stream_policy: Some(StreamPolicy::DropOldest),
        ..StreamArgs::default()
    };
    let mut obs = stream::open_rerun(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    for k in 0..10 {
        obs.frame(&testing::frame(k, 2000)).unwrap();
        std::thread::sleep(Duration::from_millis(30));
    }
    obs.finish().unwrap();
    let st = obs.stats();
    assert_eq!((st.frames_recorded, st.frames_dropped), (10, 0), "{st:?}");
    let s = decode_rrd(&path).unwrap();
    assert!(!s
        .entity("log")
        .map(|e| e.texts().iter().any(|t| t.contains("dropped")))
        .unwrap_or(false));
}

#[test]
fn arrows_off_means_no_velocities_requested() {
    let path = tmp("no-arrows.rrd");
    let args = StreamArgs {
        save: Some(path.clone()),
        arrows: stream::Switch::Off,
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    assert!(!obs.wants_velocities());
    obs.begin(&testing::run_info()).unwrap();
    let mut f = testing::frame(0, 100);
    f.velocities.clear();
    obs.frame(&f).unwrap();
    obs.finish().unwrap();
    let s = decode_rrd(&path).unwrap();
    assert!(s.entity("fluid/velocity").is_none());

    // Colouring by speed needs velocities even without arrows.
    let args = StreamArgs {
        save: Some(tmp("speed.rrd")),
        arrows: stream::Switch::Off,
        color_by: stream::ColorBy::Speed,
        ..StreamArgs::default()
    };
    let obs = stream::open(&args).unwrap().unwrap();
    assert!(obs.wants_velocities());
}

#[test]
fn arrow_stride_and_limit_thin_the_arrows() {
    let path = tmp("stride.rrd");
    let args = StreamArgs {
        save: Some(path.clone()),
        arrow_stride: 3,
        arrow_limit: 100,
        point_details: stream::Switch::On,
        color_by: stream::ColorBy::Speed,
        mac_stride: 3,
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    obs.frame(&testing::frame(0, 150)).unwrap(); // stride 3 → 50 arrows
    obs.frame(&testing::frame(1, 1000)).unwrap(); // limit 100 → stride 10 → 100 arrows
    obs.finish().unwrap();
    let s = decode_rrd(&path).unwrap();
    let arrows = s
        .entity("fluid/velocity")
        .unwrap()
        .counts_by_time(layout::TIMELINE_STEP, "Arrows3D:vectors");
    assert_eq!(arrows.values().copied().collect::<Vec<_>>(), vec![50, 100]);
    // Per-point details and colours ride along with the positions.
    let sph = s.entity("fluid/sph").unwrap();
    for c in [
        "id",
        "speed",
        "density",
        "pressure",
        "sets",
        "Points3D:colors",
    ] {
        assert!(sph.temporal_components.contains(c), "{c}: {sph:?}");
    }
    let rows: Vec<_> = sph.rows.iter().filter(|r| !r.is_static).collect();
    assert_eq!(rows.len(), 2);
    for row in rows {
        for c in ["id", "density", "pressure", "sets"] {
            assert_eq!(row.counts[c], row.counts["Points3D:positions"], "{c}");
        }
        assert_eq!(
            row.counts["Points3D:colors"],
            row.counts["Points3D:positions"]
        );
    }
    // Every third MAC marker only.
    let f = testing::frame(1, 1000);
    let mac = f
        .classes
        .iter()
        .filter(|c| **c == macsph_solver::particles::ParticleClass::Mac)
        .count();
    let got = s
        .entity("fluid/mac")
        .unwrap()
        .counts_by_time(layout::TIMELINE_STEP, "Points3D:positions");
    assert_eq!(got[&(f.step as i64)], mac.div_ceil(3));
}
