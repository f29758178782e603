//! The recording's entity layout: paths, colours, the static scene, the blueprint, and the
//! conversion of snapshots into Rerun component batches.
//!
//! | entity | archetype | when |
//! | --- | --- | --- |
//! | `fluid` | `AnnotationContext` (class names and colours) | static |
//! | `fluid/sph`, `fluid/mixa`, `fluid/mixb`, `fluid/mac` | `Points3D` (positions per frame; radius and class id static), with `id`, `speed`, `sets`, `density` and `pressure` per point (not with `--point-details off`; no density or pressure for MAC markers) | every frame |
//! | `fluid/velocity` | `Arrows3D` coloured by speed | every frame, with `--arrows on` |
//! | `fluid/surface` | `Mesh3D`: the reconstructed free surface (logged by [`crate::export`]) | every frame, with `--export DIR --surface` |
//! | `grid/interface` | `Boxes3D`: three thin translucent slabs at the layer heights | frames with layers |
//! | `grid/bounds` | `Boxes3D`: the MAC mesh's extent | frames with layers |
//! | `grid/slice/pressure` | `Points3D`: the MAC cells of the mid-plane coloured by pressure, with `pressure` (Pa) and `divergence` (1/s) per cell | every frame, `mac` and `mixed`, with `--mac-slice on` |
//! | `grid/slice/velocity` | `Arrows3D`: the velocity at those cells' centres, coloured by speed | the same, with `--arrows on` |
//! | `grid/max_divergence` | `Points3D`: the grid's cell of largest absolute divergence, labelled with it | the same |
//! | `fluid/blow_up` | `Points3D`: the particle a blow-up report names, where the last frame has it, labelled with the report | once, at the blow-up |
//! | `scene/container` | `Boxes3D` | static |
//! | `scene/solids/<name>` | `Mesh3D`: each solid's surface, grey | static |
//! | `scene/file`, `scene/stages`, `scene/effects`, `scene/summary` | `TextDocument` | static |
//! | `metrics/<name>` | `Scalars`, one per metric column | every metrics row |
//! | `log` | `TextLog` | each observer log line |
//! | `sets/<name>` | `Points3D` of the set's particles | every frame, with `--show-sets` |
//! | `forces` | `Arrows3D` from each driven set's centre of mass | frames with active forces |
//! | `stream/dropped_frames`, `stream/speed_max` | `Scalars` | recorded frames |

use std::sync::Arc;

