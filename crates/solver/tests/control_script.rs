//! The scene's force script: a force in N or m/s², open-ended or timed; a window that overlaps
//! another on the same set, or a force given both ways, is refused with its field and line.

mod common;

use common::scene::tank;

use std::path::Path;

use macsph_solver::scene::Scene;

fn base() -> String {
    tank([0.3, 0.3, 0.1], 0.02)
        .sound(20.0)
        .block("water", [0.0, 0.0, 0.0], [0.3, 0.1, 0.1])
        .gravity()
        .text()
}

fn parse(forces: &str) -> Result<Scene, macsph_solver::scene::SceneError> {
    Scene::parse(
        Path::new("scenes/test.toml"),
        format!("{}\n{forces}", base()),
    )
}

#[test]
fn forces_in_newtons_and_open_ended_are_accepted() {
    parse("[[force]]\nset = \"water\"\nforce = [0.0, 5.0, 0.0]\n").expect("newton, open end");
    parse(
        "[[force]]\nset = \"water\"\nacceleration = [1.0, 0.0, 0.0]\nend = 0.2\n\n\
         [[force]]\nset = \"water\"\nacceleration = [0.0, 1.0, 0.0]\nstart = 0.2\n",
    )
    .expect("back-to-back windows");
}

#[test]
fn overlapping_windows_on_one_set_are_refused_with_their_line() {
    let text = "[[force]]\nset = \"water\"\nacceleration = [1.0, 0.0, 0.0]\nend = 0.3\n\n\
                [[force]]\nset = \"water\"\nacceleration = [0.0, 1.0, 0.0]\nstart = 0.2\n";
    let e = parse(text).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("force[1].start") && msg.contains("overlaps force[0]"),
        "{msg}"
    );
    let line = common::line_of(&format!("{}\n{text}", base()), "start = 0.2");
    assert!(
        msg.contains(&format!("test.toml:{line}:")),
        "{msg} (line {line})"
    );
}

#[test]
fn a_force_given_both_ways_or_neither_is_refused() {
    let both =
        "[[force]]\nset = \"water\"\nacceleration = [0.0, 1.0, 0.0]\nforce = [0.0, 1.0, 0.0]\n";
    let msg = parse(both).unwrap_err().to_string();
    assert!(msg.contains("not both"), "{msg}");
    let neither = "[[force]]\nset = \"water\"\nend = 1.0\n";
    let msg = parse(neither).unwrap_err().to_string();
    assert!(msg.contains("needs `acceleration`"), "{msg}");
    let nan = "[[force]]\nset = \"water\"\nforce = [0.0, nan, 0.0]\n";
    let msg = parse(nan).unwrap_err().to_string();
    assert!(
        msg.contains("force[0].force") && msg.contains("finite"),
        "{msg}"
    );
}
