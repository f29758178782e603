//! The run loop: steps a world until its end, hands frames and metric rows to observers,
//! and stops cleanly (observers finished, output valid) on completion, on a stop request
//! and on a blow-up.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::checkpoint::{CheckpointError, CheckpointPlan, RunPoint};
use crate::control::{self, Controller, Gate};
use crate::mac::{CellKind, MacGrid};
use crate::metrics;
use crate::observe::{
    CellValue, Frame, GaugePlace, GridSlice, InstrumentPlaces, LoadPlace, LogLevel, Observer,
    ProbePlace, Readings, RunInfo, StageFrame,
};
use crate::sph::check::BlowUp;
use crate::stage::Stage;
use crate::world::World;

/// How long to run, and how a run is stopped from outside.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// End at this simulated time, seconds (default: the scene's `time.end`).
    pub until: Option<f64>,
    /// End after this many steps (whichever of `until` and `steps` comes first).
    pub steps: Option<u64>,
    /// Set from outside (Ctrl-C) to stop after the current step.
    pub stop: Option<Arc<AtomicBool>>,
    /// Carry on a run from its place in its output (a resumed checkpoint's); by default the
    /// output starts with frame 0 now.
    pub start: Option<RunPoint>,
    /// Write checkpoints as the run goes.
    pub checkpoints: Option<CheckpointPlan>,
    /// Output a frame before the first step even when `start` has none due (a branch's
    /// output starts where it leaves the original).
    pub frame_at_start: bool,
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// Reached the end time or step count.
    Completed,
    /// A stop was requested.
    Stopped,
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    pub steps: u64,
    pub sim_time: f64,
    pub wall_seconds: f64,
    pub frames: u64,
    pub ending: Ending,
}

/// A run that could not finish.
#[derive(Debug)]
pub enum RunError {
    BlowUp(BlowUp),
    Observer(anyhow::Error),
    /// A checkpoint could not be written; the run stopped with its outputs finished.
    Checkpoint(CheckpointError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::BlowUp(b) => write!(f, "{b}"),
            RunError::Observer(e) => write!(f, "output failed: {e:#}"),
            RunError::Checkpoint(e) => write!(f, "checkpoint failed: {e}"),
        }
    }
}
impl std::error::Error for RunError {}

/// Static facts for observers.
pub fn run_info(world: &World) -> RunInfo {
    RunInfo {
        scene_name: world.scene.name.clone(),
        scene_text: world.scene.text.clone(),
        mode: world.mode.name().to_string(),
        container: world.walls.container,
        solids: (world.walls.solids.iter())
            .map(|s| crate::observe::SolidSurface {
                name: s.name.clone(),
                mesh: s.shape.surface(),
            })
            .collect(),
        particle_radius: 0.5 * world.params.spacing,
        sets: world.sets.clone(),
        stages: world
            .plan()
            .stages
            .iter()
            .map(|s| format!("{}: {}", s.stage.name(), s.origin))
            .collect(),
        effects: world.effect_lines(),
        metric_names: metrics::column_names(world),
        output_fps: world.scene.spec.output.fps,
        rest_density: world.tait.rho0,
        pressure_scale: pressure_scale(world),
        instruments: instrument_places(world),
    }
}

/// `ρ0·|g|·H` with `H` the container's height, or `P0/10` without gravity, Pa.
fn pressure_scale(world: &World) -> f32 {
    let c = world.walls.container;
    let g = world.gravity().map_or(0.0, |g| g.g.length());
    if g > 0.0 {
        world.tait.rho0 * g * (c.max.y - c.min.y)
    } else {
        0.1 * world.tait.p0
    }
}

