//! Two runs of the same scene give bitwise identical states (the parallel counting sort and
//! the per-particle sums do not depend on thread scheduling).

mod common;

#[test]
fn same_scene_same_result_bitwise() {
    let run = || {
        let mut w = common::world("dam_break.toml");
        for _ in 0..300 {
            w.step().expect("step");
        }
        w
    };
    let (a, b) = (run(), run());
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    for i in 0..a.len() {
        assert_eq!(a.particles().id[i], b.particles().id[i]);
        assert_eq!(
            a.particles().x[i].to_array().map(f32::to_bits),
            b.particles().x[i].to_array().map(f32::to_bits),
            "particle {i}"
        );
        assert_eq!(
            a.particles().rho[i].to_bits(),
            b.particles().rho[i].to_bits()
        );
    }
}

#[test]
fn thread_count_does_not_change_the_result() {
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut w = common::world("hydrostatic.toml");
            for _ in 0..100 {
                w.step().expect("step");
            }
            w.particles()
                .x
                .iter()
                .map(|x| x.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run(1), run(3));
}
