//! Particle exports: each file is read back by its format's specification (parsed here, not by
//! the crate that wrote it) and holds every particle of its frame with every field exact; bad
//! folders and formats are refused before the run; a stopped or killed run leaves only complete
//! files; a recording converts to the same particles the run exported.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use macsph::export::{ExportFormat, ExportObserver, ExportOptions};
use macsph_solver::observe::{Frame, Observer};
use macsph_solver::run::{self, Ending, RunOptions};
use macsph_solver::world::World;

mod common;

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The drop at 0.02 m spacing in mixed mode (every particle class), 200 frames a second.
fn small_drop() -> World {
    common::coarse_world("drop.toml", "mixed", |t| {
        t.replacen("[output]\nfps = 25\n", "[output]\nfps = 200\n", 1)
    })
}

/// The same scene as a file, for the command line.
fn small_drop_file(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(common::repo("scenes/drop.toml"))
        .unwrap()
        .replacen("spacing = 0.01\n", "spacing = 0.02\n", 1)
        .replacen("mode = \"sph\"", "mode = \"mixed\"", 1)
        .replacen("[mac]\n", "[mac]\ncell_size = 0.025\n", 1)
        .replacen("[output]\nfps = 25\n", "[output]\nfps = 200\n", 1);
    assert!(text.contains("fps = 200") && text.contains("spacing = 0.02"));
    let path = dir.join("drop.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Keeps every frame the run hands out; asks the run to stop after `stop_after` frames.
#[derive(Default)]
struct Keep {
    frames: Vec<Frame>,
    stop_after: Option<(usize, Arc<AtomicBool>)>,
}

impl Observer for Keep {
    fn wants_frames(&self) -> bool {
        true
    }
    fn wants_velocities(&self) -> bool {
        true
    }
    fn frame(&mut self, f: &Frame) -> anyhow::Result<()> {
        self.frames.push(f.clone());
        if let Some((n, stop)) = &self.stop_after {
            if self.frames.len() >= *n {
                stop.store(true, Ordering::SeqCst);
            }
        }
        Ok(())
    }
}

/// Runs `world` for `steps` steps exporting `formats` into `dir`; the frames handed out.
fn export_run(world: &mut World, dir: &Path, formats: Vec<ExportFormat>, steps: u64) -> Vec<Frame> {
    let mut keep = Keep::default();
    let mut export = ExportObserver::create(ExportOptions::new(dir, formats)).unwrap();
    let opts = RunOptions {
        steps: Some(steps),
        ..RunOptions::default()
    };
    run::run(world, &mut [&mut keep, &mut export], &opts).unwrap();
    assert_eq!(export.stats().frames, keep.frames.len() as u64);
    keep.frames
}

/// One column per property, in file order.
type Columns = BTreeMap<String, Vec<f64>>;

/// Reads a binary little-endian PLY file by the format's specification: an ASCII header
/// (`ply`, `format`, `element`, `property TYPE NAME`, `end_header`), then one fixed-size
/// record per vertex.
fn read_ply(path: &Path) -> Columns {
    let bytes = std::fs::read(path).unwrap();
    let end = b"end_header\n";
    let at = bytes
        .windows(end.len())
        .position(|w| w == end)
        .unwrap_or_else(|| panic!("{}: no end_header", path.display()));
    let header = std::str::from_utf8(&bytes[..at]).unwrap();
    let mut lines = header.lines();
    assert_eq!(lines.next(), Some("ply"), "{}", path.display());
    let mut count = None;
    let mut props: Vec<(String, String)> = Vec::new();
    for l in lines {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            ["format", f, v] => assert_eq!((*f, *v), ("binary_little_endian", "1.0")),
            ["element", "vertex", n] => count = Some(n.parse::<usize>().unwrap()),
            ["element", other, _] => panic!("unexpected element {other}"),
            ["property", ty, name] => props.push((ty.to_string(), name.to_string())),
            ["comment", ..] | ["obj_info", ..] => {}
            _ => panic!("{}: unexpected header line {l:?}", path.display()),
        }
    }
    let n = count.expect("an element vertex");
    let mut data = &bytes[at + end.len()..];
    let mut cols: Columns = props.iter().map(|(_, p)| (p.clone(), Vec::new())).collect();
    for _ in 0..n {
        for (ty, name) in &props {
            let (v, size) = match ty.as_str() {
                "float" | "float32" => {
                    (f32::from_le_bytes(data[..4].try_into().unwrap()) as f64, 4)
                }
                "uint" | "uint32" => (u32::from_le_bytes(data[..4].try_into().unwrap()) as f64, 4),
                "uchar" | "uint8" => (data[0] as f64, 1),
                t => panic!("unexpected property type {t}"),
            };
            cols.get_mut(name).unwrap().push(v);
            data = &data[size..];
        }
    }
    assert!(
        data.is_empty(),
        "{}: {} bytes after the last vertex",
        path.display(),
        data.len()
    );
    cols
}

/// Reads a legacy binary VTK unstructured grid by the format's specification (big-endian
/// numbers; `POINTS`, `CELLS`, `CELL_TYPES`, then `POINT_DATA` with `SCALARS`/`LOOKUP_TABLE`
/// and `VECTORS`). Returns the columns `x y z id class vx vy vz density pressure` and the
/// cells, which must all be vertices (type 1).
fn read_vtk(path: &Path) -> (Columns, Vec<Vec<i32>>) {
    let bytes = std::fs::read(path).unwrap();
    let mut at = 0;
    let line = |at: &mut usize| -> String {
        while *at < bytes.len() && bytes[*at].is_ascii_whitespace() {
            *at += 1;
        }
        let start = *at;
        while *at < bytes.len() && bytes[*at] != b'\n' {
            *at += 1;
        }
        let l = String::from_utf8(bytes[start..*at].to_vec()).unwrap();
        *at += 1;
        l
    };
    assert!(line(&mut at).starts_with("# vtk DataFile Version"));
    let _title = line(&mut at);
    assert_eq!(line(&mut at), "BINARY");
    assert_eq!(line(&mut at), "DATASET UNSTRUCTURED_GRID");
    let be4 = |at: &mut usize| -> [u8; 4] {
        let b = bytes[*at..*at + 4].try_into().unwrap();
        *at += 4;
        b
    };
    let mut cols = Columns::new();
    let mut cells = Vec::new();
    let mut n = 0;
    let mut vertex_types = 0;
    loop {
        let l = line(&mut at);
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            [] => break,
            ["POINTS", count, "float"] => {
                n = count.parse().unwrap();
                for _ in 0..n {
                    for c in ["x", "y", "z"] {
                        let v = f32::from_be_bytes(be4(&mut at)) as f64;
                        cols.entry(c.into()).or_default().push(v);
                    }
                }
            }
            ["CELL_TYPES", count] => {
                vertex_types = count.parse::<usize>().unwrap();
                for _ in 0..vertex_types {
                    assert_eq!(
                        i32::from_be_bytes(be4(&mut at)),
                        1,
                        "a cell that is not a vertex"
                    );
                }
            }
            ["CELLS", count, size] => {
                let (count, size): (usize, usize) = (count.parse().unwrap(), size.parse().unwrap());
                let mut left = size;
                for _ in 0..count {
                    let k = i32::from_be_bytes(be4(&mut at));
                    let cell = (0..k).map(|_| i32::from_be_bytes(be4(&mut at))).collect();
                    cells.push(cell);
                    left -= 1 + k as usize;
                }
                assert_eq!(left, 0, "CELLS size");
            }
            ["POINT_DATA", m] => assert_eq!(m.parse::<usize>().unwrap(), n),
            ["CELL_DATA", _] => {}
            ["SCALARS", name, ty, "1"] => {
                assert_eq!(line(&mut at), "LOOKUP_TABLE default");
                let col = cols.entry(name.to_string()).or_default();
                for _ in 0..n {
                    let v = match *ty {
                        "float" => f32::from_be_bytes(be4(&mut at)) as f64,
                        "unsigned_int" => u32::from_be_bytes(be4(&mut at)) as f64,
                        "unsigned_char" => {
                            at += 1;
                            bytes[at - 1] as f64
                        }
                        t => panic!("unexpected scalar type {t}"),
                    };
                    col.push(v);
                }
            }
            ["VECTORS", "velocity", "float"] => {
                for _ in 0..n {
                    for c in ["vx", "vy", "vz"] {
                        let v = f32::from_be_bytes(be4(&mut at)) as f64;
                        cols.entry(c.into()).or_default().push(v);
                    }
                }
            }
            _ => panic!("{}: unexpected line {l:?}", path.display()),
        }
    }
    assert_eq!(
        vertex_types,
        cells.len(),
        "{}: a type for every cell",
        path.display()
    );
    (cols, cells)
}

