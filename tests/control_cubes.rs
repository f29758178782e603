//! The paper's second scene, coarse (`scenes/cubes_coarse.toml`, the script of
//! `scenes/cubes.toml`): both cubes rise while the script pushes them up (until 0.45 s), stay
//! put while it only cancels gravity, fall once it ends at t = 0.65 s, and splash into the pool,
//! read on the `set_<name>_y` and `set_<name>_speed` metrics.

mod common;

use macsph::metrics::MemoryMetrics;
use macsph::run::{run, RunOptions};

#[test]
fn cubes_rise_while_pushed_stop_after_the_push_then_fall_and_splash() {
    let mut world = common::world("cubes_coarse.toml");
    let mut m = MemoryMetrics::default();
    let opts = RunOptions {
        until: Some(1.1),
        ..RunOptions::default()
    };
    run(&mut world, &mut [&mut m], &opts).expect("run");
    let time: Vec<f64> = m.rows.iter().map(|r| r.time).collect();
    let at = |series: &[f64], t: f64| {
        let k = time.partition_point(|&x| x < t).min(time.len() - 1);
        series[k]
    };
    let (ya, yb) = (m.series("set_cube_a_y"), m.series("set_cube_b_y"));
    for cube in ["cube_a", "cube_b"] {
        let y = m.series(&format!("set_{cube}_y"));
        let v = m.series(&format!("set_{cube}_speed"));
        assert_eq!(y.len(), time.len(), "a `set_{cube}_y` column");
        // Rising all through the push and the braking, out of the pool (its top is 0.24 m).
        for k in 0..9 {
            let (t0, t1) = (0.05 * k as f64, 0.05 * (k + 1) as f64);
            assert!(
                at(&y, t1) > at(&y, t0),
                "{cube} must rise during [{t0}, {t1}] s: {} → {} m",
                at(&y, t0),
                at(&y, t1)
            );
        }
        assert!(
            at(&y, 0.45) - at(&y, 0.0) > 0.3,
            "{cube} rose {} m",
            at(&y, 0.45) - at(&y, 0.0)
        );
        // Held (gravity cancelled): hardly moving.
        let held = (0..time.len())
            .filter(|&k| time[k] > 0.47 && time[k] < 0.65)
            .map(|k| v[k])
            .fold(0.0, f64::max);
        assert!(held < 0.1, "{cube} moves at {held} m/s while held");
        // The peak comes within 0.1 s of the script's end.
        let (kp, peak) = y
            .iter()
            .enumerate()
            .fold((0, f64::MIN), |b, (k, &v)| if v > b.1 { (k, v) } else { b });
        assert!(
            time[kp] > 0.55 && time[kp] < 0.75,
            "{cube} peaks at t = {} s",
            time[kp]
        );
        // Then it falls, back to the pool.
        assert!(
            at(&y, 1.0) < peak - 0.25,
            "{cube} at {} m after a peak at {peak} m",
            at(&y, 1.0)
        );
        // The splash: the pool stops the fall.
        let fall = (0..time.len())
            .filter(|&k| time[k] > 0.8 && time[k] < 0.95)
            .map(|k| v[k])
            .fold(0.0, f64::max);
        assert!(fall > 1.5, "{cube} falls at {fall} m/s");
        assert!(
            at(&v, 1.1) < 0.4 * fall,
            "{cube} still at {} m/s after the splash (fell at {fall} m/s)",
            at(&v, 1.1)
        );
    }
    // The scene is mirror-symmetric: both cubes go the same way.
    let worst = (0..time.len())
        .filter(|&k| time[k] < 1.05)
        .map(|k| (ya[k] - yb[k]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5e-3, "cubes a and b differ by up to {worst} m");
}
