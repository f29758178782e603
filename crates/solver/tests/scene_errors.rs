//! Malformed scenes are refused with an error naming the file, the field and the line.

mod common;

use std::path::Path;

use macsph_solver::scene::Scene;

const GOOD: &str = r#"
[container]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]

[particles]
spacing = 0.05

[fluid]
speed_of_sound = 20.0

[[block]]
name = "water"
box = { min = [0.0, 0.0, 0.0], max = [1.0, 0.3, 1.0] }

[effects]
gravity = {}
"#;

fn parse(text: &str) -> Result<Scene, macsph_solver::scene::SceneError> {
    Scene::parse(Path::new("scenes/test.toml"), text.to_string())
}

#[test]
fn the_reference_scene_is_valid() {
    parse(GOOD).expect("valid scene");
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let text = GOOD.replace("spacing = 0.05", "spacing = 0.05\nspacingg = 0.1");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.line, Some(common::line_of(&text, "spacingg")), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("spacingg") && msg.contains("scenes/test.toml"),
        "{msg}"
    );
}

#[test]
fn negative_spacing_is_refused_at_its_line() {
    let text = GOOD.replace("spacing = 0.05", "spacing = -0.05");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "particles.spacing");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "spacing = -0.05")),
        "{e}"
    );
}

#[test]
fn block_outside_the_container_is_refused() {
    let text = GOOD.replace("max = [1.0, 0.3, 1.0]", "max = [1.5, 0.3, 1.0]");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "block[0]");
    assert!(e.to_string().contains("outside the container"), "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "[[block]]")), "{e}");
}

#[test]
fn spacing_larger_than_the_container_is_refused() {
    let e = parse(&GOOD.replace("spacing = 0.05", "spacing = 0.9")).unwrap_err();
    assert_eq!(e.field, "particles.spacing", "{e}");
}

#[test]
fn negative_viscosity_is_refused() {
    let e = parse(&GOOD.replace(
        "speed_of_sound = 20.0",
        "speed_of_sound = 20.0\nviscosity = -1.0",
    ))
    .unwrap_err();
    assert_eq!(e.field, "fluid.viscosity", "{e}");
    assert!(e.line.is_some());
}

#[test]
fn wrong_type_names_the_line() {
    let text = GOOD.replace("spacing = 0.05", "spacing = \"fine\"");
    let e = parse(&text).unwrap_err();
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "spacing = \"fine\"")),
        "{e}"
    );
    assert!(e.to_string().contains("spacing"), "{e}");
}

#[test]
fn broken_toml_names_the_line() {
    let text = GOOD.replace("[particles]", "[particles");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.line, Some(common::line_of(&text, "[particles")), "{e}");
}

#[test]
fn missing_file_names_the_path() {
    let e = Scene::load(Path::new("scenes/no_such_scene.toml")).unwrap_err();
    assert!(
        e.to_string().contains("no_such_scene.toml") && e.to_string().contains("cannot read"),
        "{e}"
    );
}

#[test]
fn duplicate_set_and_unknown_effect_are_refused() {
    let dup = GOOD.replace(
        "[effects]",
        "[[block]]\nname = \"water\"\nsphere = { center = [0.5, 0.6, 0.5], radius = 0.1 }\n\n[effects]",
    );
    let e = parse(&dup).unwrap_err();
    assert_eq!(e.field, "block[1].name", "{e}");
    let unknown = GOOD.replace("gravity = {}", "gravity = {}\nsurface_glue = { k = 1 }");
    let e = parse(&unknown).unwrap_err();
    assert!(e.to_string().contains("surface_glue"), "{e}");
    assert_eq!(e.line, Some(common::line_of(&unknown, "surface_glue")));
}

#[test]
fn speed_of_sound_too_low_for_the_scene_is_refused() {
    let e = parse(&GOOD.replace("speed_of_sound = 20.0", "speed_of_sound = 2.0")).unwrap_err();
    assert_eq!(e.field, "fluid.speed_of_sound", "{e}");
}

