//! The paper's second scene, coarse (`scenes/cubes_coarse.toml`, the script of
//! `scenes/cubes.toml`): both cubes rise while the script pushes them up (until 0.45 s), stay
//! put while it only cancels gravity, fall once it ends at t = 0.65 s, and splash into the pool,
//! read on the `set_<name>_y` and `set_<name>_speed` metrics.

mod common;

use macsph_solver::metrics::MemoryMetrics;
use macsph_solver::run::{run, RunOptions};
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

/// The scene's metrics to 1.1 s, its Courant factor line replaced by `cfl` (a draw of the
/// same flow in another rounding when it differs in the seventh digit).
fn cubes(cfl: &str) -> MemoryMetrics {
    let path = common::repo("scenes/cubes_coarse.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("cfl = 0.25\n"));
    let text = text.replacen("cfl = 0.25\n", cfl, 1);
    let scene = Scene::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new(scene).unwrap_or_else(|e| panic!("{e}"));
    let mut m = MemoryMetrics::default();
    let opts = RunOptions {
        until: Some(1.1),
        ..RunOptions::default()
    };
    run(&mut world, &mut [&mut m], &opts).expect("run");
    m
}

/// `series` at the first row at or after `t`.
fn sample(m: &MemoryMetrics, series: &[f64], t: f64) -> f64 {
    let k = m.rows.partition_point(|r| r.time < t).min(m.rows.len() - 1);
    series[k]
}

/// The mean mirror difference may exceed the draws' spread by this much, m: a twentieth of the
/// particle spacing (0.02 m).
const MARGIN: f64 = 1e-3;

#[test]
fn cubes_rise_while_pushed_stop_after_the_push_then_fall_and_splash() {
    // The three draws run side by side: a scene this small leaves cores idle in its serial
    // stretches.
    let draws = std::thread::scope(|s| {
        let nudged = ["cfl = 0.2499999\n", "cfl = 0.2500001\n"].map(|c| s.spawn(move || cubes(c)));
        let m = cubes("cfl = 0.25\n");
        let [lo, hi] = nudged.map(|h| h.join().expect("a nudged draw"));
        [m, lo, hi]
    });
    let m = &draws[0];
    let time: Vec<f64> = m.rows.iter().map(|r| r.time).collect();
    let at = |series: &[f64], t: f64| sample(m, series, t);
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
    // The scene is mirror-symmetric: both cubes go the same way, up to rounding. Through the
    // splash the flow is chaotic and rounding grows to millimetres, so one draw's mirror
    // difference is itself a draw: it measured 5.2 mm in one and under 1 mm in two others. Three
    // draws (the Courant factor nudged in the seventh digit) tell a systematic asymmetry, which
    // every draw shares, from rounding, which averages out: the mean over the draws of the
    // signed difference `y_a − y_b` must stay within the spread between draws (the largest
    // distance between two draws of one cube) plus the margin. Sampled every 5 ms to 1.05 s.
    let samples: Vec<f64> = (0..=210).map(|k| 0.005 * k as f64).collect();
    let heights: Vec<[Vec<f64>; 2]> = draws
        .iter()
        .map(|d| {
            ["set_cube_a_y", "set_cube_b_y"].map(|name| {
                let y = d.series(name);
                samples.iter().map(|&t| sample(d, &y, t)).collect()
            })
        })
        .collect();
    let largest = |f: &dyn Fn(usize) -> f64| (0..samples.len()).map(f).fold(0.0, f64::max);
    let mut spread: f64 = 0.0;
    for (i, d) in heights.iter().enumerate() {
        for e in &heights[i + 1..] {
            for c in 0..2 {
                spread = spread.max(largest(&|k| (d[c][k] - e[c][k]).abs()));
            }
        }
    }
    let mirror: Vec<f64> = heights
        .iter()
        .map(|d| largest(&|k| (d[0][k] - d[1][k]).abs()))
        .collect();
    let n = heights.len() as f64;
    let mean = largest(&|k| (heights.iter().map(|d| d[0][k] - d[1][k]).sum::<f64>() / n).abs());
    println!(
        "cubes a and b differ by up to {:.2?} mm in the three draws, {:.2} mm in their mean; a \
         cube moves from draw to draw by up to {:.2} mm",
        mirror.iter().map(|x| x * 1e3).collect::<Vec<_>>(),
        mean * 1e3,
        spread * 1e3
    );
    assert!(
        mean <= spread + MARGIN,
        "cubes a and b differ by up to {:.2} mm in the mean of three draws, beyond the draws' \
         spread {:.2} mm + {:.1} mm",
        mean * 1e3,
        spread * 1e3,
        MARGIN * 1e3
    );
}
