//! Hard cases stay numerically stable: each scene under `scenes/hard/` through its violent
//! phase (the impact, the push, the surge), every invariant of `common::hard` checked after
//! every step. The long tier runs every case for its whole length
//! (`crates/validation/tests/hard_cases.rs`, `cargo test --release -p macsph-validation`).
//! Each test prints one row of the table in docs/validation.md (`cargo test --release --test
//! hard_cases -- --nocapture`).

mod common;

use common::hard::{self, run_case, Span};

#[test]
fn drop_hitting_the_pool_at_10_m_s() {
    // The drop starts just above the pool: the impact and the crater's first 60 ms.
    run_case("drop_impact.toml", None, Span::Until(0.06), |_| {});
}

#[test]
fn block_dropped_from_high_onto_a_dry_floor() {
    // It lands at about 0.32 s and spreads into a sheet.
    run_case("dry_floor_block.toml", None, Span::Until(0.4), |_| {});
}

#[test]
fn fifty_g_on_a_set_for_0_2_s_then_released() {
    // The push, and the release at 0.2 s.
    hard::assert_the_force_works(0.25);
}

#[test]
fn opposing_forces_tear_the_liquid_apart() {
    // The pull ends at 0.15 s.
    hard::assert_the_halves_part(0.2);
}

#[test]
fn splash_hands_its_crater_to_sph_and_no_drop_particle_to_the_grid_in_mixed_mode() {
    // The impact and the crater's columns going to SPH, from 0.05 s.
    hard::assert_the_splash_keeps_its_drop_in_sph(0.12);
}

#[test]
fn column_collapsing_in_mixed_mode_with_a_fixed_limit() {
    // The surge crosses the tank by 0.3 s.
    hard::assert_the_surge_is_sph("mixed_collapse.toml", 0.45);
}

#[test]
fn column_collapsing_in_mixed_mode_with_the_thin_band() {
    hard::assert_the_surge_is_sph("mixed_collapse_thin.toml", 0.45);
}

#[test]
fn column_collapsing_onto_an_obstacle_in_mixed_mode() {
    let r = hard::mixed_collapse("mixed_collapse_obstacle.toml", 0.45);
    assert!(r.released > 0, "no column released");
}

#[test]
fn drop_hitting_the_pool_at_10_m_s_in_mixed_mode_with_the_thin_band() {
    hard::assert_the_crater_drives_the_thin_band_down(0.12);
}

#[test]
fn thin_sheet_along_a_wall_into_a_corner() {
    // The sheet climbs the box face and splashes back (it used to blow up at 0.052 s).
    run_case("corner_jet.toml", None, Span::Until(0.1), |_| {});
}

#[test]
fn liquid_squeezed_between_a_solid_box_and_a_wall() {
    run_case("squeeze.toml", None, Span::Until(0.3), |_| {});
}

#[test]
fn no_viscosity_at_all() {
    // The dam break's surge reaches the far wall.
    run_case("low_viscosity.toml", None, Span::Until(0.3), |_| {});
}

#[test]
fn the_highest_viscosity_allowed() {
    run_case("high_viscosity.toml", None, Span::Until(0.3), |_| {});
}

#[test]
fn the_lowest_speed_of_sound_allowed() {
    hard::assert_the_lowest_sound_speed_runs(0.3);
}

#[test]
fn drop_in_mixed_mode_for_3000_steps() {
    // The drop's fall from 0.5 m and its impact (about 0.5 s).
    hard::assert_the_long_drop_runs(3_000);
}

#[test]
fn fast_jet_onto_a_sharp_edge() {
    // The jet meets the wedge's edge at 0.017 s and has split on it by 0.06 s.
    run_case("jet_onto_edge.toml", None, Span::Until(0.08), |_| {});
}

#[test]
fn liquid_driven_through_a_narrow_gap_between_curved_solids() {
    // The surge reaches the cylinders at about 0.15 s and squeezes between them.
    run_case("curved_gap.toml", None, Span::Until(0.3), |_| {});
}

#[test]
fn dam_break_over_a_cylinder_in_mixed_mode_with_the_thin_band() {
    // The flood reaches the cylinder at about 0.25 s and passes over and under it.
    let r = hard::mixed_collapse("mixed_dam_break_cylinder.toml", 0.4);
    assert!(r.released > 0, "no column released");
}
