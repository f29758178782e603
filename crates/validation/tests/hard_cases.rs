//! Hard cases stay numerically stable, each scene under `scenes/hard/` for its whole run, every
//! invariant of `common::hard` checked after every step (the quick tier runs their violent
//! phase: `crates/solver/tests/hard_cases.rs`). Each test prints one row of the table in
//! docs/validation.md (`cargo test --release -p macsph-validation --test hard_cases --
//! --nocapture`).

mod common;

use common::hard::{self, run_case, Span};

#[test]
fn drop_hitting_the_pool_at_10_m_s() {
    run_case("drop_impact.toml", None, Span::Until(0.15), |_| {});
}

#[test]
fn block_dropped_from_high_onto_a_dry_floor() {
    run_case("dry_floor_block.toml", None, Span::Until(0.6), |_| {});
}

#[test]
fn fifty_g_on_a_set_for_0_2_s_then_released() {
    hard::assert_the_force_works(0.45);
}

#[test]
fn opposing_forces_tear_the_liquid_apart() {
    hard::assert_the_halves_part(0.4);
}

#[test]
fn splash_hands_its_crater_to_sph_and_no_drop_particle_to_the_grid_in_mixed_mode() {
    hard::assert_the_splash_keeps_its_drop_in_sph(0.3);
}

#[test]
#[ignore = "open, and without a trustworthy reference: the drop's liquid reaches 0.171 m, not \
            below MIXB's top (0.162 m); the crater's columns go to SPH as the crater passes \
            their nodes, and the liquid beneath, the grid's until then, carries the irrotational \
            flow, not pure SPH's, which takes the drop to 0.137 m on a deep flow 2 to 4 times \
            the irrotational one (docs/accuracy.md, the violent splash); before the grid knew \
            where its liquid was, the grid's liquid under the crater took it to 0.103 m"]
fn splash_carries_sph_particles_deep_below_the_interface_in_mixed_mode() {
    let s = hard::mixed_splash(0.3);
    assert!(
        s.deepest_drop < s.mixa_mixb,
        "drop particles went no deeper than {} m (MIXB starts at {} m)",
        s.deepest_drop,
        s.mixa_mixb
    );
}

#[test]
#[ignore = "open, and without a trustworthy reference: the mixed model lifts the MAC markers \
            from below 0.114 m to 0.144 m, not into MIXA (0.162 m); pure SPH lifts 23 of them \
            above 0.162 m, but at 0.04 s, before the drop's liquid passes 0.25 m, its flow at \
            0.1 m is 2 to 4 times the irrotational flow its own velocities at 0.225 m allow, \
            and the grid's is that flow; from 0.05 s the crater's columns go to SPH as the \
            crater passes their nodes; a thin band, a finer cell or c0 = 400 m/s lifted at most \
            one; an independent DFSPH run could not start from a settled pool (cargo bench \
            --bench splash_flow; docs/accuracy.md, the violent splash)"]
fn splash_carries_mac_markers_up_through_the_interface_in_mixed_mode() {
    let s = hard::mixed_splash(0.3);
    assert!(
        s.highest_marker > s.mixa_mixb,
        "MAC markers rose no higher than {} m (MIXA starts at {} m)",
        s.highest_marker,
        s.mixa_mixb
    );
}

#[test]
fn column_collapsing_in_mixed_mode_with_a_fixed_limit() {
    hard::assert_the_surge_is_sph("mixed_collapse.toml", 1.0);
}

#[test]
fn column_collapsing_in_mixed_mode_with_the_thin_band() {
    hard::assert_the_surge_is_sph("mixed_collapse_thin.toml", 1.0);
}

#[test]
fn column_collapsing_onto_an_obstacle_in_mixed_mode() {
    let r = hard::mixed_collapse("mixed_collapse_obstacle.toml", 1.0);
    assert!(r.released > 0, "no column released");
}

#[test]
fn drop_hitting_the_pool_at_10_m_s_in_mixed_mode_with_the_thin_band() {
    hard::assert_the_crater_drives_the_thin_band_down(0.3);
}

#[test]
fn thin_sheet_along_a_wall_into_a_corner() {
    run_case("corner_jet.toml", None, Span::Until(0.2), |_| {});
}

#[test]
fn liquid_squeezed_between_a_solid_box_and_a_wall() {
    run_case("squeeze.toml", None, Span::Until(0.6), |_| {});
}

#[test]
fn no_viscosity_at_all() {
    run_case("low_viscosity.toml", None, Span::Until(0.6), |_| {});
}

#[test]
fn the_highest_viscosity_allowed() {
    run_case("high_viscosity.toml", None, Span::Until(0.6), |_| {});
}

#[test]
fn the_lowest_speed_of_sound_allowed() {
    hard::assert_the_lowest_sound_speed_runs(0.6);
}

#[test]
fn drop_in_mixed_mode_for_20000_steps() {
    hard::assert_the_long_drop_runs(20_000);
}

#[test]
fn fast_jet_onto_a_sharp_edge() {
    run_case("jet_onto_edge.toml", None, Span::Until(0.3), |_| {});
}

#[test]
fn liquid_driven_through_a_narrow_gap_between_curved_solids() {
    run_case("curved_gap.toml", None, Span::Until(0.8), |_| {});
}

#[test]
fn dam_break_over_a_cylinder_in_mixed_mode_with_the_thin_band() {
    let r = hard::mixed_collapse("mixed_dam_break_cylinder.toml", 1.5);
    assert!(r.released > 0, "no column released");
}
