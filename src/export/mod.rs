//! Results that leave the viewer: one particle file per output frame for renderers and
//! post-processors, and optionally a reconstructed surface mesh per frame.
//!
//! | format | file | written with | read by |
//! | --- | --- | --- | --- |
//! | PLY, binary little-endian | `<scene>_<frame:05>.ply` | `ply-rs-bw` (the PLY crate Rerun already uses) | Blender, Houdini, MeshLab |
//! | legacy VTK, binary (big-endian, as the format requires), `UNSTRUCTURED_GRID` with one vertex cell per particle | `<scene>_<frame:05>.vtk` | `vtkio` | ParaView, VisIt, meshio |
//! | surface mesh, Wavefront OBJ or binary PLY | `<scene>_surface_<frame:05>.obj` / `.ply` | [`surface`], meshed by `splashsurf_lib` | every 3D tool |
//! | each solid's surface, once per run, as the surfaces' format | `<scene>_solid_<name>.obj` / `.ply` | the solid's triangles, world coordinates | every 3D tool |
//!
//! Every particle file holds, per particle: the position (`x y z`, m), the stable `id`, the
//! `class` (0 SPH, 1 MIXA, 2 MIXB, 3 MAC), the velocity (`vx vy vz`, m/s), `density`
//! (kg/m³) and `pressure` (Pa). A field a source does not have (a recording made without
//! velocities) is written as NaN, an id as `u32::MAX`. The formats are those renderers and
//! post-processors read natively; docs/export.md lists the fields and who reads what.
//!
//! [`ExportObserver`] runs the writing on a thread of its own, as the recorder does: the
//! simulation copies each frame into a recycled buffer and hands it over a bounded channel,
//! waiting only when the exporter is that many frames behind (no frame is ever dropped). Every
//! file is written whole under a temporary name (`.<name>.part`) and then renamed, so a run
//! that is stopped or killed leaves each finished frame complete and no half-written file
//! under a final name. [`recording`] converts an existing `.rrd` the same way.
//!
//! Why one file of some 750 lines: about 660 of code (frames, the observer, its thread and its
//! arguments, which share the counters) and its unit tests. Formats and surfaces have their own.

mod formats;
pub mod recording;
pub mod surface;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _};
use crossbeam_channel::{bounded, Receiver, Sender};

pub use formats::{write_mesh_ply, write_obj, write_ply, write_vtk};
pub use surface::{SurfaceMesh, SurfaceParams};

use macsph_solver::observe::{Frame, Observer, RunInfo, SolidSurface};
use macsph_solver::particles::ParticleClass;

/// A file format for particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum ExportFormat {
    /// Binary little-endian PLY (`.ply`).
    Ply,
    /// Legacy binary VTK, an unstructured grid of vertex cells (`.vtk`).
    Vtk,
}

impl ExportFormat {
    /// The file name extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::Ply => "ply",
            ExportFormat::Vtk => "vtk",
        }
    }
}

/// A file format for surface meshes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum MeshFormat {
    /// Wavefront OBJ, text (`.obj`).
    Obj,
    /// Binary little-endian PLY with a `face` element (`.ply`).
    Ply,
}

impl MeshFormat {
    /// The file name extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
        }
    }
}

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The output folder could not be made or is not writable.
    #[error("cannot export to {}: {source}", path.display())]
    Dir {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The output path exists and is not a folder.
    #[error("cannot export to {}: it exists and is not a folder", path.display())]
    NotADir { path: PathBuf },
    /// One file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The surface of a frame could not be reconstructed.
    #[error("cannot mesh the surface of frame {frame}: {reason}")]
    Surface { frame: u64, reason: String },
}