fn instrument_places(world: &World) -> InstrumentPlaces {
    let c = world.walls.container;
    let scale = pressure_scale(world);
    InstrumentPlaces {
        probes: (world.probes().iter())
            .map(|p| ProbePlace {
                name: p.name.clone(),
                at: p.at.to_array(),
            })
            .collect(),
        gauges: (world.gauges.iter())
            .map(|g| GaugePlace {
                name: g.name.clone(),
                foot: [g.x, c.min.y, g.z],
                head: [g.x, c.max.y, g.z],
            })
            .collect(),
        loads: (world.loads().iter())
            .map(|l| {
                let e = l.extent;
                LoadPlace {
                    name: l.name.clone(),
                    centre: l.centre.to_array(),
                    reference: scale * e.x * e.z,
                }
            })
            .collect(),
    }
}

/// What the instruments read now, in the order of [`instrument_places`]: no probe or load
/// before the first step (the step's `instruments` stage reads them), the gauges always.
fn readings(world: &World) -> Readings {
    let stepped = world.step > 0;
    Readings {
        probes: (world.probes().iter())
            .filter(|_| stepped)
            .map(|p| p.value() as f32)
            .collect(),
        gauges: world.gauge_heights(),
        loads: (world.loads().iter())
            .filter(|_| stepped)
            .map(|l| l.force.as_vec3().to_array())
            .collect(),
    }
}

/// A snapshot of the world for observers.
pub fn frame(world: &World, with_velocities: bool) -> Frame {
    let p = &world.particles;
    Frame {
        index: 0,
        step: world.step,
        time: world.time,
        positions: p.x.iter().map(|x| x.to_array()).collect(),
        velocities: if with_velocities {
            p.v.iter().map(|v| v.to_array()).collect()
        } else {
            Vec::new()
        },
        ids: p.id.clone(),
        densities: p.rho.clone(),
        pressures: p.p.clone(),
        classes: p.class.clone(),
        set_bits: p.sets.clone(),
        layers: world.layers(),
        forces: control::arrows(world),
        grid: None,
        readings: readings(world),
    }
}

/// The mid-plane of `grid` (the cell layer `k = ⌈nz/2⌉`) with pressures in Pa (`rho0` times
/// the grid's kinematic pressure), and the grid's cell with the largest `|div u|`.
pub fn grid_slice(grid: &MacGrid, rho0: f32) -> GridSlice {
    let dims = grid.dims();
    let k = dims[2].div_ceil(2);
    let cells = dims[0] * dims[1];
    let mut s = GridSlice {
        dims,
        k,
        cell_size: grid.cell_size() as f32,
        centres: Vec::with_capacity(cells),
        pressure: Vec::with_capacity(cells),
        velocity: Vec::with_capacity(cells),
        divergence: Vec::with_capacity(cells),
        max_divergence: None,
    };
    let centre = |c: [usize; 3]| grid.cell_center(c[0], c[1], c[2]).as_vec3().to_array();
    let [u, v, w] = [grid.velocity(0), grid.velocity(1), grid.velocity(2)];
    let rho0 = rho0 as f64;
    for j in 1..=dims[1] {
        for i in 1..=dims[0] {
            if grid.cell_kind(i, j, k) == CellKind::Solid {
                continue;
            }
            let c = grid.index(i, j, k);
            let (l, b, r) = (
                grid.index(i - 1, j, k),
                grid.index(i, j - 1, k),
                grid.index(i, j, k - 1),
            );
            s.centres.push(centre([i, j, k]));
            s.pressure.push((rho0 * grid.pressure()[c]) as f32);
            s.velocity.push(
                [
                    0.5 * (u[c] + u[l]),
                    0.5 * (v[c] + v[b]),
                    0.5 * (w[c] + w[r]),
                ]
                .map(|x| x as f32),
            );
            s.divergence.push(grid.divergence(i, j, k) as f32);
        }
    }
    s.max_divergence = grid.max_divergence_cell().map(|(cell, d)| CellValue {
        cell,
        centre: centre(cell),
        value: d as f32,
    });
    s
}

