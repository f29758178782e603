//! The first sloshing mode of a closed tank at 40 particles per depth (`common::sloshing`): the
//! coupling keeps pure SPH's period at every interface depth, closer than at 20 per depth, and
//! so does the thin band riding the surface. The quick tier runs 10 and 20 per depth
//! (`crates/solver/tests/standing_wave.rs`).

mod common;

use common::sloshing::*;

#[test]
fn the_coupling_keeps_the_pure_sph_period_at_40_per_depth_and_closer_than_at_20() {
    let sph40 = pure_sph_finer();
    let mixed40 = mixed_runs(FINER);
    let worst20 = compare("20 per depth", pure_sph_fine(), mixed_fine());
    let worst40 = compare("40 per depth", sph40, &mixed40);
    eprintln!(
        "largest period shift: {:.2} % at 20 per depth, {:.2} % at 40",
        100.0 * worst20,
        100.0 * worst40
    );
    assert_coupling_keeps_the_period("40 per depth", sph40, &mixed40);
    assert!(
        worst40 < worst20,
        "the coupling's period shift does not fall with the spacing: {:.2} % at 20 per depth, \
         {:.2} % at 40",
        100.0 * worst20,
        100.0 * worst40
    );
}

#[test]
fn the_thin_band_keeps_the_pure_sph_period_and_rides_the_surface_within_a_cell_at_40_per_depth() {
    assert_the_thin_band_keeps_the_period("40 per depth, thin band", FINER, THIN, pure_sph_finer());
}