/// One frame's particles, as the exporter needs them (owned, so it can cross a thread).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Output frame number (0 for the first frame of a run).
    pub frame: u64,
    /// Solver step of the frame.
    pub step: u64,
    /// Simulated time, seconds.
    pub time: f64,
    /// Positions, m.
    pub positions: Vec<[f32; 3]>,
    /// Stable particle ids.
    pub ids: Vec<u32>,
    /// Class of each particle.
    pub classes: Vec<ParticleClass>,
    /// Velocities, m/s (NaN where the source has none).
    pub velocities: Vec<[f32; 3]>,
    /// Densities, kg/m³ (NaN where the source has none).
    pub densities: Vec<f32>,
    /// Pressures, Pa (NaN where the source has none).
    pub pressures: Vec<f32>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Copies `f` into this buffer (reusing its allocations) as output frame `frame`.
    pub fn fill(&mut self, frame: u64, f: &Frame) {
        let n = f.positions.len();
        self.frame = frame;
        self.step = f.step;
        self.time = f.time;
        copy_into(&mut self.positions, &f.positions);
        copy_into(&mut self.ids, &f.ids);
        copy_into(&mut self.classes, &f.classes);
        copy_into(&mut self.densities, &f.densities);
        copy_into(&mut self.pressures, &f.pressures);
        if f.velocities.len() == n {
            copy_into(&mut self.velocities, &f.velocities);
        } else {
            self.velocities.clear();
            self.velocities.resize(n, [f32::NAN; 3]);
        }
    }

    /// Every array has one entry per particle.
    fn check(&self) -> anyhow::Result<()> {
        let n = self.len();
        if [
            self.ids.len(),
            self.classes.len(),
            self.velocities.len(),
            self.densities.len(),
            self.pressures.len(),
        ]
        .iter()
        .any(|&m| m != n)
        {
            bail!(
                "frame {} has fields of unequal lengths (internal error)",
                self.frame
            );
        }
        Ok(())
    }
}

fn copy_into<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
    dst.clear();
    dst.extend_from_slice(src);
}

/// What to export, and where.
#[derive(Clone, Debug)]
pub struct ExportOptions {
    /// Output folder (made if missing).
    pub dir: PathBuf,
    /// Particle formats, one file each per frame (may be empty when only surfaces are asked).
    pub formats: Vec<ExportFormat>,
    /// Reconstruct and write a surface mesh per frame (`None`: no surfaces).
    pub surface: Option<SurfaceParams>,
    /// Formats of the surface meshes, one file each per frame (default: OBJ).
    pub surface_formats: Vec<MeshFormat>,
    /// Frames the exporter may fall behind before the simulation waits (default 2).
    pub queue_frames: usize,
}

impl ExportOptions {
    /// Particle files in `formats` to `dir`, no surfaces, a queue of 2 frames.
    pub fn new(dir: impl Into<PathBuf>, formats: Vec<ExportFormat>) -> Self {
        Self {
            dir: dir.into(),
            formats,
            surface: None,
            surface_formats: vec![MeshFormat::Obj],
            queue_frames: 2,
        }
    }
}

/// Makes `dir` if needed and checks that files can be created in it.
pub fn prepare_dir(dir: &Path) -> Result<(), ExportError> {
    if dir.exists() && !dir.is_dir() {
        return Err(ExportError::NotADir {
            path: dir.to_owned(),
        });
    }
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Dir {
        path: dir.to_owned(),
        source,
    })?;
    let probe = dir.join(".macsph-export-probe.part");
    File::create(&probe).map_err(|source| ExportError::Dir {
        path: dir.to_owned(),
        source,
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The path of frame `frame` of `scene`: `dir/<scene>_<frame:05>.<ext>`, or with `_surface`
/// before the number for surface meshes.
pub fn frame_path(dir: &Path, scene: &str, kind: Option<&str>, frame: u64, ext: &str) -> PathBuf {
    match kind {
        Some(k) => dir.join(format!("{scene}_{k}_{frame:05}.{ext}")),
        None => dir.join(format!("{scene}_{frame:05}.{ext}")),
    }
}

/// Writes `path` whole: into `.<name>.part` beside it, then renamed over `path`. A failure
/// removes the temporary file and leaves any earlier `path` as it was.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), ExportError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.part"));
    let result = File::create(&tmp).and_then(|f| {
        let mut w = BufWriter::with_capacity(1 << 20, f);
        write(&mut w)?;
        w.flush()?;
        drop(w);
        std::fs::rename(&tmp, path)
    });
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        ExportError::Write {
            path: path.to_owned(),
            source,
        }
    })
}