use rerun::blueprint::{
    Blueprint, ContainerLike, Horizontal, Spatial3DView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::external::arrow::array::{ArrayRef, FixedSizeListArray, Float32Array, UInt32Array};
use rerun::external::arrow::buffer::ScalarBuffer;
use rerun::external::arrow::datatypes::{DataType, Field};
use rerun::{ComponentDescriptor, EntityPath, EntityPathPart, Rgba32, SerializedComponentBatch};

use macsph_solver::geometry::Aabb;
use macsph_solver::observe::RunInfo;
use macsph_solver::particles::ParticleClass;

/// Application id of every macsph recording.
pub const APP_ID: &str = "macsph";

/// Parent of the class point clouds; carries the annotation context.
pub const FLUID: &str = "fluid";
/// Velocity arrows.
pub const VELOCITY: &str = "fluid/velocity";
/// The three layer boundaries of the mixed model.
pub const INTERFACE: &str = "grid/interface";
/// The columns whose SPH/MIXA limit has dropped below `l` (the band following the surface):
/// one thin box per column at its limit.
pub const BAND: &str = "grid/band";
/// The MAC mesh's extent.
pub const GRID_BOUNDS: &str = "grid/bounds";
/// The cells of the MAC grid's mid-plane, coloured by pressure.
pub const GRID_SLICE_PRESSURE: &str = "grid/slice/pressure";
/// Velocity arrows at the centres of the slice's cells.
pub const GRID_SLICE_VELOCITY: &str = "grid/slice/velocity";
/// The MAC cell with the largest `|div u|`.
pub const GRID_MAX_DIVERGENCE: &str = "grid/max_divergence";
/// The particle a blow-up report names.
pub const BLOW_UP: &str = "fluid/blow_up";
/// The container walls.
pub const CONTAINER: &str = "scene/container";
/// Static solid boxes.
pub const SOLIDS: &str = "scene/solids";
/// The scene file, verbatim.
pub const SCENE_FILE: &str = "scene/file";
/// The assembled step, one stage a line.
pub const STAGES: &str = "scene/stages";
/// The active effects, one a line.
pub const EFFECTS: &str = "scene/effects";
/// A short markdown summary of the run (mode, radius, sets, rates).
pub const SUMMARY: &str = "scene/summary";
/// Observer log lines.
pub const LOG: &str = "log";
/// Animator forces.
pub const FORCES: &str = "forces";
/// Parent of the instruments' entities.
pub const INSTRUMENTS: &str = "instruments";
/// Pressure probes, every frame: a point each, labelled with its name and reading.
pub const PROBES: &str = "instruments/probes";
/// Wave gauges, every frame: a point each at the surface it reads, labelled.
pub const GAUGES: &str = "instruments/gauges";
/// The gauges' wires, floor to lid (static).
pub const GAUGE_WIRES: &str = "instruments/gauge_wires";
/// The liquid's load on each solid that reads one, every frame: an arrow from the bounds'
/// centre, labelled with the force.
pub const LOADS: &str = "instruments/loads";
/// Parent of the per-metric scalar series.
pub const METRICS: &str = "metrics";
/// Parent of the particle-set layers.
pub const SETS: &str = "sets";
/// Cumulative number of frames the drop-oldest policy discarded.
pub const DROPPED_FRAMES: &str = "stream/dropped_frames";
/// The top of the speed colour map used for the frame.
pub const SPEED_MAX: &str = "stream/speed_max";

/// Timeline of the step counter (sequence).
pub const TIMELINE_STEP: &str = "step";
/// Timeline of the simulated time (duration, seconds).
pub const TIMELINE_SIM_TIME: &str = "sim_time";
/// Timeline of a stage-by-stage step (`step --stages`): `100 × step + the stage's place`.
pub const TIMELINE_STAGE: &str = "stage";
/// The particles after each stage of a stage-by-stage step, coloured by class, with the
/// fields the stage wrote.
pub const STAGE_PARTICLES: &str = "stages/particles";
/// The stage's name and what it wrote, at each entry of the `stage` timeline.
pub const STAGE_LOG: &str = "stages/log";
/// Before the grid's slice paths, the slice after a stage-by-stage step's grid stage
/// (`stages/grid/slice/pressure`, …).
pub const STAGE_PREFIX: &str = "stages/";

/// The `stage` timeline's value of stage `index` of the step that starts at `step`.
pub fn stage_sequence(step: u64, index: usize) -> i64 {
    100 * step as i64 + index as i64
}

/// Entity path of a class's point cloud: `fluid/sph`, `fluid/mixa`, `fluid/mixb`, `fluid/mac`.
pub fn class_path(class: ParticleClass) -> String {
    format!("{FLUID}/{}", class.name())
}

/// Class id used for a particle class in the annotation context.
pub fn class_id(class: ParticleClass) -> u16 {
    class as u16
}

/// Fixed display colour of a class (RGBA).
pub fn class_color(class: ParticleClass) -> [u8; 4] {
    match class {
        ParticleClass::Sph => [70, 150, 255, 255],
        ParticleClass::MixA => [60, 200, 120, 255],
        ParticleClass::MixB => [255, 170, 40, 255],
        ParticleClass::Mac => [200, 70, 175, 255],
    }
}

/// Human-readable class label for the legend.
pub fn class_label(class: ParticleClass) -> &'static str {
    match class {
        ParticleClass::Sph => "SPH",
        ParticleClass::MixA => "MIXA",
        ParticleClass::MixB => "MIXB",
        ParticleClass::Mac => "MAC",
    }
}

