//! The accuracy study (`macsph study`): sweeps of scenes × knob values, one run at a time, each
//! run's error against a published reference (or, for the mixed model, against the finest
//! pure-SPH run) beside what it cost in wall time; written out as a CSV, a Markdown table, PNG
//! charts of error against cost and a Rerun recording of the charts.
//!
//! What a run is measured by (the knobs, the references, the error measures, one measured run)
//! is the solver's [`macsph_solver::validation`]; this module sweeps and reports:
//!
//! - [`plan`]: which scenes and knob values the full and the quick study sweep;
//! - [`report`], [`plot`], [`font`], [`recording`]: the outputs.

pub mod font;
pub mod plan;
pub mod plot;
pub mod recording;
pub mod report;

use std::collections::HashMap;
use std::path::PathBuf;

use macsph_solver::scene::{Mode, Scene, SceneSpec};
use macsph_solver::validation::measure::{self, Kind, Measured};
use macsph_solver::validation::reference::References;
use macsph_solver::validation::{poisson_name, Setting};

/// One study: a scene, the settings every run starts from, and one sweep per knob.
#[derive(Clone, Debug)]
pub struct Study {
    /// Name (`macsph study NAME`), also the entity and file names.
    pub name: &'static str,
    /// One line on what is compared with what.
    pub about: &'static str,
    /// The scene file's text.
    pub scene_text: &'static str,
    /// Particle layers across a quasi-2D scene's thickness (kept when the spacing changes).
    pub layers_z: Option<u32>,
    /// Applied to the scene before every run.
    pub base: Vec<Setting>,
    /// One knob per sweep, each value applied on top of `base`.
    pub sweeps: Vec<Vec<Setting>>,
    /// What is measured, and how long it runs.
    pub kind: Kind,
    /// The error measure the charts' Pareto front and the summary rank by.
    pub primary: &'static str,
}

impl Study {
    /// The scene with `base` and then `extra` applied, validated.
    pub fn scene(&self, extra: &[Setting]) -> anyhow::Result<Scene> {
        let mut scene = Scene::parse(
            &PathBuf::from(format!("<study {}>", self.name)),
            self.scene_text.to_string(),
        )?;
        for s in self.base.iter().chain(extra) {
            s.apply(&mut scene.spec, self.layers_z);
        }
        scene
            .revalidate()
            .map_err(|e| anyhow::anyhow!("study {}, settings {extra:?}: {e}", self.name))?;
        Ok(scene)
    }
}

/// One run of a study: its knob values, errors and costs.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub study: String,
    /// The swept knob (`reference` for the reference run of a comparison).
    pub knob: String,
    pub value: String,
    /// The run's effective settings (mode, spacing, h, …), name and value.
    pub settings: Vec<(&'static str, String)>,
    /// What was measured, or why the run failed.
    pub outcome: Result<Measured, String>,
}

/// The effective settings of a scene, as CSV columns.
pub fn describe(spec: &SceneSpec) -> Vec<(&'static str, String)> {
    let grid = spec.mode != Mode::Sph;
    let opt = |on: bool, s: String| if on { s } else { String::new() };
    vec![
        ("mode", spec.mode.name().to_string()),
        ("spacing", format!("{}", spec.particles.spacing)),
        ("h", format!("{}", spec.particles.h())),
        ("kernel", spec.particles.kernel.name().to_string()),
        (
            "cell_size",
            opt(
                grid,
                spec.mac.cell_size.map_or("auto".into(), |c| format!("{c}")),
            ),
        ),
        (
            "mixed_depth",
            opt(
                spec.mode == Mode::Mixed,
                spec.mixed
                    .and_then(|m| m.depth)
                    .map_or(String::new(), |d| format!("{d}")),
            ),
        ),
        ("poisson", opt(grid, poisson_name(spec.mac.poisson).into())),
        ("tolerance", opt(grid, format!("{:e}", spec.mac.tolerance))),
        (
            "cfl",
            if spec.mode == Mode::Mac {
                format!("{}", spec.mac.cfl)
            } else {
                format!("{}", spec.time.cfl)
            },
        ),
        ("max_dt", format!("{:e}", spec.time.max_dt)),
        (
            "speed_of_sound",
            opt(spec.mode != Mode::Mac, format!("{}", spec.fluid.c0())),
        ),
    ]
}