/// Cost counters of an export, shared with its thread.
#[derive(Debug, Default)]
struct Counters {
    frames: AtomicU64,
    files: AtomicU64,
    write_ns: AtomicU64,
    mesh_ns: AtomicU64,
}

/// What an export did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExportStats {
    /// Frames fully written.
    pub frames: u64,
    /// Files written (particle files and meshes).
    pub files: u64,
    /// Time spent writing particle files, seconds (on the export thread).
    pub write_seconds: f64,
    /// Time spent reconstructing and writing surfaces, seconds (on the export thread).
    pub mesh_seconds: f64,
}

impl Counters {
    fn snapshot(&self) -> ExportStats {
        ExportStats {
            frames: self.frames.load(Ordering::Relaxed),
            files: self.files.load(Ordering::Relaxed),
            write_seconds: self.write_ns.load(Ordering::Relaxed) as f64 * 1e-9,
            mesh_seconds: self.mesh_ns.load(Ordering::Relaxed) as f64 * 1e-9,
        }
    }
}

/// Writes a run's frames to files on a thread of its own (see the module documentation).
pub struct ExportObserver {
    opts: ExportOptions,
    /// Where surfaces are logged as `Mesh3D` (`fluid/surface`), when the run is recorded.
    rec: Option<rerun::RecordingStream>,
    tx: Option<Sender<Particles>>,
    recycle: Option<Receiver<Particles>>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
    counters: Arc<Counters>,
    report: bool,
}

impl ExportObserver {
    /// Checks the folder (made if missing) and the options; nothing is written yet.
    pub fn create(opts: ExportOptions) -> anyhow::Result<Self> {
        if opts.formats.is_empty() && opts.surface.is_none() {
            bail!("nothing to export: give at least one --export-format or --surface");
        }
        if let Some(s) = &opts.surface {
            s.check()?;
        }
        prepare_dir(&opts.dir)?;
        Ok(Self {
            opts,
            rec: None,
            tx: None,
            recycle: None,
            thread: None,
            counters: Arc::default(),
            report: false,
        })
    }

    /// Also log each surface mesh into `rec` (as `fluid/surface`, on the run's timelines).
    pub fn with_recording(mut self, rec: Option<rerun::RecordingStream>) -> Self {
        self.rec = rec;
        self
    }

    /// Print what was written and what it cost when the run ends (on stderr).
    pub fn with_report(mut self, report: bool) -> Self {
        self.report = report;
        self
    }

    /// Counts so far (final after [`Observer::finish`]).
    pub fn stats(&self) -> ExportStats {
        self.counters.snapshot()
    }

    fn check_thread(&mut self) -> anyhow::Result<()> {
        if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            self.tx = None;
            return self.join();
        }
        Ok(())
    }

    fn join(&mut self) -> anyhow::Result<()> {
        match self.thread.take().map(JoinHandle::join) {
            None => Ok(()),
            Some(Ok(r)) => r.context("export stopped"),
            Some(Err(_)) => Err(anyhow!("the export thread panicked")),
        }
    }
}

impl Observer for ExportObserver {
    fn begin(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        if self.thread.is_some() {
            bail!("the export observer was already started");
        }
        let queue = self.opts.queue_frames.max(1);
        let (tx, rx) = bounded::<Particles>(queue);
        let (recycle_tx, recycle_rx) = bounded::<Particles>(queue + 2);
        let mut writer = FrameWriter::new(
            &self.opts,
            &info.scene_name,
            info.particle_radius,
            info.rest_density,
            self.rec.take(),
        );
        writer.write_solids(&info.solids, &self.counters)?;
        let counters = self.counters.clone();
        let report = self.report;
        let handle = std::thread::Builder::new()
            .name("macsph-export".into())
            .spawn(move || -> anyhow::Result<()> {
                for p in rx {
                    let before = counters.snapshot();
                    writer.write(&p, &counters)?;
                    if report {
                        progress(p.frame, &before, &counters.snapshot());
                    }
                    let _ = recycle_tx.try_send(p);
                }
                Ok(())
            })
            .context("cannot start the export thread")?;
        self.thread = Some(handle);
        self.tx = Some(tx);
        self.recycle = Some(recycle_rx);
        Ok(())
    }