fn rgba(c: [u8; 4]) -> Rgba32 {
    Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// The annotation context logged (static) at `fluid`, naming and colouring the classes.
pub fn annotation_context() -> rerun::AnnotationContext {
    rerun::AnnotationContext::new(
        ParticleClass::ALL.map(|c| (class_id(c), class_label(c), rgba(class_color(c)))),
    )
}

/// Entity path of a metric column: `metrics/<name>`; a `/` in the name nests the series.
pub fn metric_path(name: &str) -> EntityPath {
    let mut parts = vec![EntityPathPart::from(METRICS)];
    parts.extend(
        name.split('/')
            .filter(|p| !p.is_empty())
            .map(EntityPathPart::new),
    );
    EntityPath::new(parts)
}

/// Entity path of a particle set's layer: `sets/<name>`.
pub fn set_path(name: &str) -> EntityPath {
    EntityPath::new(vec![EntityPathPart::from(SETS), EntityPathPart::new(name)])
}

/// Colour of particle set `k` (a fixed palette, cycled).
pub fn set_color(k: usize) -> [u8; 4] {
    const PALETTE: [[u8; 4]; 8] = [
        [230, 25, 75, 255],
        [60, 180, 75, 255],
        [255, 225, 25, 255],
        [0, 130, 200, 255],
        [245, 130, 48, 255],
        [145, 30, 180, 255],
        [70, 240, 240, 255],
        [240, 50, 230, 255],
    ];
    PALETTE[k % PALETTE.len()]
}

/// Colour of the markers that point at one cell or particle (the largest divergence, a
/// blow-up).
pub const ALERT_COLOR: [u8; 4] = [255, 40, 40, 255];

/// Colour of the boundary plane below a class's band.
pub fn interface_colors() -> [[u8; 4]; 3] {
    let with_alpha = |c: [u8; 4]| [c[0], c[1], c[2], 70];
    [
        with_alpha(class_color(ParticleClass::MixA)),
        with_alpha(class_color(ParticleClass::MixB)),
        with_alpha(class_color(ParticleClass::Mac)),
    ]
}

/// A compact perceptual colour map (viridis, linearly interpolated between 9 samples);
/// `t` is clamped to `[0, 1]`.
pub fn viridis(t: f32) -> [u8; 4] {
    const LUT: [[f32; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        1.0
    };
    let x = t * (LUT.len() - 1) as f32;
    let i = (x.floor() as usize).min(LUT.len() - 2);
    let f = x - i as f32;
    let a = LUT[i];
    let b = LUT[i + 1];
    let mix = |k: usize| (a[k] + (b[k] - a[k]) * f).round() as u8;
    [mix(0), mix(1), mix(2), 255]
}

/// Packs an RGBA colour the way Rerun's `Color` component stores it (`0xRRGGBBAA`).
pub fn pack_color(c: [u8; 4]) -> u32 {
    u32::from_be_bytes(c)
}

/// A `Vec3`-like component batch (positions, vectors, origins) built straight from a flat
/// `x y z x y z …` buffer: the buffer becomes the Arrow array without a copy.
pub fn vec3_batch(flat: Vec<f32>, descriptor: ComponentDescriptor) -> SerializedComponentBatch {
    debug_assert_eq!(flat.len() % 3, 0);
    let values = Float32Array::new(ScalarBuffer::from(flat), None);
    let list = FixedSizeListArray::new(
        Arc::new(Field::new("item", DataType::Float32, false)),
        3,
        Arc::new(values),
        None,
    );
    SerializedComponentBatch::new(Arc::new(list) as ArrayRef, descriptor)
}

/// A `Color` component batch from packed `0xRRGGBBAA` values, without a copy.
pub fn color_batch(colors: Vec<u32>, descriptor: ComponentDescriptor) -> SerializedComponentBatch {
    let array = UInt32Array::new(ScalarBuffer::from(colors), None);
    SerializedComponentBatch::new(Arc::new(array) as ArrayRef, descriptor)
}

/// A `Boxes3D` of axis-aligned boxes.
pub fn boxes(list: &[Aabb]) -> rerun::Boxes3D {
    rerun::Boxes3D::from_centers_and_half_sizes(
        list.iter().map(|b| b.center().to_array()),
        list.iter().map(|b| (0.5 * b.size()).to_array()),
    )
}

/// A solid's surface as a grey `Mesh3D`, with flat normals per vertex (each triangle's
/// vertices are its own, so edges stay sharp).
pub fn solid_mesh(mesh: &macsph_solver::solid::TriangleMesh) -> rerun::Mesh3D {
    let mut positions = Vec::with_capacity(3 * mesh.triangles.len());
    let mut normals = Vec::with_capacity(3 * mesh.triangles.len());
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        positions.extend([a, b, c].map(|v| v.to_array()));
        normals.extend([n.to_array(); 3]);
    }
    let n = mesh.triangles.len() as u32;
    rerun::Mesh3D::new(positions)
        .with_vertex_normals(normals)
        .with_triangle_indices((0..n).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]))
        .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(140, 140, 150, 255))
}