/// Run `world` to its end, reporting to `observers`, with no live control source (the scene's
/// script still acts). Observers are always finished, also when the run fails, so files they
/// write stay valid.
pub fn run(
    world: &mut World,
    observers: &mut [&mut dyn Observer],
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    run_controlled(world, Controller::default(), observers, opts)
}

/// [`run`], with the animator's controller: its commands are applied between steps, and a
/// paused run waits for them. The controller ends with the run, which tells its sources so.
pub fn run_controlled(
    world: &mut World,
    mut control: Controller,
    observers: &mut [&mut dyn Observer],
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    // Before the observers learn the step's stages (the metrics' columns name them).
    if control.is_live() {
        world.declare_live_forces();
    }
    let result = run_inner(world, &mut control, observers, opts);
    // Live sources are told the run has ended.
    control.close();
    let mut finish_error = None;
    for o in observers.iter_mut() {
        if let Err(RunError::BlowUp(b)) = &result {
            o.blow_up(b);
        }
        if let Err(e) = o.finish() {
            finish_error.get_or_insert(e);
        }
    }
    match (result, finish_error) {
        (Err(e), _) => Err(e),
        (Ok(_), Some(e)) => Err(RunError::Observer(e)),
        (Ok(s), None) => Ok(s),
    }
}

fn run_inner(
    world: &mut World,
    control: &mut Controller,
    observers: &mut [&mut dyn Observer],
    opts: &RunOptions,
) -> Result<RunSummary, RunError> {
    let info = run_info(world);
    for o in observers.iter_mut() {
        o.begin(&info).map_err(RunError::Observer)?;
    }
    let until = opts.until.unwrap_or(world.scene.spec.time.end);
    let max_steps = opts.steps.unwrap_or(u64::MAX);
    let wants_frames = observers.iter().any(|o| o.wants_frames());
    let wants_velocities = observers.iter().any(|o| o.wants_velocities());
    let wants_grid = observers.iter().any(|o| o.wants_grid_slice());
    let wants_metrics = observers.iter().any(|o| o.wants_metrics());
    let frame_dt = 1.0 / world.scene.spec.output.fps;
    let point = opts.start.unwrap_or(RunPoint {
        next_frame: world.time,
        ..RunPoint::default()
    });
    let mut next_frame = point.next_frame;
    let mut index = point.frames;
    let mut frames = 0u64;
    let mut next_checkpoint = (opts.checkpoints.as_ref()).map(|c| c.next_after(world.time));
    control.set_checkpoints(opts.checkpoints.clone());

    let start = Instant::now();
    let start_step = world.step;
    let mut ending = Ending::Completed;
    let mut first = opts.frame_at_start;
    loop {
        let due = world.time + 1e-12 >= next_frame;
        let frame_here = wants_frames && (due || first);
        first = false;
        if frame_here {
            let mut f = frame(world, wants_velocities);
            f.index = index;
            index += 1;
            if wants_grid {
                f.grid = world.mac_grid().map(|g| grid_slice(g, world.tait.rho0));
            }
            for o in observers.iter_mut() {
                if o.wants_frames() {
                    o.frame(&f).map_err(RunError::Observer)?;
                }
            }
            frames += 1;
            if due {
                next_frame += frame_dt;
                // Never emit two frames for one step, even when steps are longer than frames.
                while next_frame <= world.time {
                    next_frame += frame_dt;
                }
            }
        }
        let here = RunPoint {
            next_frame,
            frames: index,
            frame_here,
        };
        if let (Some(plan), Some(due)) = (&opts.checkpoints, next_checkpoint.as_mut()) {
            if world.time + 1e-12 >= *due {
                write_checkpoint(world, plan, here, observers)?;
                *due = plan.next_after(world.time);
            }
        }
        control.set_run_point(here);
        if world.time >= until - 1e-12 || world.step - start_step >= max_steps {
            break;
        }
        if opts
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            ending = Ending::Stopped;
            for o in observers.iter_mut() {
                o.log(
                    world.step,
                    world.time,
                    LogLevel::Warn,
                    "run stopped on request",
                );
            }
            break;
        }
        // Commands are drained here, and a paused run waits here, between two steps.
        let gate = control.gate(world, opts.stop.as_deref());
        forward_log(world, control, observers);
        if gate != Gate::Step {
            ending = Ending::Stopped;
            let why = if gate == Gate::Quit {
                "run ended by a `quit` command"
            } else {
                "run stopped on request while paused"
            };
            for o in observers.iter_mut() {
                o.log(world.step, world.time, LogLevel::Warn, why);
            }
            break;
        }
        let t0 = Instant::now();
        let stepped = if control.take_staged() {
            // The next frame shows where the stages ended.
            first = true;
            step_by_stage(world, observers)
        } else {
            world.step()
        };
        forward_log(world, control, observers);
        stepped.map_err(RunError::BlowUp)?;
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        if wants_metrics {
            let row = metrics::row(world, wall_ms);
            for o in observers.iter_mut() {
                if o.wants_metrics() {
                    o.metrics(&row).map_err(RunError::Observer)?;
                }
            }
        }
        for o in observers.iter_mut() {
            o.stepped(world.step, world.time, until);
        }
    }
    Ok(RunSummary {
        steps: world.step - start_step,
        sim_time: world.time,
        wall_seconds: start.elapsed().as_secs_f64(),
        frames,
        ending,
    })
}