/// The columns a frame should produce, in the files' names.
fn expected(f: &Frame) -> Columns {
    let mut c = Columns::new();
    let mut put = |name: &str, v: Vec<f64>| {
        c.insert(name.to_owned(), v);
    };
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        put(name, f.positions.iter().map(|p| p[k] as f64).collect());
    }
    for (k, name) in ["vx", "vy", "vz"].iter().enumerate() {
        put(name, f.velocities.iter().map(|v| v[k] as f64).collect());
    }
    put("id", f.ids.iter().map(|&i| i as f64).collect());
    put("class", f.classes.iter().map(|&c| c as u8 as f64).collect());
    put("density", f.densities.iter().map(|&d| d as f64).collect());
    put("pressure", f.pressures.iter().map(|&p| p as f64).collect());
    c
}

/// Compares bit for bit (NaN equals NaN).
fn assert_columns_eq(got: &Columns, want: &Columns, what: &str) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{what}: fields"
    );
    for (name, w) in want {
        let g = &got[name];
        assert_eq!(g.len(), w.len(), "{what}: {name} count");
        for (i, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                a.to_bits() == b.to_bits(),
                "{what}: {name}[{i}] is {a}, the frame had {b}"
            );
        }
    }
}

fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

fn leftovers(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(".part"))
        .collect()
}

