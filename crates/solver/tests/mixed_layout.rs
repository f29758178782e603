//! Where the mixed layout puts the grid's nodes: row `j` is the lowest row of cells whose centre
//! lies at least `2h` above the SPH/MIXA limit `l` (`scene::layout`), however `l` and `h` round
//! in single precision.

mod common;

use macsph_solver::coupling::Layout;
use macsph_solver::scene::{Mode, Scene};
use macsph_solver::validation::Setting;

/// `scenes/standing_wave.toml` in mixed mode with the limit `depth` under its surface (0.2 m):
/// spacing 0.01 m, `h` = 0.015 m, cells of 0.02 m.
fn layout(depth: f32) -> Layout {
    let path = common::repo("scenes/standing_wave.toml");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    for s in [
        Setting::Mode(Mode::Mixed),
        Setting::CellSize(0.02),
        Setting::MixedDepth(depth),
    ] {
        s.apply(&mut scene.spec, Some(4));
    }
    scene.revalidate().unwrap_or_else(|e| panic!("{e}"));
    Layout::from_spec(&scene.spec).unwrap_or_else(|e| panic!("{e:?}"))
}

#[test]
fn nodes_exactly_2h_above_the_limit_sit_on_that_row_not_one_higher() {
    // l = 0.2 − 0.08 = 0.12 m and l + 2h = 0.15 m, a cell centre; in single precision l is
    // 0.120000005, which once put the nodes on the next row, at 0.17 m.
    let lay = layout(0.08);
    assert!(
        (lay.node_height() - 0.15).abs() < 1e-9,
        "nodes at {} m (limit {} m, h {} m)",
        lay.node_height(),
        lay.limit,
        lay.h
    );
}

#[test]
fn the_node_row_is_the_lowest_whose_centres_are_2h_above_the_limit_at_every_depth() {
    // Depths from 0.06 to 0.135 m in steps of a quarter spacing: on, between and beside cell
    // centres.
    for n in 0..=30 {
        let depth = 0.06 + 0.0025 * n as f32;
        let lay = layout(depth);
        let above = lay.node_height() - (lay.limit as f64 + 2.0 * lay.h as f64);
        assert!(
            (-1e-6..lay.cell - 1e-6).contains(&above),
            "depth {depth} m: nodes at {} m, {above:+e} m from l + 2h = {} m",
            lay.node_height(),
            lay.limit as f64 + 2.0 * lay.h as f64
        );
    }
}
