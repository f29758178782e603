//! Triangle meshes read from OBJ (`tobj`) and STL (`stl_io`, ASCII and binary) files, and the
//! checks a solid's mesh must pass before a run starts: finite vertices, no degenerate triangles,
//! closed (every edge shared by exactly two triangles) where a closed surface is needed, and not
//! so many triangles that building the solid would take longer than the run's first steps.
//!
//! Why these crates: both read their formats completely (OBJ's polygons triangulated, STL's two
//! encodings told apart by content) and weld nothing silently; `stl_io` indexes an STL's
//! triangle soup by exact vertex equality, which the closedness check then relies on.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;

/// The most triangles a solid's mesh may have: its signed distance grid is built with one
/// nearest-triangle query per node through a bounding volume tree, so this bounds the build
/// (the build of a 100 000-triangle mesh is not yet measured).
pub const MAX_TRIANGLES: usize = 2_000_000;

/// A triangle's area below this fraction of the mesh's bounding-box diagonal squared counts as
/// degenerate (zero area, or a sliver whose normal is rounding).
pub const DEGENERATE_AREA: f32 = 1e-10;

/// An indexed triangle mesh, metres, in the file's own frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// What is wrong with a mesh file, in words for a scene error.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshError(pub String);

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl TriangleMesh {
    /// Read `path`: `.obj` or `.stl` (by extension, case-insensitive). Errors do not repeat the
    /// path: the caller names it.
    pub fn load(path: &Path) -> Result<TriangleMesh, MeshError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if !path.is_file() {
            return Err(MeshError("cannot read the file: no such file".into()));
        }
        let mesh = match ext.as_str() {
            "obj" => Self::load_obj(path),
            "stl" => Self::load_stl(path),
            _ => Err("its name must end in .obj or .stl".into()),
        }
        .map_err(|e| MeshError(format!("cannot read the file: {e}")))?;
        if mesh.triangles.is_empty() {
            return Err(MeshError("the file holds no triangle".into()));
        }
        Ok(mesh)
    }

    fn load_obj(path: &Path) -> Result<TriangleMesh, String> {
        let options = tobj::LoadOptions {
            triangulate: true,
            ..tobj::LoadOptions::default()
        };
        let (models, _) = tobj::load_obj(path, &options).map_err(|e| e.to_string())?;
        let mut mesh = TriangleMesh::default();
        for model in models {
            let m = &model.mesh;
            let base = mesh.vertices.len() as u32;
            mesh.vertices.extend(
                m.positions
                    .chunks_exact(3)
                    .map(|p| Vec3::new(p[0], p[1], p[2])),
            );
            mesh.triangles.extend(
                m.indices
                    .chunks_exact(3)
                    .map(|t| [base + t[0], base + t[1], base + t[2]]),
            );
        }
        Ok(mesh.welded())
    }

    fn load_stl(path: &Path) -> Result<TriangleMesh, String> {
        let mut file = std::fs::File::open(path).map_err(|e| e.to_string())?;
        let stl = stl_io::read_stl(&mut file).map_err(|e| e.to_string())?;
        Ok(TriangleMesh {
            vertices: stl.vertices.iter().map(|v| Vec3::from(v.0)).collect(),
            triangles: stl
                .faces
                .iter()
                .map(|f| f.vertices.map(|i| i as u32))
                .collect(),
        })
    }

    /// Vertices at exactly the same place merged (OBJ files split them per model).
    fn welded(self) -> TriangleMesh {
        let mut index: HashMap<[u32; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let remap: Vec<u32> = (self.vertices.iter())
            .map(|v| {
                *index
                    .entry(v.to_array().map(f32::to_bits))
                    .or_insert_with(|| {
                        vertices.push(*v);
                        vertices.len() as u32 - 1
                    })
            })
            .collect();
        TriangleMesh {
            vertices,
            triangles: (self.triangles.iter())
                .map(|t| t.map(|i| remap[i as usize]))
                .collect(),
        }
    }

    /// The smallest box holding every vertex.
    pub fn bounds(&self) -> crate::geometry::Aabb {
        let (lo, hi) = self.vertices.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), &v| (lo.min(v), hi.max(v)),
        );
        crate::geometry::Aabb::new(lo, hi)
    }

    /// Every vertex multiplied by `scale`, component-wise.
    pub fn scaled(mut self, scale: Vec3) -> TriangleMesh {
        for v in &mut self.vertices {
            *v *= scale;
        }
        if scale.x * scale.y * scale.z < 0.0 {
            // A mirroring scale turns the triangles inside out: keep them facing outwards.
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        self
    }

    /// The checks a solid's mesh must pass: finite vertices, indices in range, at most
    /// [`MAX_TRIANGLES`], no degenerate triangle, and (with `closed`) no open edge.
    pub fn check(&self, closed: bool) -> Result<(), MeshError> {
        if let Some(i) = self.vertices.iter().position(|v| !v.is_finite()) {
            return Err(MeshError(format!(
                "vertex {} is not a finite point: {:?}",
                i + 1,
                self.vertices[i].to_array()
            )));
        }
        if self.triangles.len() > MAX_TRIANGLES {
            return Err(MeshError(format!(
                "{} triangles, more than the {MAX_TRIANGLES} a solid may have; simplify the mesh",
                self.triangles.len()
            )));
        }
        let n = self.vertices.len() as u32;
        if let Some(t) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&i| i >= n))
        {
            return Err(MeshError(format!(
                "triangle {} names a vertex the file does not have",
                t + 1
            )));
        }
        let diagonal2 = self.bounds().size().length_squared();
        let degenerate = (self.triangles.iter())
            .filter(|t| self.area(t) <= DEGENERATE_AREA * diagonal2)
            .count();
        if degenerate > 0 {
            let first = (self.triangles.iter())
                .position(|t| self.area(t) <= DEGENERATE_AREA * diagonal2)
                .expect("counted");
            return Err(MeshError(format!(
                "{degenerate} degenerate (zero-area) triangles, the first is triangle {}; remove \
                 them",
                first + 1
            )));
        }
        if closed {
            let open = self.open_edges();
            if open > 0 {
                return Err(MeshError(format!(
                    "the mesh is not closed: {open} open edges (an edge must be shared by exactly \
                     two triangles); close it, or give `thickness` to make it a shell"
                )));
            }
        }
        Ok(())
    }

    fn area(&self, t: &[u32; 3]) -> f32 {
        let [a, b, c] = t.map(|i| self.vertices[i as usize]);
        0.5 * (b - a).cross(c - a).length()
    }

    /// How many edges are not shared by exactly two triangles.
    pub fn open_edges(&self) -> usize {
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        uses.values().filter(|&&u| u != 2).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> TriangleMesh {
        TriangleMesh {
            vertices: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_tetrahedron_is_closed_and_one_face_less_has_three_open_edges() {
        let mut m = tetrahedron();
        assert_eq!(m.open_edges(), 0);
        assert!(m.check(true).is_ok());
        m.triangles.pop();
        assert_eq!(m.open_edges(), 3);
        let e = m.check(true).unwrap_err().0;
        assert!(e.contains("3 open edges"), "{e}");
        assert!(m.check(false).is_ok());
    }

    #[test]
    fn a_zero_area_triangle_and_a_nan_vertex_are_refused() {
        let mut m = tetrahedron();
        m.triangles.push([0, 0, 1]);
        assert!(m.check(false).unwrap_err().0.contains("1 degenerate"));
        let mut m = tetrahedron();
        m.vertices[2].y = f32::NAN;
        assert!(m.check(false).unwrap_err().0.contains("vertex 3"));
    }

    #[test]
    fn a_mirroring_scale_keeps_the_triangles_facing_out() {
        let m = tetrahedron().scaled(Vec3::new(-1.0, 1.0, 1.0));
        assert_eq!(m.triangles[0], [0, 1, 2]);
        assert_eq!(m.vertices[1], Vec3::new(-1.0, 0.0, 0.0));
    }
}