#[test]
fn interface_limit_above_the_surface_is_refused() {
    // The surface is at 0.3 m; an SPH/MIXA limit at 0.35 m leaves no SPH band.
    let text = format!("mode = \"mixed\"\n{GOOD}\n[mixed]\nlimit = 0.35\n");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "mixed.limit", "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "limit = 0.35")), "{e}");
    assert!(
        e.to_string().contains("below the initial free surface"),
        "{e}"
    );
}

#[test]
fn a_spacing_too_fine_for_the_container_is_refused() {
    // 1 mm in a 1 m cube is 10⁹ lattice points: refused before any allocation.
    let text = GOOD.replace("spacing = 0.05", "spacing = 0.001");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "particles.spacing", "{e}");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "spacing = 0.001")),
        "{e}"
    );
    assert!(e.to_string().contains("lattice points"), "{e}");
}

#[test]
fn a_mac_cell_too_fine_for_the_container_is_refused() {
    let text = format!("{GOOD}\n[mac]\ncell_size = 1e-4\n");
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "mac.cell_size", "{e}");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "cell_size = 1e-4")),
        "{e}"
    );
}

#[test]
fn every_bundled_scene_is_valid() {
    let dir = common::repo("scenes");
    let mut n = 0;
    for entry in common::toml_files(&dir) {
        Scene::load(&entry).unwrap_or_else(|e| panic!("{e}"));
        n += 1;
    }
    assert!(n >= 4, "found only {n} scenes");
}

/// `scenes/drop.toml` in mixed mode, its `[mixed.follow]` table given `fields`.
fn drop_following(fields: &str) -> String {
    let text = std::fs::read_to_string(common::repo("scenes/drop.toml")).unwrap();
    assert!(text.contains("[mixed.follow]\n"));
    text.replacen("mode = \"sph\"", "mode = \"mixed\"", 1)
        .replacen(
            "[mixed.follow]\n",
            &format!("[mixed.follow]\n{fields}\n"),
            1,
        )
}

/// The error refusing `text`: it names `field` (unless `None`) and the line holding `at`.
fn refused(text: &str, field: Option<&str>, at: &str) -> String {
    let e = parse(text).unwrap_err();
    if let Some(field) = field {
        assert_eq!(e.field, field, "{e}");
    }
    assert_eq!(e.line, Some(common::line_of(text, at)), "{e}");
    e.to_string()
}

#[test]
fn a_band_that_would_rise_as_soon_as_it_drops_is_refused() {
    let text = drop_following("lower_below = 0.9\nraise_above = 0.8");
    let e = refused(&text, Some("mixed.follow.raise_above"), "raise_above = 0.8");
    assert!(e.contains("lower_below"), "{e}");
}

#[test]
fn a_band_drop_deeper_than_the_layout_allows_is_refused_with_what_fits() {
    // l = 0.15 m, 4h = 0.048 m: four cells of 0.025 m fit above the floor, not eight.
    let text = drop_following("max_drop = 0.2");
    let e = refused(&text, Some("mixed.follow.max_drop"), "max_drop = 0.2");
    assert!(e.contains("at most 0.1 m (4 cells)"), "{e}");
    let less = drop_following("max_drop = 0.01");
    let e = refused(&less, Some("mixed.follow.max_drop"), "max_drop = 0.01");
    assert!(e.contains("less than one MAC cell"), "{e}");
    assert!(parse(&drop_following("max_drop = 0.05")).is_ok());
}

#[test]
fn an_unknown_field_of_the_following_band_is_refused() {
    let text = drop_following("speed = 2.0");
    let e = refused(&text, None, "speed = 2.0");
    assert!(e.contains("speed"), "{e}");
}