#[test]
fn ply_files_hold_every_particle_of_every_frame_with_every_field_exact() {
    let dir = scratch("ply");
    let mut world = small_drop();
    let frames = export_run(&mut world, &dir, vec![ExportFormat::Ply], 60);
    assert!(frames.len() >= 3, "only {} frames", frames.len());
    let files = files_with(&dir, "ply");
    assert_eq!(files.len(), frames.len());
    for (k, f) in frames.iter().enumerate() {
        let path = dir.join(format!("drop_{k:05}.ply"));
        assert_eq!(files[k], path);
        let cols = read_ply(&path);
        assert_eq!(cols["x"].len(), world.len());
        assert_columns_eq(&cols, &expected(f), &path.display().to_string());
    }
    let classes: std::collections::BTreeSet<u8> =
        frames[0].classes.iter().map(|&c| c as u8).collect();
    assert_eq!(
        classes.len(),
        4,
        "the mixed drop has every class: {classes:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vtk_files_hold_every_particle_of_every_frame_with_every_field_exact() {
    let dir = scratch("vtk");
    let mut world = small_drop();
    let frames = export_run(&mut world, &dir, vec![ExportFormat::Vtk], 60);
    assert!(frames.len() >= 3, "only {} frames", frames.len());
    assert_eq!(files_with(&dir, "vtk").len(), frames.len());
    for (k, f) in frames.iter().enumerate() {
        let path = dir.join(format!("drop_{k:05}.vtk"));
        let (cols, cells) = read_vtk(&path);
        assert_columns_eq(&cols, &expected(f), &path.display().to_string());
        assert_eq!(
            cells.len(),
            f.positions.len(),
            "one vertex cell per particle"
        );
        assert!(cells.iter().enumerate().all(|(i, c)| c == &[i as i32]));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_folder_that_cannot_be_made_is_refused_before_the_run_naming_it() {
    let dir = scratch("unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let scene = small_drop_file(&dir);
    for (target, why) in [
        (file.clone(), "is not a folder"),
        (file.join("below"), "Not a directory"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_macsph"))
            .arg("run")
            .arg(&scene)
            .arg("--export")
            .arg(&target)
            .args(["--quiet", "--steps", "1000000"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "exported to {}", target.display());
        assert!(
            err.contains(&target.display().to_string()) && err.contains(why),
            "the error names neither the path nor the problem: {err:?}"
        );
        assert!(!err.contains("steps to"), "the run started: {err:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unknown_format_is_refused_naming_the_formats_there_are() {
    let dir = scratch("format");
    let scene = small_drop_file(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .arg("--export")
        .arg(dir.join("out"))
        .args(["--export-format", "bgeo", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("bgeo") && err.contains("ply") && err.contains("vtk"),
        "{err:?}"
    );
    assert!(
        !dir.join("out").exists(),
        "the folder was made for a refused run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_stopped_on_request_leaves_every_frame_it_handed_out_complete() {
    let dir = scratch("stopped");
    let mut world = small_drop();
    let stop = Arc::new(AtomicBool::new(false));
    let mut keep = Keep {
        stop_after: Some((4, stop.clone())),
        ..Keep::default()
    };
    let formats = vec![ExportFormat::Ply, ExportFormat::Vtk];
    let mut export = ExportObserver::create(ExportOptions::new(&dir, formats)).unwrap();
    let opts = RunOptions {
        steps: Some(100_000),
        stop: Some(stop),
        ..RunOptions::default()
    };
    let summary = run::run(&mut world, &mut [&mut keep, &mut export], &opts).unwrap();
    assert_eq!(summary.ending, Ending::Stopped);
    assert_eq!(keep.frames.len(), 4);
    assert_eq!(files_with(&dir, "ply").len(), 4);
    assert_eq!(files_with(&dir, "vtk").len(), 4);
    for (k, f) in keep.frames.iter().enumerate() {
        let want = expected(f);
        assert_columns_eq(
            &read_ply(&dir.join(format!("drop_{k:05}.ply"))),
            &want,
            "ply",
        );
        assert_columns_eq(
            &read_vtk(&dir.join(format!("drop_{k:05}.vtk"))).0,
            &want,
            "vtk",
        );
    }
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_run_leaves_no_partial_file_under_a_frame_name() {
    let dir = scratch("killed");
    let scene = small_drop_file(&dir);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .arg("--export")
        .arg(&out)
        .args([
            "--export-format",
            "ply",
            "--export-format",
            "vtk",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !out.is_dir() || files_with(&out, "vtk").len() < 5 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no frames written");
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let (ply, vtk) = (files_with(&out, "ply"), files_with(&out, "vtk"));
    assert!(ply.len() >= 4 && vtk.len() >= 5);
    for p in &ply {
        let n = read_ply(p)["x"].len();
        assert!(n > 1000, "{}: {n} particles", p.display());
    }
    for p in &vtk {
        let (cols, cells) = read_vtk(p);
        assert_eq!(cols["pressure"].len(), cells.len(), "{}", p.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_reports_each_frame_it_exports_and_what_the_frame_cost() {
    let dir = scratch("progress");
    let scene = small_drop_file(&dir);
    let out = dir.join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .arg("--export")
        .arg(&out)
        .args([
            "--export-format",
            "ply",
            "--export-format",
            "vtk",
            "--steps",
            "80",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("export: frame "))
        .collect();
    let written = files_with(&out, "ply");
    assert!(written.len() >= 2, "{err}");
    assert_eq!(
        lines.len(),
        written.len(),
        "a line per frame written: {err}"
    );
    for (k, line) in lines.iter().enumerate() {
        assert!(
            line.starts_with(&format!("export: frame {k}: 2 files, "))
                && line.ends_with(" ms writing particles"),
            "frame {k}: {line}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_converts_to_the_particles_the_run_exported() {
    let dir = scratch("recording");
    let scene = small_drop_file(&dir);
    let (live, conv, rrd) = (dir.join("live"), dir.join("conv"), dir.join("drop.rrd"));
    let run = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .arg("--save")
        .arg(&rrd)
        .arg("--export")
        .arg(&live)
        .args(["--steps", "80", "--quiet"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let export = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("export")
        .arg(&rrd)
        .arg(&conv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&export.stderr);
    assert!(export.status.success(), "{err}");
    assert!(
        err.contains("no density") && err.contains("no pressure") && !err.contains("no velocity"),
        "the conversion should report the MAC markers' missing fields only: {err}"
    );
    let (a, b) = (files_with(&live, "ply"), files_with(&conv, "ply"));
    assert!(a.len() >= 2);
    assert_eq!(
        a.iter().map(|p| p.file_name()).collect::<Vec<_>>(),
        b.iter().map(|p| p.file_name()).collect::<Vec<_>>()
    );
    let by_id = |c: &Columns| -> BTreeMap<u32, Vec<f64>> {
        let names = [
            "x", "y", "z", "class", "vx", "vy", "vz", "density", "pressure",
        ];
        (0..c["id"].len())
            .map(|i| (c["id"][i] as u32, names.iter().map(|n| c[*n][i]).collect()))
            .collect()
    };
    for (pa, pb) in a.iter().zip(&b) {
        let (want, got) = (by_id(&read_ply(pa)), by_id(&read_ply(pb)));
        assert_eq!(want.len(), got.len());
        assert_eq!(
            want.keys().collect::<Vec<_>>(),
            got.keys().collect::<Vec<_>>()
        );
        for (id, w) in &want {
            let g = &got[id];
            let what = format!("{} particle {id}", pb.display());
            assert_eq!(&g[..4], &w[..4], "{what}: position and class");
            let speed = (w[4] * w[4] + w[5] * w[5] + w[6] * w[6]).sqrt();
            for k in 4..7 {
                assert!(
                    (g[k] - w[k]).abs() <= 1e-5 * speed + 1e-7,
                    "{what}: velocity {:?} against {:?}",
                    &g[4..7],
                    &w[4..7]
                );
            }
            if w[3] == 3.0 {
                assert!(
                    g[7].is_nan() && g[8].is_nan(),
                    "{what}: a MAC marker's fields"
                );
            } else {
                assert_eq!(&g[7..], &w[7..], "{what}: density and pressure");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each solid's surface is written once beside the frames, `<scene>_solid_<name>.obj`, in world
/// coordinates: the two cylinders of `scenes/hard/curved_gap.toml` (radius 0.04 m, axes along
/// z at x = 0.22 m), every vertex on a cylinder's round face or on one of its ends.
#[test]
fn each_solid_s_surface_is_written_once_beside_the_frames() {
    let dir = scratch("solids");
    let mut world = common::world("hard/curved_gap.toml");
    export_run(&mut world, &dir, vec![ExportFormat::Ply], 3);
    let solid_files = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains("_solid_"))
        .count();
    assert_eq!(solid_files, 2, "one file per solid");
    for (name, axis_y) in [("lower", 0.06f32), ("upper", 0.165)] {
        let path = dir.join(format!("curved_gap_solid_{name}.obj"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let vertices: Vec<[f32; 3]> = (text.lines())
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let v: Vec<f32> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        let faces = text.lines().filter(|l| l.starts_with("f ")).count();
        assert!(
            vertices.len() >= 16 && faces >= 2 * vertices.len() - 4,
            "{path:?}"
        );
        for v in &vertices {
            let radial = ((v[0] - 0.22).powi(2) + (v[1] - axis_y).powi(2)).sqrt();
            let on_side = (radial - 0.04).abs() < 1e-4;
            let on_end = radial < 0.04 + 1e-4 && (v[2].abs() < 1e-5 || (v[2] - 0.04).abs() < 1e-5);
            assert!(on_side || on_end, "{name}: vertex {v:?} off the cylinder");
        }
    }
}