/// The markdown summary logged at `scene/summary`.
pub fn summary_markdown(info: &RunInfo) -> String {
    let mut s = String::new();
    s.push_str(&format!("# {}\n\n", info.scene_name));
    s.push_str(&format!("- mode: `{}`\n", info.mode));
    s.push_str(&format!(
        "- particle radius: {} m\n- output rate: {} frames per simulated second\n",
        info.particle_radius, info.output_fps
    ));
    let c = &info.container;
    s.push_str(&format!(
        "- container: [{:.3}, {:.3}, {:.3}] – [{:.3}, {:.3}, {:.3}] m\n",
        c.min.x, c.min.y, c.min.z, c.max.x, c.max.y, c.max.z
    ));
    if !info.solids.is_empty() {
        let names: Vec<&str> = info.solids.iter().map(|s| s.name.as_str()).collect();
        s.push_str(&format!("- solids: {}\n", names.join(", ")));
    }
    if !info.sets.is_empty() {
        s.push_str(&format!("- particle sets: {}\n", info.sets.join(", ")));
    }
    s.push_str("\n## Classes\n\n");
    for c in ParticleClass::ALL {
        let [r, g, b, _] = class_color(c);
        s.push_str(&format!(
            "- `{}` {} (#{r:02x}{g:02x}{b:02x})\n",
            class_path(c),
            class_label(c)
        ));
    }
    s
}

/// Which time-series view a metric column goes to.
fn metric_group(name: &str) -> &'static str {
    let n = name.to_ascii_lowercase();
    let has = |s: &str| n.contains(s);
    // The prefixed columns first: an instrument or a set may be named after another group
    // (`set_mac_y`, `probe_rho`).
    if n.starts_with("set_") {
        "particle sets"
    } else if n.starts_with("probe_") {
        "probes"
    } else if n.starts_with("force_") || n.starts_with("torque_") {
        "loads"
    } else if n.starts_with("gauge_") {
        "gauges and heights"
    } else if n == "dt" || n.starts_with("dt") || has("/dt") || has("cfl") {
        "time step"
    } else if has("poisson") || has("residual") || has("iter") || has("pcg") {
        "Poisson solve"
    } else if has("energy") || has("kinetic") || has("potential") {
        "energy"
    } else if has("density") || has("rho") || has("compress") {
        "density error"
    } else if has("count")
        || n.starts_with("n_")
        || n.starts_with("num")
        || ParticleClass::ALL
            .iter()
            .any(|c| n == c.name() || n.ends_with(&format!("_{}", c.name())))
    {
        "particle classes"
    } else if n.starts_with("time")
        || n.starts_with("t_")
        || n.starts_with("stage")
        || n.ends_with("_ms")
        || n.ends_with("_seconds")
    {
        "stage times"
    } else if has("gauge") || has("height") || has("front") || has("level") {
        "gauges and heights"
    } else {
        "other metrics"
    }
}

/// The main groups, shown stacked next to the 3D view, in this order.
const MAIN_GROUPS: [&str; 5] = [
    "time step",
    "particle classes",
    "density error",
    "energy",
    "Poisson solve",
];
/// The other groups, shown as tabs under the main ones.
const OTHER_GROUPS: [&str; 6] = [
    "particle sets",
    "stage times",
    "gauges and heights",
    "probes",
    "loads",
    "other metrics",
];

fn series_view(group: &str, names: &[&String]) -> TimeSeriesView {
    TimeSeriesView::new(group)
        .with_origin(METRICS)
        .with_contents(names.iter().map(|n| format!("+ {}", metric_path(n))))
}