#[test]
fn wall_friction_on_an_unknown_wall_is_named_with_its_line() {
    let text = GOOD.replace(
        "[effects]",
        "[effects]\nwall_friction = { alpha = 0.1, walls = [\"y_min\", \"floor\"] }",
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(e.line, Some(common::line_of(&text, "wall_friction")), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("floor") && msg.contains("y_min"), "{msg}");
}

#[test]
fn wall_friction_on_a_solid_the_scene_lacks_names_the_solids_it_has() {
    let text = with_probes(&[]).replace(
        "[effects]",
        "[effects]\nwall_friction = { alpha = 0.1, walls = [\"y_min\", \"rok\"] }",
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "effects.wall_friction.walls", "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "wall_friction")), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("`rok`") && msg.contains("rock"), "{msg}");
}

#[test]
fn wall_friction_naming_no_wall_is_refused() {
    let text = GOOD.replace(
        "[effects]",
        "[effects]\nwall_friction = { alpha = 0.1, walls = [] }",
    );
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "effects.wall_friction.walls", "{e}");
    assert!(e.to_string().contains("names no wall"), "{e}");
}

/// `GOOD` with the probes `probes` (each `(name, at)`), and a solid box `rock` from 0.4 to 0.6 m.
fn with_probes(probes: &[(&str, &str)]) -> String {
    let mut text = format!(
        "{GOOD}\n[[solid]]\nname = \"rock\"\nmin = [0.4, 0.0, 0.4]\nmax = [0.6, 0.2, 0.6]\n"
    );
    for (name, at) in probes {
        text.push_str(&format!("\n[[probe]]\nname = \"{name}\"\nat = {at}\n"));
    }
    text
}

#[test]
fn probes_on_the_floor_a_wall_and_a_solid_face_are_valid() {
    let text = with_probes(&[
        ("floor", "[0.2, 0.0, 0.5]"),
        ("wall", "[0.0, 0.1, 0.5]"),
        ("rock_top", "[0.5, 0.2, 0.5]"),
    ]);
    let scene = parse(&text).expect("valid scene");
    assert_eq!(scene.spec.probes.len(), 3);
}

#[test]
fn a_probe_outside_the_container_is_refused_at_its_line() {
    let text = with_probes(&[("out", "[0.2, 1.5, 0.5]")]);
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "probe[0].at", "{e}");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "at = [0.2, 1.5")),
        "{e}"
    );
    assert!(e.to_string().contains("outside the container"), "{e}");
}

#[test]
fn a_probe_deep_inside_a_solid_is_refused_naming_the_solid() {
    let text = with_probes(&[("floor", "[0.2, 0.0, 0.5]"), ("buried", "[0.5, 0.1, 0.5]")]);
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "probe[1].at", "{e}");
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "at = [0.5, 0.1")),
        "{e}"
    );
    assert!(e.to_string().contains("inside solid `rock`"), "{e}");
}

#[test]
fn two_probes_of_one_name_are_refused_at_the_second() {
    let text = with_probes(&[("p", "[0.2, 0.0, 0.5]"), ("p", "[0.3, 0.0, 0.5]")]);
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "probe[1].name", "{e}");
    assert!(e.to_string().contains("used twice"), "{e}");
}

#[test]
fn a_probe_filter_that_is_not_a_positive_time_is_refused() {
    let text = with_probes(&[("p", "[0.2, 0.0, 0.5]")]) + "filter = -0.1\n";
    let e = parse(&text).unwrap_err();
    assert_eq!(e.field, "probe[0].filter", "{e}");
    assert_eq!(e.line, Some(common::line_of(&text, "filter = -0.1")), "{e}");
}

#[test]
fn a_gauge_reading_other_than_wire_or_continuous_is_refused_at_its_line() {
    let text = format!("{GOOD}\n[[gauge]]\nname = \"g\"\nx = 0.5\nz = 0.5\nreading = \"sonar\"\n");
    let e = parse(&text).unwrap_err();
    assert_eq!(
        e.line,
        Some(common::line_of(&text, "reading = \"sonar\"")),
        "{e}"
    );
    assert!(e.to_string().contains("sonar"), "{e}");
}
