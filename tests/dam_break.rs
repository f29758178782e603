//! Dam break: the surge front Z(T) stays within 10 % of Martin & Moyce (1952) for T ≤ 2.5,
//! at the bundled scene's resolution (a/20).

mod common;

use macsph::metrics::surge_front;

#[test]
fn dam_break_front_follows_martin_moyce() {
    let mm = common::references()
        .martin_moyce()
        .unwrap_or_else(|e| panic!("{e:#}"));
    let mut world = common::world("dam_break.toml");
    let a = 0.05715f64;
    let g = 9.81f64;
    let time_scale = (2.0 * g / a).sqrt();
    let mut checked = 0;
    for &(t_ref, z_ref) in mm.front.iter().filter(|r| r.0 <= 2.5) {
        let t = t_ref / time_scale;
        while world.time < t {
            world.step().unwrap_or_else(|e| panic!("{e}"));
        }
        let z = surge_front(&world) as f64 / a;
        let err = (z - z_ref).abs() / z_ref;
        eprintln!(
            "T = {:.2}: Z = {z:.3} (Martin & Moyce {:.2}), error {:.1} %",
            t_ref,
            z_ref,
            err * 100.0
        );
        assert!(
            err < 0.10,
            "T = {t_ref}: front Z = {z:.3}, Martin & Moyce {z_ref}: {:.1} % off",
            err * 100.0
        );
        checked += 1;
    }
    assert!(checked >= 8);
}