    fn wants_frames(&self) -> bool {
        true
    }

    fn wants_velocities(&self) -> bool {
        true
    }

    fn frame(&mut self, frame: &Frame) -> anyhow::Result<()> {
        self.check_thread()?;
        let Some(tx) = self.tx.as_ref() else {
            bail!("export frame before the run began (or after it finished)");
        };
        let mut p = self
            .recycle
            .as_ref()
            .and_then(|r| r.try_recv().ok())
            .unwrap_or_default();
        // The run's own frame number: a resumed run's files carry on the numbering.
        p.fill(frame.index, frame);
        if tx.send(p).is_err() {
            self.tx = None;
            self.join()?;
            bail!("the export thread has stopped");
        }
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.tx = None;
        self.recycle = None;
        let result = self.join();
        if self.report {
            let s = self.stats();
            let per = |secs: f64| 1e3 * secs / s.frames.max(1) as f64;
            eprintln!(
                "export: {} frames, {} files in {} ({:.1} ms a frame writing particles{})",
                s.frames,
                s.files,
                self.opts.dir.display(),
                per(s.write_seconds),
                if self.opts.surface.is_some() {
                    format!(", {:.1} ms meshing", per(s.mesh_seconds))
                } else {
                    String::new()
                }
            );
        }
        result
    }
}

/// One line on stderr per exported frame: its number, what it cost on the export thread.
fn progress(frame: u64, before: &ExportStats, after: &ExportStats) {
    let mesh = after.mesh_seconds - before.mesh_seconds;
    let files = after.files - before.files;
    eprintln!(
        "export: frame {frame}: {files} {}, {:.1} ms writing particles{}",
        if files == 1 { "file" } else { "files" },
        1e3 * (after.write_seconds - before.write_seconds),
        if mesh > 0.0 {
            format!(", {:.1} ms meshing", 1e3 * mesh)
        } else {
            String::new()
        }
    );
}

impl Drop for ExportObserver {
    fn drop(&mut self) {
        if self.thread.is_some() {
            if let Err(e) = self.finish() {
                eprintln!("export: {e:#}");
            }
        }
    }
}

/// Writes frames to files: shared by the export thread and [`recording::export_recording`].
pub struct FrameWriter {
    dir: PathBuf,
    scene: String,
    formats: Vec<ExportFormat>,
    surface: Option<(SurfaceParams, surface::Mesher)>,
    surface_formats: Vec<MeshFormat>,
    rec: Option<rerun::RecordingStream>,
}

impl FrameWriter {
    /// A writer of `opts`' files for `scene`; surfaces use `particle_radius` (m) and
    /// `rest_density` (kg/m³) for the parameters left at their defaults.
    pub fn new(
        opts: &ExportOptions,
        scene: &str,
        particle_radius: f32,
        rest_density: f32,
        rec: Option<rerun::RecordingStream>,
    ) -> Self {
        let scene = if scene.is_empty() { "frame" } else { scene };
        Self {
            dir: opts.dir.clone(),
            scene: scene.to_owned(),
            formats: opts.formats.clone(),
            surface: opts.surface.as_ref().map(|s| {
                let s = s.resolved(particle_radius, rest_density);
                (s, surface::Mesher::default())
            }),
            surface_formats: opts.surface_formats.clone(),
            rec,
        }
    }

