//! Dam break against Martin & Moyce (1952), at the bundled scene's resolution (a/20), walls
//! frictionless: the residual column height `H(τ)` at the back wall within 10 % RMS for
//! τ ≤ 5.25, and the surge front, once the column has collapsed (T ≥ 1.19), advancing at the
//! experiment's speed within 5 %. Before that the simulated front takes a lead of about a/4
//! over the experiment, which it then keeps (docs/validation.md).

mod common;

use macsph::metrics::surge_front;

#[test]
fn dam_break_height_and_front_speed_follow_martin_moyce() {
    let mm = common::references()
        .martin_moyce()
        .unwrap_or_else(|e| panic!("{e:#}"));
    let mut world = common::world("dam_break.toml");
    let a = 0.05715f64;
    let g = 9.81f64;
    let (front_scale, height_scale) = ((2.0 * g / a).sqrt(), (g / a).sqrt());
    // (time in s, reference, is a front point), in time order.
    let mut points: Vec<(f64, f64, bool)> = mm
        .front
        .iter()
        .filter(|r| r.0 <= 2.5)
        .map(|&(t, z)| (t / front_scale, z, true))
        .chain(
            mm.height
                .iter()
                .filter(|r| r.0 <= 5.25)
                .map(|&(tau, h)| (tau / height_scale, h, false)),
        )
        .collect();
    points.sort_by(|p, q| p.0.total_cmp(&q.0));
    let (mut front, mut height) = (Vec::new(), Vec::new());
    for (t, reference, is_front) in points {
        while world.time() < t {
            world.step().unwrap_or_else(|e| panic!("{e}"));
        }
        if is_front {
            let z = surge_front(&world) as f64 / a;
            eprintln!(
                "T = {:.2}: Z = {z:.3} (Martin & Moyce {reference:.2}), {:+.1} %",
                t * front_scale,
                100.0 * (z / reference - 1.0)
            );
            front.push((t * front_scale, z, reference));
        } else {
            let h = world.gauge_heights()[0] as f64 / (2.0 * a);
            eprintln!(
                "tau = {:.2}: H = {h:.3} (Martin & Moyce {reference:.2}), {:+.1} %",
                t * height_scale,
                100.0 * (h / reference - 1.0)
            );
            height.push(h / reference - 1.0);
        }
    }
    assert!(height.len() >= 12 && front.len() >= 8);
    let rms = (height.iter().map(|e| e * e).sum::<f64>() / height.len() as f64).sqrt();
    eprintln!("H(tau) RMS {:.1} %", 100.0 * rms);
    assert!(
        rms <= 0.10,
        "H(tau) is {:.1} % RMS off Martin & Moyce",
        100.0 * rms
    );
    // The front's speed from the first tabulated point after the collapse to the last.
    let after: Vec<_> = front.iter().filter(|f| f.0 >= 1.19).collect();
    let (first, last) = (after[0], after[after.len() - 1]);
    let speed = (last.1 - first.1) / (last.0 - first.0);
    let reference = (last.2 - first.2) / (last.0 - first.0);
    eprintln!("front speed dZ/dT {speed:.3} (Martin & Moyce {reference:.3})");
    assert!(
        (speed / reference - 1.0).abs() <= 0.05,
        "front speed dZ/dT {speed:.3} against Martin & Moyce's {reference:.3}"
    );
}