/// The ready layout: the 3D view of fluid, grid and scene on the left (with a second 3D view of
/// the particle sets as a tab when they are shown); time-series views of the main metrics on the
/// right; the log, the scene file and the pipeline as tabs below them.
pub fn blueprint(info: &RunInfo, with_sets: bool) -> Blueprint {
    let view3d = Spatial3DView::new("fluid").with_origin("/").with_contents([
        format!("+ {FLUID}/**"),
        "+ grid/**".to_owned(),
        format!("+ {CONTAINER}"),
        format!("+ {SOLIDS}/**"),
        format!("+ {FORCES}/**"),
        format!("+ {INSTRUMENTS}/**"),
    ]);
    // The set layers would hide the class colours: they get a 3D view of their own.
    let sets3d = Spatial3DView::new("sets").with_origin("/").with_contents([
        format!("+ {SETS}/**"),
        format!("+ {CONTAINER}"),
        format!("+ {SOLIDS}/**"),
        format!("+ {FORCES}/**"),
    ]);
    let left: ContainerLike = if with_sets {
        Tabs::new([view3d.into(), sets3d.into()]).into()
    } else {
        view3d.into()
    };

    let group_names = |group: &str| -> Vec<&String> {
        info.metric_names
            .iter()
            .filter(|n| metric_group(n) == group)
            .collect()
    };

    let mut right: Vec<ContainerLike> = Vec::new();
    for group in MAIN_GROUPS {
        let names = group_names(group);
        if !names.is_empty() {
            right.push(series_view(group, &names).into());
        }
    }
    let mut tabs: Vec<ContainerLike> = Vec::new();
    for group in OTHER_GROUPS {
        let names = group_names(group);
        if !names.is_empty() {
            tabs.push(series_view(group, &names).into());
        }
    }
    tabs.push(TextLogView::new("log").with_origin(LOG).into());
    tabs.push(
        TextDocumentView::new("scene file")
            .with_origin(SCENE_FILE)
            .into(),
    );
    tabs.push(TextDocumentView::new("summary").with_origin(SUMMARY).into());
    tabs.push(TextDocumentView::new("stages").with_origin(STAGES).into());
    tabs.push(TextDocumentView::new("effects").with_origin(EFFECTS).into());
    right.push(Tabs::new(tabs).into());

    let shares: Vec<f32> = (0..right.len())
        .map(|i| if i + 1 == right.len() { 1.5 } else { 1.0 })
        .collect();
    let right = Vertical::new(right).with_row_shares(shares);
    Blueprint::new(Horizontal::new([left, right.into()]).with_column_shares([0.62, 0.38]))
        .with_time_panel(TimePanel::new().with_timeline(TIMELINE_SIM_TIME))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_groups() {
        assert_eq!(metric_group("dt"), "time step");
        assert_eq!(metric_group("count_mixa"), "particle classes");
        assert_eq!(metric_group("n_sph"), "particle classes");
        assert_eq!(metric_group("density_error_max"), "density error");
        assert_eq!(metric_group("kinetic_energy"), "energy");
        assert_eq!(metric_group("poisson_iterations"), "Poisson solve");
        assert_eq!(metric_group("time_forces_ms"), "stage times");
        assert_eq!(metric_group("gauge_left"), "gauges and heights");
        assert_eq!(metric_group("gauge_rho"), "gauges and heights");
        assert_eq!(metric_group("probe_floor"), "probes");
        assert_eq!(metric_group("probe_mac_dt"), "probes");
        assert_eq!(metric_group("force_rock_x"), "loads");
        assert_eq!(metric_group("torque_energy_z"), "loads");
        assert_eq!(metric_group("something"), "other metrics");
        // The run's own columns (src/metrics).
        for (name, group) in [
            ("dt", "time step"),
            ("wall_ms", "stage times"),
            ("n_sph", "particle classes"),
            ("n_mac", "particle classes"),
            ("max_density_error", "density error"),
            ("mean_density_error", "density error"),
            ("kinetic_energy", "energy"),
            ("potential_energy", "energy"),
            ("total_mass", "other metrics"),
            ("wall_corrections", "other metrics"),
            ("stage_forces_ms", "stage times"),
            ("gauge_left", "gauges and heights"),
            ("set_cube_a_y", "particle sets"),
            ("set_sph_speed", "particle sets"),
        ] {
            assert_eq!(metric_group(name), group, "{name}");
        }
    }

    #[test]
    fn colours() {
        assert_eq!(pack_color([1, 2, 3, 4]), 0x01020304);
        assert_eq!(viridis(0.0), [68, 1, 84, 255]);
        assert_eq!(viridis(1.0), [253, 231, 37, 255]);
        assert_eq!(viridis(f32::NAN), [253, 231, 37, 255]);
    }

    #[test]
    fn paths() {
        assert_eq!(metric_path("dt").to_string(), "/metrics/dt");
        assert_eq!(
            metric_path("time/forces").to_string(),
            "/metrics/time/forces"
        );
        assert_eq!(class_path(ParticleClass::MixB), "fluid/mixb");
    }
}