    /// Writes each solid's surface once, `<scene>_solid_<name>.<ext>` in every mesh format of
    /// the surfaces (OBJ unless `--surface-format` says otherwise), in world coordinates.
    fn write_solids(&self, solids: &[SolidSurface], counters: &Counters) -> anyhow::Result<()> {
        for solid in solids {
            let mesh = SurfaceMesh {
                vertices: solid.mesh.vertices.iter().map(|v| v.to_array()).collect(),
                triangles: solid.mesh.triangles.clone(),
                normals: Vec::new(),
            };
            for &f in &self.surface_formats {
                let kind = format!("solid_{}", solid.name);
                let path = self
                    .dir
                    .join(format!("{}_{kind}.{}", self.scene, f.extension()));
                match f {
                    MeshFormat::Obj => write_atomic(&path, |w| write_obj(w, &mesh))?,
                    MeshFormat::Ply => write_atomic(&path, |w| write_mesh_ply(w, &mesh))?,
                }
                counters.files.fetch_add(1, Ordering::Relaxed);
            }
        }
        Ok(())
    }

    /// Writes every file of one frame.
    fn write(&mut self, p: &Particles, counters: &Counters) -> anyhow::Result<()> {
        p.check()?;
        let t0 = Instant::now();
        for &f in &self.formats {
            let path = frame_path(&self.dir, &self.scene, None, p.frame, f.extension());
            match f {
                ExportFormat::Ply => write_atomic(&path, |w| write_ply(w, p))?,
                ExportFormat::Vtk => write_atomic(&path, |w| write_vtk(w, p, &self.scene))?,
            }
            counters.files.fetch_add(1, Ordering::Relaxed);
        }
        let t1 = Instant::now();
        counters
            .write_ns
            .fetch_add((t1 - t0).as_nanos() as u64, Ordering::Relaxed);
        if let Some((params, mesher)) = &mut self.surface {
            let mesh = mesher.reconstruct(&p.positions, params).map_err(|reason| {
                ExportError::Surface {
                    frame: p.frame,
                    reason,
                }
            })?;
            for &f in &self.surface_formats {
                let path = frame_path(
                    &self.dir,
                    &self.scene,
                    Some("surface"),
                    p.frame,
                    f.extension(),
                );
                match f {
                    MeshFormat::Obj => write_atomic(&path, |w| write_obj(w, mesh))?,
                    MeshFormat::Ply => write_atomic(&path, |w| write_mesh_ply(w, mesh))?,
                }
                counters.files.fetch_add(1, Ordering::Relaxed);
            }
            if let Some(rec) = &self.rec {
                use crate::stream::layout::{TIMELINE_SIM_TIME, TIMELINE_STEP};
                rec.set_time_sequence(TIMELINE_STEP, p.step as i64);
                rec.set_duration_secs(TIMELINE_SIM_TIME, p.time);
                rec.log(surface::ENTITY, &mesh.to_rerun())
                    .context("cannot log the surface mesh")?;
            }
            counters
                .mesh_ns
                .fetch_add(t1.elapsed().as_nanos() as u64, Ordering::Relaxed);
        }
        counters.frames.fetch_add(1, Ordering::Relaxed);
        Ok(())
    }
}

/// Command-line options of an export (the folder is given by the command: `run --export DIR`
/// or `export RECORDING DIR`).
#[derive(clap::Args, Clone, Debug)]
pub struct ExportArgs {
    /// Format of the particle files, one file per frame each; repeatable (default: ply).
    #[arg(long, value_enum, value_name = "ply|vtk", help_heading = "Export")]
    pub export_format: Vec<ExportFormat>,
    /// Also reconstruct the free surface of each frame: `<scene>_surface_<frame>.obj`, and
    /// `fluid/surface` in the recording.
    #[arg(long, help_heading = "Export")]
    pub surface: bool,
    /// Particle radius for the surface, m (default: half the particle spacing).
    #[arg(long, value_name = "M", help_heading = "Export")]
    pub surface_radius: Option<f32>,
    /// Smoothing length of the surface's density kernel, m; its support is twice that
    /// (default: twice the radius).
    #[arg(long, value_name = "M", help_heading = "Export")]
    pub surface_smoothing: Option<f32>,
    /// Marching-cubes cell edge, m (default: half the radius).
    #[arg(long, value_name = "M", help_heading = "Export")]
    pub surface_cube: Option<f32>,
    /// Format of the surface meshes, `<scene>_surface_<frame:05>.obj` or `.ply`; repeatable
    /// (default: obj).
    #[arg(long, value_enum, value_name = "obj|ply", help_heading = "Export")]
    pub surface_format: Vec<MeshFormat>,
    /// Where the surface passes, as a fraction of the rest density.
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = 0.6,
        help_heading = "Export"
    )]
    pub surface_iso: f32,
}

