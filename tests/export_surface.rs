//! Surface meshes: a ball of particles meshes to a closed surface of the ball's volume; the
//! mixed drop's pool, MAC markers and all, meshes to one closed surface at its water level;
//! `run --surface` writes a mesh per frame, as OBJ and PLY alike, and logs the same mesh into
//! the recording.

use std::path::{Path, PathBuf};
use std::process::Command;

use macsph::export::surface::Mesher;
use macsph::export::SurfaceParams;
use macsph_solver::particles::ParticleClass;

mod common;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-surface-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_ball_of_particles_meshes_to_a_closed_surface_of_the_balls_volume() {
    let (s, r) = (0.01f32, 0.1f32);
    let n = (r / s).ceil() as i32 + 1;
    let mut points = Vec::new();
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = [i, j, k].map(|c| (c as f32 + 0.5) * s);
                if p.iter().map(|c| c * c).sum::<f32>() <= r * r {
                    points.push([p[0] + 0.3, p[1] + 0.4, p[2] + 0.5]);
                }
            }
        }
    }
    let params = SurfaceParams::default().resolved(0.5 * s, 1000.0);
    let mut mesher = Mesher::default();
    let mesh = mesher.reconstruct(&points, &params).unwrap();
    assert!(
        mesh.triangles.len() > 1000,
        "{} triangles",
        mesh.triangles.len()
    );
    assert_eq!(mesh.open_edges(), 0, "the ball's surface has holes");
    assert_eq!(mesh.normals.len(), mesh.vertices.len());
    let inward = mesh
        .vertices
        .iter()
        .zip(&mesh.normals)
        .filter(|(v, n)| (v[0] - 0.3) * n[0] + (v[1] - 0.4) * n[1] + (v[2] - 0.5) * n[2] <= 0.0)
        .count();
    assert_eq!(inward, 0, "vertex normals pointing into the ball");
    let ball = 4.0 / 3.0 * std::f64::consts::PI * (r as f64).powi(3);
    let v = mesh.volume();
    eprintln!(
        "ball of {} particles: {} triangles, volume {:+.2} % of the ball's",
        points.len(),
        mesh.triangles.len(),
        100.0 * (v / ball - 1.0)
    );
    assert!(
        (v / ball - 1.0).abs() < 0.03,
        "mesh volume {v:.4e} m³, ball {ball:.4e} m³ ({:+.2} %)",
        100.0 * (v / ball - 1.0)
    );
}

#[test]
fn the_mixed_drops_pool_meshes_at_its_water_level_with_the_mac_markers_inside() {
    let world = common::coarse_world("drop.toml", "mixed", |t| t);
    let p = world.particles();
    assert!(
        p.class.contains(&ParticleClass::Mac),
        "no MAC markers to mesh"
    );
    let positions: Vec<[f32; 3]> = p.x.iter().map(|x| x.to_array()).collect();
    let s = world.params().spacing;
    let params = SurfaceParams::default().resolved(0.5 * s, world.tait().rho0);
    let mut mesher = Mesher::default();
    let mesh = mesher.reconstruct(&positions, &params).unwrap();
    assert_eq!(mesh.open_edges(), 0, "the surface has holes");
    // The pool's level: the depth its particles fill, one spacing cubed each, over the
    // container's floor (0.5 × 0.5 m).
    let pool = positions.iter().filter(|x| x[1] < 0.35).count();
    let level = pool as f32 * s.powi(3) / 0.25;
    let top_row = positions
        .iter()
        .map(|x| x[1])
        .filter(|&y| y < 0.35)
        .fold(0.0f32, f32::max);
    eprintln!("pool: {pool} particles, level {level:.4} m, top row at {top_row:.4} m");
    // Away from the walls and below the drop, the only surface is the pool's top: without the
    // markers there would be another one where the MAC layer begins.
    let mut top = 0;
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for v in &mesh.vertices {
        let inner = (0.1..0.4).contains(&v[0]) && (0.1..0.4).contains(&v[2]);
        if inner && v[1] > 0.05 && v[1] < 0.35 {
            assert!(
                (v[1] - level).abs() <= 0.5 * s,
                "a surface at y = {:.4} m inside the pool (level {level} m)",
                v[1]
            );
            top += 1;
            lo = lo.min(v[1]);
            hi = hi.max(v[1]);
        }
    }
    eprintln!("pool surface: {top} vertices at y = {lo:.4} to {hi:.4} m (level {level} m)");
    assert!(top > 100, "only {top} vertices on the pool's surface");
}

/// A mesh as files hold it: vertices (m) and 0-based triangles.
type Mesh = (Vec<[f32; 3]>, Vec<[u32; 3]>);

