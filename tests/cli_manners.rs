//! The command line's manners: a run that keeps nothing says so, and a reader that closes the
//! pipe early (`macsph check … | head -3`) ends the output quietly, and `--mode` takes only the
//! solver's modes.

use std::process::{Command, Output, Stdio};

mod common;

fn macsph(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_macsph"));
    c.args(args);
    c
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn a_run_without_any_output_warns_and_one_with_an_output_does_not() {
    let scene = common::repo("scenes/cubes_coarse.toml");
    let scene = scene.to_str().unwrap();
    let bare = macsph(&["run", scene, "--steps", "2", "--quiet"])
        .output()
        .expect("runs macsph");
    assert!(bare.status.success(), "{}", stderr(&bare));
    let e = stderr(&bare);
    assert!(
        e.contains("warning:") && e.contains("no output") && e.contains("cubes_coarse.toml"),
        "no warning for a run that keeps nothing: {e:?}"
    );

    let csv = std::env::temp_dir().join(format!("macsph-cli-manners-{}.csv", std::process::id()));
    let with_metrics = macsph(&["run", scene, "--steps", "2", "--quiet", "--metrics"])
        .arg(&csv)
        .output()
        .expect("runs macsph");
    let _ = std::fs::remove_file(&csv);
    assert!(with_metrics.status.success(), "{}", stderr(&with_metrics));
    assert!(
        !stderr(&with_metrics).contains("warning"),
        "a run writing metrics warned: {:?}",
        stderr(&with_metrics)
    );
}

/// `check` and `explain` into a pipe whose reader has already gone: exit 0, nothing on stderr.
#[test]
fn a_closed_stdout_pipe_ends_check_and_explain_quietly() {
    let scene = common::repo("scenes/drop.toml");
    for cmd in ["check", "explain"] {
        let (reader, writer) = std::io::pipe().expect("a pipe");
        drop(reader);
        let out = macsph(&[cmd, scene.to_str().unwrap()])
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .expect("runs macsph");
        assert!(
            out.status.success(),
            "macsph {cmd} into a closed pipe: {}, stderr {:?}",
            out.status,
            stderr(&out)
        );
        assert_eq!(stderr(&out), "", "macsph {cmd} into a closed pipe");
    }
    // The same output into an open pipe is whole.
    let out = macsph(&["check", scene.to_str().unwrap()])
        .output()
        .expect("runs macsph");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with("scene ") && text.contains("particles: 71724 fluid"),
        "{text}"
    );
}

/// `--mode` takes the solver's modes, names them when given another, and overrides the scene's.
#[test]
fn mode_takes_the_solvers_modes_and_names_them_when_given_another() {
    let scene = common::repo("scenes/drop.toml");
    let scene = scene.to_str().unwrap();
    let bad = macsph(&["check", scene, "--mode", "lattice"])
        .output()
        .expect("runs macsph");
    assert!(!bad.status.success(), "--mode lattice was accepted");
    let e = stderr(&bad);
    assert!(
        e.contains("lattice") && e.contains("sph") && e.contains("mac") && e.contains("mixed"),
        "the refusal names the value and the modes: {e:?}"
    );
    let mixed = macsph(&["check", scene, "--mode", "mixed"])
        .output()
        .expect("runs macsph");
    assert!(mixed.status.success(), "{}", stderr(&mixed));
    let text = String::from_utf8_lossy(&mixed.stdout);
    assert!(text.contains("mode mixed"), "{text}");
}