/// Run every sweep of `study`, one run at a time; a configuration shared by several sweeps
/// (the base values) runs once. `progress` is told about each run as it ends.
pub fn run_study(
    study: &Study,
    refs: &References,
    progress: &mut dyn FnMut(&RunRecord),
) -> anyhow::Result<Vec<RunRecord>> {
    let mut done: HashMap<String, Result<Measured, String>> = HashMap::new();
    let mut records = Vec::new();
    let baseline = match &study.kind {
        Kind::Drop { reference, .. } => {
            let scene = study.scene(reference)?;
            let key = format!("{:?}", scene.spec);
            let settings = describe(&scene.spec);
            let (mut outcome, trace) = measure::drop_trace(scene, &study.kind).map_err(|e| {
                anyhow::anyhow!("study {}: the reference run failed: {e}", study.name)
            })?;
            outcome.errors.extend(trace.against(&trace));
            done.insert(key, Ok(outcome.clone()));
            let rec = RunRecord {
                study: study.name.into(),
                knob: "reference".into(),
                value: settings_label(reference),
                settings,
                outcome: Ok(outcome),
            };
            progress(&rec);
            records.push(rec);
            Some(trace)
        }
        _ => None,
    };
    for sweep in &study.sweeps {
        for setting in sweep {
            // A scene the settings make invalid is a failed run, reported like a blow-up.
            let (settings, outcome) = match study.scene(std::slice::from_ref(setting)) {
                Err(e) => (Vec::new(), Err(format!("{e:#}"))),
                Ok(scene) => {
                    let key = format!("{:?}", scene.spec);
                    let settings = describe(&scene.spec);
                    let outcome = match done.get(&key) {
                        Some(o) => o.clone(),
                        None => {
                            let o = measure::measure(scene, &study.kind, refs, baseline.as_ref());
                            done.insert(key, o.clone());
                            o
                        }
                    };
                    (settings, outcome)
                }
            };
            let rec = RunRecord {
                study: study.name.into(),
                knob: setting.knob().into(),
                value: setting.value(),
                settings,
                outcome,
            };
            progress(&rec);
            records.push(rec);
        }
    }
    Ok(records)
}

fn settings_label(settings: &[Setting]) -> String {
    settings
        .iter()
        .map(|s| format!("{}={}", s.knob(), s.value()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// What `macsph study` does.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// The studies to run (of [`plan::NAMES`]); empty runs them all.
    pub names: Vec<String>,
    /// Output folder.
    pub out: PathBuf,
    /// The quick smoke-check sweep instead of the full one.
    pub quick: bool,
    pub references: References,
}

/// Chart size, pixels.
const CHART_SIZE: (usize, usize) = (800, 520);

/// Run the chosen studies and write their outputs to `opts.out`: `study.csv`, `study.md`,
/// `<study>_<measure>.png` and `study.rrd` (`study_<name>[_<name>…].csv`, … when studies are
/// named, so that they do not overwrite the full set). The files are rewritten after each study, so a
/// failure later keeps what earlier studies found. `progress` hears of every run.
pub fn run_and_write(
    opts: &StudyOptions,
    progress: &mut dyn FnMut(&RunRecord),
) -> anyhow::Result<Vec<report::StudyResult>> {
    if let Some(bad) = opts
        .names
        .iter()
        .find(|n| !plan::NAMES.contains(&n.as_str()))
    {
        anyhow::bail!(
            "no study named {bad:?}; the studies are {}",
            plan::NAMES.join(", ")
        );
    }
    // A bad reference folder fails here, in a second, not as a failed run per sweep.
    opts.references.martin_moyce()?;
    opts.references.ghia_re100()?;
    let studies: Vec<Study> = plan::studies(opts.quick)
        .into_iter()
        .filter(|s| opts.names.is_empty() || opts.names.iter().any(|n| n == s.name))
        .collect();
    std::fs::create_dir_all(&opts.out).map_err(|e| {
        anyhow::anyhow!(
            "cannot create the output folder {}: {e}",
            opts.out.display()
        )
    })?;
    let mut results = Vec::new();
    for study in studies {
        let records = run_study(&study, &opts.references, progress)?;
        results.push(report::StudyResult { study, records });
        write_outputs(opts, &results)?;
    }
    Ok(results)
}

fn write_outputs(opts: &StudyOptions, results: &[report::StudyResult]) -> anyhow::Result<()> {
    let stem = if opts.names.is_empty() {
        "study".to_string()
    } else {
        format!("study_{}", opts.names.join("_"))
    };
    let write = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        let path = opts.out.join(name);
        std::fs::write(&path, bytes)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
    };
    write(&format!("{stem}.csv"), report::csv(results).as_bytes())?;
    let heading = format!(
        "## Accuracy study{}\n\nCost is the process's CPU time during a run (`cpu s`, all \
         threads); `wall s` is the wall time spent stepping. On a shared machine wall time \
         moves with the other load, CPU time much less: compare within a study, not across \
         days.",
        if opts.quick { " (quick)" } else { "" }
    );
    write(
        &format!("{stem}.md"),
        report::markdown(results, &heading).as_bytes(),
    )?;
    let mut figures = Vec::new();
    for r in results {
        let mut charts = Vec::new();
        for (measure, chart) in r.charts() {
            let png = plot::render(&chart, CHART_SIZE.0, CHART_SIZE.1).to_png()?;
            write(&format!("{}_{measure}.png", r.study.name), &png)?;
            charts.push((measure, png));
        }
        figures.push(recording::StudyFigures {
            name: r.study.name,
            charts,
            table: report::markdown(std::slice::from_ref(r), ""),
        });
    }
    recording::write(&opts.out.join(format!("{stem}.rrd")), &figures)
}