/// Reads an OBJ file by its grammar (`v x y z`, `f a b c`, 1-based), every index in range.
fn read_obj(path: &Path) -> Mesh {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for l in text.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.first() {
            Some(&"v") => {
                assert_eq!(w.len(), 4, "{l:?}");
                let c: Vec<f32> = w[1..].iter().map(|c| c.parse().unwrap()).collect();
                assert!(c.iter().all(|c| c.is_finite()), "{l:?}");
                v.push([c[0], c[1], c[2]]);
            }
            Some(&"f") => {
                assert_eq!(w.len(), 4, "{l:?}");
                let i: Vec<u32> = w[1..]
                    .iter()
                    .map(|c| c.parse::<u32>().unwrap() - 1)
                    .collect();
                f.push([i[0], i[1], i[2]]);
            }
            Some(c) if c.starts_with('#') => {}
            None => {}
            _ => panic!("{}: unexpected line {l:?}", path.display()),
        }
    }
    let n = v.len() as u32;
    assert!(
        f.iter().flatten().all(|&i| i < n),
        "{}: index out of range",
        path.display()
    );
    (v, f)
}

/// Reads a binary little-endian PLY mesh by the format's specification: `element vertex`
/// with `property float x/y/z`, then `element face` with
/// `property list uchar uint vertex_indices`, every face a triangle.
fn read_mesh_ply(path: &Path) -> Mesh {
    let bytes = std::fs::read(path).unwrap();
    let end = b"end_header\n";
    let at = bytes.windows(end.len()).position(|w| w == end).unwrap();
    let header: Vec<&str> = std::str::from_utf8(&bytes[..at]).unwrap().lines().collect();
    let count = |element: &str| -> usize {
        let prefix = format!("element {element} ");
        let l = header.iter().find(|l| l.starts_with(&prefix)).unwrap();
        l[prefix.len()..].parse().unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    let body: Vec<String> = header
        .iter()
        .filter(|l| !l.starts_with("comment"))
        .map(|l| l.to_string())
        .collect();
    let want = [
        "ply".to_owned(),
        "format binary_little_endian 1.0".to_owned(),
        format!("element vertex {nv}"),
        "property float x".to_owned(),
        "property float y".to_owned(),
        "property float z".to_owned(),
        format!("element face {nf}"),
        "property list uchar uint vertex_indices".to_owned(),
    ];
    assert_eq!(body, want, "{}: header", path.display());
    let mut data = &bytes[at + end.len()..];
    let word = |data: &mut &[u8]| {
        let w = u32::from_le_bytes(data[..4].try_into().unwrap());
        *data = &data[4..];
        w
    };
    let v: Vec<[f32; 3]> = (0..nv)
        .map(|_| [0; 3].map(|_| f32::from_bits(word(&mut data))))
        .collect();
    let mut f = Vec::with_capacity(nf);
    for _ in 0..nf {
        assert_eq!(data[0], 3, "a face that is not a triangle");
        data = &data[1..];
        f.push([word(&mut data), word(&mut data), word(&mut data)]);
    }
    assert!(
        data.is_empty(),
        "{}: bytes after the last face",
        path.display()
    );
    (v, f)
}

#[test]
fn run_surface_writes_the_same_mesh_a_frame_as_obj_ply_and_in_the_recording() {
    let dir = scratch("run");
    let text = std::fs::read_to_string(common::repo("scenes/drop.toml"))
        .unwrap()
        .replacen("spacing = 0.01\n", "spacing = 0.02\n", 1)
        .replacen("[output]\nfps = 25\n", "[output]\nfps = 200\n", 1);
    let scene = dir.join("drop.toml");
    std::fs::write(&scene, text).unwrap();
    let (out, rrd) = (dir.join("out"), dir.join("drop.rrd"));
    let run = Command::new(env!("CARGO_BIN_EXE_macsph"))
        .arg("run")
        .arg(&scene)
        .arg("--save")
        .arg(&rrd)
        .arg("--export")
        .arg(&out)
        .args([
            "--surface",
            "--surface-format",
            "obj",
            "--surface-format",
            "ply",
        ])
        .args(["--steps", "60", "--quiet"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary = macsph::stream::decode_rrd(&rrd).unwrap();
    let logged = summary
        .entity("fluid/surface")
        .expect("fluid/surface in the recording")
        .counts_by_time("step", "Mesh3D:vertex_positions");
    let mut objs: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    objs.sort();
    assert!(objs.len() >= 2, "{objs:?}");
    assert_eq!(logged.len(), objs.len(), "meshes logged per frame");
    for (k, (path, (_, &vertices))) in objs.iter().zip(&logged).enumerate() {
        assert_eq!(path, &out.join(format!("drop_surface_{k:05}.obj")));
        let (v, f) = read_obj(path);
        assert!(f.len() > 1000, "{}: {} triangles", path.display(), f.len());
        assert_eq!(
            v.len(),
            vertices,
            "{}: vertices against the recording",
            path.display()
        );
        let ply = read_mesh_ply(&out.join(format!("drop_surface_{k:05}.ply")));
        assert!(
            ply == (v, f),
            "frame {k}: the PLY mesh differs from the OBJ mesh"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
