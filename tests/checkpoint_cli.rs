//! Checkpoints on the command line: `macsph resume` carries on a run to the bit (its metrics and
//! its exported files), a kill while a checkpoint is written leaves the one before it whole,
//! `run --from` branches under a changed scene and refuses a change of what the world is made
//! of, and a damaged file is refused naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use macsph_solver::checkpoint::Checkpoint;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_macsph"))
}

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// A fresh folder for one test.
fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-ckpt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "macsph failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn failed(out: Output) -> String {
    assert!(
        !out.status.success(),
        "macsph succeeded where it should not"
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The checkpoints in `dir`, oldest first (their names carry the step).
fn checkpoints(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|e| e == "ckpt"));
    v.sort();
    v
}

/// The CSV's rows by step, without the wall-time columns.
fn metric_rows(path: &Path) -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].ends_with("_ms"))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].to_string(),
                keep.iter().map(|&i| f[i].to_string()).collect(),
            )
        })
        .collect()
}

#[test]
fn resume_gives_the_uninterrupted_runs_metrics_and_exported_files_to_the_bit() {
    let dir = tmp("resume");
    let scene = repo("scenes/cubes_coarse.toml");
    ok(bin()
        .arg("run")
        .arg(&scene)
        .args(["--until", "0.2", "--quiet", "--checkpoint-every", "0.1"])
        .arg("--checkpoint-dir")
        .arg(dir.join("ck"))
        .arg("--metrics")
        .arg(dir.join("whole.csv"))
        .arg("--export")
        .arg(dir.join("whole"))
        .output()
        .unwrap());
    let cks = checkpoints(&dir.join("ck"));
    assert_eq!(cks.len(), 2, "checkpoints at 0.1 and 0.2 s: {cks:?}");
    ok(bin()
        .arg("resume")
        .arg(&cks[0])
        .args(["--until", "0.2", "--quiet"])
        .arg("--metrics")
        .arg(dir.join("rest.csv"))
        .arg("--export")
        .arg(dir.join("rest"))
        .output()
        .unwrap());

    let whole = metric_rows(&dir.join("whole.csv"));
    let rest = metric_rows(&dir.join("rest.csv"));
    let from = whole
        .iter()
        .position(|r| r.0 == rest[0].0)
        .expect("the step");
    assert!(from > 100 && rest.len() > 100);
    assert_eq!(&whole[from..], &rest[..], "the resumed metrics");

    let files: Vec<PathBuf> = std::fs::read_dir(dir.join("rest"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(files.len() >= 2, "{files:?}");
    for f in files {
        let twin = dir.join("whole").join(f.file_name().unwrap());
        assert!(
            std::fs::read(&f).unwrap() == std::fs::read(&twin).unwrap(),
            "{} differs from the uninterrupted run's",
            f.display()
        );
    }
}

#[test]
fn a_kill_while_a_checkpoint_is_written_leaves_the_one_before_it_whole() {
    // The full-size thin cubes (68 k particles, 6.6 MB a checkpoint) write one every step; the
    // kill comes the moment a checkpoint's temporary file is seen, after 1 to 4 whole ones.
    let scene = repo("scenes/cubes_thin.toml");
    let mut inside = 0;
    for whole in 1..=4 {
        let dir = tmp(&format!("kill{whole}"));
        let mut child = bin()
            .arg("run")
            .arg(&scene)
            .args(["--quiet", "--checkpoint-every", "1e-6"])
            .arg("--checkpoint-dir")
            .arg(&dir)
            .spawn()
            .unwrap();
        let writing = |dir: &Path| {
            (std::fs::read_dir(dir).into_iter().flatten().flatten())
                .any(|e| e.file_name().to_string_lossy().ends_with(".part"))
        };
        let t0 = std::time::Instant::now();
        while !(checkpoints(&dir).len() >= whole && writing(&dir)) {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "no checkpoint written"
            );
            std::thread::sleep(Duration::from_micros(200));
        }
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        inside += usize::from(writing(&dir));
        let last = checkpoints(&dir).pop().unwrap();
        let world = Checkpoint::read(&last).and_then(Checkpoint::resume);
        let mut world = world.unwrap_or_else(|e| panic!("{}: {e}", last.display()));
        world.step().unwrap_or_else(|e| panic!("{e}"));
        let _ = std::fs::remove_dir_all(&dir);
    }
    eprintln!("{inside} of 4 kills left a checkpoint half written");
    assert!(
        inside > 0,
        "no kill landed inside a write: the test tested nothing"
    );
}

#[test]
fn a_branch_with_another_viscosity_starts_on_the_originals_frame_and_then_differs() {
    let dir = tmp("branch");
    let scene = repo("scenes/cubes_coarse.toml");
    // Checkpoints every 0.08 s: on a frame of the 25 frames a second.
    ok(bin()
        .arg("run")
        .arg(&scene)
        .args(["--until", "0.2", "--quiet", "--checkpoint-every", "0.08"])
        .arg("--checkpoint-dir")
        .arg(dir.join("ck"))
        .arg("--export")
        .arg(dir.join("original"))
        .output()
        .unwrap());
    let text = std::fs::read_to_string(&scene).unwrap();
    let thick = text.replacen("alpha = 0.02", "alpha = 0.2", 1);
    assert_ne!(text, thick);
    let branch_scene = dir.join("cubes_coarse.toml");
    std::fs::write(&branch_scene, thick).unwrap();
    let cks = checkpoints(&dir.join("ck"));
    ok(bin()
        .arg("run")
        .arg(&branch_scene)
        .arg("--from")
        .arg(&cks[0])
        .args(["--until", "0.2", "--quiet", "--export"])
        .arg(dir.join("branch"))
        .output()
        .unwrap());
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join("branch"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let name = |p: &Path| p.file_name().unwrap().to_string_lossy().into_owned();
    assert_eq!(
        name(&files[0]),
        "cubes_coarse_00002.ply",
        "the branch's first frame is the original's at 0.08 s"
    );
    let same = |f: &Path| {
        std::fs::read(f).unwrap() == std::fs::read(dir.join("original").join(name(f))).unwrap()
    };
    assert!(same(&files[0]), "the first frame equals the original's");
    assert!(files.len() >= 3);
    for f in &files[1..] {
        assert!(
            !same(f),
            "{} is the original's: the viscosity did nothing",
            name(f)
        );
    }
}

#[test]
fn a_branch_that_changes_the_spacing_is_refused_naming_the_field() {
    let dir = tmp("spacing");
    let scene = repo("scenes/cubes_coarse.toml");
    ok(bin()
        .arg("run")
        .arg(&scene)
        .args(["--steps", "3", "--quiet", "--checkpoint-every", "1e-6"])
        .arg("--checkpoint-dir")
        .arg(&dir)
        .output()
        .unwrap());
    let text = std::fs::read_to_string(&scene).unwrap();
    let other = dir.join("other.toml");
    std::fs::write(
        &other,
        text.replacen("spacing = 0.02", "spacing = 0.025", 1),
    )
    .unwrap();
    let cks = checkpoints(&dir);
    let err = failed(
        bin()
            .arg("run")
            .arg(&other)
            .arg("--from")
            .arg(&cks[0])
            .args(["--steps", "1", "--quiet"])
            .output()
            .unwrap(),
    );
    assert!(err.contains("`particles.spacing`"), "{err}");
    assert!(err.contains("0.02") && err.contains("0.025"), "{err}");
}

#[test]
fn resume_refuses_a_damaged_checkpoint_naming_the_file_and_the_checksum() {
    let dir = tmp("damaged");
    ok(bin()
        .arg("run")
        .arg(repo("scenes/cubes_coarse.toml"))
        .args(["--steps", "3", "--quiet", "--checkpoint-every", "1e-6"])
        .arg("--checkpoint-dir")
        .arg(&dir)
        .output()
        .unwrap());
    let ck = checkpoints(&dir).pop().unwrap();
    let mut bytes = std::fs::read(&ck).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x10;
    let bad = dir.join("bad.ckpt");
    std::fs::write(&bad, &bytes).unwrap();
    let err = failed(bin().arg("resume").arg(&bad).output().unwrap());
    assert!(
        err.contains("bad.ckpt") && err.contains("checksum"),
        "{err}"
    );
}

#[test]
fn an_unusable_checkpoint_folder_is_refused_before_the_first_step() {
    let dir = tmp("unusable");
    let blocker = dir.join("a_file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let err = failed(
        bin()
            .arg("run")
            .arg(repo("scenes/cubes_coarse.toml"))
            .args(["--steps", "3", "--quiet", "--checkpoint-every", "0.1"])
            .arg("--checkpoint-dir")
            .arg(blocker.join("sub"))
            .output()
            .unwrap(),
    );
    assert!(err.contains("--checkpoint-dir"), "{err}");
}