impl ExportArgs {
    /// Whether any export option was given (they need a folder).
    pub fn any(&self) -> bool {
        !self.export_format.is_empty() || self.surface || self.surface_options_given()
    }

    /// Whether a surface option other than `--surface` itself was given.
    fn surface_options_given(&self) -> bool {
        self.surface_radius.is_some()
            || self.surface_smoothing.is_some()
            || self.surface_cube.is_some()
            || !self.surface_format.is_empty()
            || self.surface_iso != SurfaceParams::default().iso
    }

    /// The options for an export to `dir`: the formats given (PLY if none), each once.
    pub fn options(&self, dir: &Path) -> anyhow::Result<ExportOptions> {
        let formats = each_once(&self.export_format, ExportFormat::Ply);
        if self.surface_options_given() && !self.surface {
            bail!(
                "--surface-radius, --surface-smoothing, --surface-cube, --surface-iso and \
                 --surface-format need --surface"
            );
        }
        let surface_formats = each_once(&self.surface_format, MeshFormat::Obj);
        let surface = self.surface.then_some(SurfaceParams {
            radius: self.surface_radius,
            smoothing_length: self.surface_smoothing,
            cube_size: self.surface_cube,
            iso: self.surface_iso,
            rest_density: None,
        });
        if let Some(s) = &surface {
            s.check()?;
        }
        Ok(ExportOptions {
            surface,
            surface_formats,
            ..ExportOptions::new(dir, formats)
        })
    }
}

/// The values given, each once in the order first given; `default` alone if none was.
fn each_once<T: Copy + PartialEq>(given: &[T], default: T) -> Vec<T> {
    let mut out = Vec::new();
    for &v in given {
        if !out.contains(&v) {
            out.push(v);
        }
    }
    if out.is_empty() {
        out.push(default);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        e: ExportArgs,
    }

    fn options(args: &[&str]) -> anyhow::Result<ExportOptions> {
        let mut all = vec!["x"];
        all.extend_from_slice(args);
        Cli::try_parse_from(all)?.e.options(Path::new("out"))
    }

    #[test]
    fn formats_default_to_ply_and_are_each_written_once() {
        assert_eq!(options(&[]).unwrap().formats, vec![ExportFormat::Ply]);
        let o = options(&[
            "--export-format",
            "vtk",
            "--export-format",
            "ply",
            "--export-format",
            "vtk",
        ]);
        assert_eq!(
            o.unwrap().formats,
            vec![ExportFormat::Vtk, ExportFormat::Ply]
        );
        assert!(!Cli::parse_from(["x"]).e.any());
    }

    #[test]
    fn surface_options_need_surface_and_sane_values() {
        let e = options(&["--surface-cube", "0.01"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("need --surface"), "{e}");
        let e = options(&["--surface", "--surface-radius=-1"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--surface-radius"), "{e}");
        let e = options(&["--surface", "--surface-iso", "0"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--surface-iso"), "{e}");
        let s = options(&["--surface", "--surface-cube", "0.004"])
            .unwrap()
            .surface
            .unwrap();
        let r = s.resolved(0.005, 1000.0);
        assert_eq!(
            (r.radius, r.smoothing_length, r.cube_size, r.iso),
            (Some(0.005), Some(0.01), Some(0.004), 0.6)
        );
    }

    #[test]
    fn a_failed_write_leaves_the_earlier_file_and_no_temporary() {
        let dir = std::env::temp_dir().join(format!("macsph-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.ply");
        write_atomic(&path, |w| w.write_all(b"first")).unwrap();
        let e = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(
            e.to_string().contains("a.ply") && e.to_string().contains("disk full"),
            "{e}"
        );
        assert_eq!(std::fs::read(&path).unwrap(), b"first");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "a temporary file was left"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