/// One step stage by stage: every observer that wants them gets the particles after each
/// stage. An observer's failure ends the run after the step, as a frame's would.
fn step_by_stage(world: &mut World, observers: &mut [&mut dyn Observer]) -> Result<(), BlowUp> {
    let mut failed = None;
    let wanted = observers.iter().any(|o| o.wants_stages());
    let stepped = world.step_by_stage(&mut |index, stage, w| {
        if !wanted || failed.is_some() {
            return;
        }
        let p = w.particles();
        let mut f = frame(w, true);
        if matches!(stage, Stage::MacStep | Stage::MacStepBesideForces) {
            f.grid = w.mac_grid().map(|g| grid_slice(g, w.tait.rho0));
        }
        let s = StageFrame {
            index,
            name: stage.name(),
            changed: stage.changes(),
            frame: f,
            accelerations: p.a.iter().map(|a| a.to_array()).collect(),
        };
        for o in observers.iter_mut().filter(|o| o.wants_stages()) {
            if let Err(e) = o.stage(&s) {
                failed.get_or_insert(e);
            }
        }
    });
    if let Some(e) = failed {
        for o in observers.iter_mut() {
            o.log(
                world.step,
                world.time,
                LogLevel::Error,
                &format!("stage output failed: {e:#}"),
            );
        }
    }
    stepped
}

/// Write the checkpoint `plan` names for this step and mark it in every observer's log.
fn write_checkpoint(
    world: &World,
    plan: &CheckpointPlan,
    here: RunPoint,
    observers: &mut [&mut dyn Observer],
) -> Result<(), RunError> {
    let path = plan.path(world);
    let bytes = (world.write_checkpoint(&path, here)).map_err(RunError::Checkpoint)?;
    let text = format!(
        "checkpoint {} ({:.1} MB)",
        path.display(),
        bytes as f64 / 1e6
    );
    for o in observers.iter_mut() {
        o.log(world.step, world.time, LogLevel::Info, &text);
    }
    Ok(())
}

/// Hand the log lines of the commands and of the step (forces started and ended) to every
/// observer.
fn forward_log(world: &mut World, control: &mut Controller, observers: &mut [&mut dyn Observer]) {
    for l in control.take_log().into_iter().chain(world.take_events()) {
        for o in observers.iter_mut() {
            o.log(l.step, l.time, l.level, &l.text);
        }
    }
}
