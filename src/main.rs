//! The `macsph` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::{Parser, Subcommand};

use macsph::export::{self, ExportArgs, ExportObserver};
use macsph::panel;
use macsph::stream::{self, StreamArgs};
use macsph_solver::checkpoint::{Checkpoint, CheckpointError, CheckpointPlan, RunPoint};
use macsph_solver::control;
use macsph_solver::metrics::CsvObserver;
use macsph_solver::observe::Observer;
use macsph_solver::run::{self, Ending, RunOptions};
use macsph_solver::scene::{Mode, Scene};
use macsph_solver::validation::reference::References;
use macsph_solver::world::World;

/// Where `--panel` listens when given no address.
const DEFAULT_PANEL_ADDR: &str = "127.0.0.1:9880";

/// macsph: the MAC–SPH mixed fluid model, with a Rerun visual debugger.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
// Parsed once per process: the size of the largest variant costs nothing.
#[allow(clippy::large_enum_variant)]
enum Command {
    /// Run a scene.
    Run(RunArgs),
    /// Continue a run from a checkpoint, as if it had never stopped.
    Resume(ResumeArgs),
    /// Validate a scene and print what a run would do.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Solver mode (default: the scene's `mode`).
        #[arg(long, value_parser = mode_parser())]
        mode: Option<Mode>,
    },
    /// Print the step assembled from a scene: each stage in order, the effect that put it
    /// there and the extra per-particle memory it costs.
    Explain {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Solver mode (default: the scene's `mode`).
        #[arg(long, value_parser = mode_parser())]
        mode: Option<Mode>,
    },
    /// Measure what accuracy costs in time: sweep scenes × knob values against published
    /// references; write a CSV, a Markdown table, PNG charts and a Rerun recording.
    Study(StudyArgs),
    /// Convert a recording into particle files (and surfaces) as `run --export` writes them.
    Export {
        /// The recording (`.rrd`, from `run --save`).
        recording: PathBuf,
        /// Output folder (made if missing).
        dir: PathBuf,
        #[command(flatten)]
        export: ExportArgs,
    },
}

#[derive(clap::Args)]
struct StudyArgs {
    /// The studies to run: hydrostatic, dam_break, standing_wave, cavity, drop (default: all).
    study: Vec<String>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "recordings/study")]
    out: PathBuf,
    /// Tiny resolutions and short times: a smoke check of the whole pipeline (minutes).
    #[arg(long)]
    quick: bool,
    /// Folder of published reference data to use instead of the copies built into macsph
    /// (files named as in the repository's tests/reference).
    #[arg(long, value_name = "DIR")]
    reference: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RunArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Solver mode (default: the scene's `mode`).
    #[arg(long, value_parser = mode_parser())]
    mode: Option<Mode>,
    /// Branch: start from this checkpoint's particles, grid and band under the scene given,
    /// which may change the effects, forces, gauges, probes, output and time, not what the
    /// world is made of (docs/checkpoints.md).
    #[arg(long, value_name = "CHECKPOINT")]
    from: Option<PathBuf>,
    #[command(flatten)]
    go: GoArgs,
}

#[derive(clap::Args)]
struct ResumeArgs {
    /// The checkpoint file (`.ckpt`, from `run --checkpoint-every` or the `checkpoint`
    /// command).
    checkpoint: PathBuf,
    #[command(flatten)]
    go: GoArgs,
}

/// How long a run goes, what it writes and how it is directed.
#[derive(clap::Args)]
struct GoArgs {
    /// Simulated time to stop at, seconds (default: the scene's `time.end`).
    #[arg(long, value_name = "SECONDS")]
    until: Option<f64>,
    /// Stop after this many steps (default: no limit; the run ends at --until or the scene's
    /// `time.end`).
    #[arg(long, value_name = "N")]
    steps: Option<u64>,
    /// Write one CSV row of metrics per step (SI units: seconds, metres, joules; the columns are
    /// listed in docs/outputs.md).
    #[arg(long, value_name = "FILE.csv")]
    metrics: Option<PathBuf>,
    /// No progress bar and no summary.
    #[arg(long)]
    quiet: bool,
    /// Read animator commands from standard input, one reply line each on standard output
    /// (`help` lists them). Hides the progress bar.
    #[arg(long)]
    console: bool,
    /// Listen for animator commands on a TCP port: `PORT` (on 127.0.0.1) or `HOST:PORT`.
    #[arg(long, value_name = "ADDR")]
    control: Option<String>,
    /// Serve the animator's web page: `--panel` (127.0.0.1:9880), `--panel=PORT` (on
    /// 127.0.0.1) or `--panel=HOST:PORT` (another interface, with a warning). See docs/panel.md.
    #[arg(
        long,
        value_name = "ADDR",
        num_args = 0..=1,
        require_equals = true,
        default_missing_value = DEFAULT_PANEL_ADDR
    )]
    panel: Option<String>,
    /// Start paused, waiting for `resume` or `step` (needs --console, --control or --panel).
    #[arg(long)]
    paused: bool,
    #[command(flatten)]
    stream: StreamArgs,
    /// Write the particles of every output frame into this folder (made if missing):
    /// `<scene>_<frame:05>.ply` (or `.vtk`, see --export-format).
    #[arg(long, value_name = "DIR", help_heading = "Export")]
    export: Option<PathBuf>,
    #[command(flatten)]
    export_args: ExportArgs,
    /// Write a checkpoint every this many seconds of simulated time (into --checkpoint-dir).
    #[arg(long, value_name = "SECONDS", help_heading = "Checkpoints")]
    checkpoint_every: Option<f64>,
    /// The folder checkpoints go in, `<scene>_<step:08>.ckpt` (made if missing; default
    /// `checkpoints` when --checkpoint-every is given). With it alone, the `checkpoint`
    /// command writes one on demand.
    #[arg(long, value_name = "DIR", help_heading = "Checkpoints")]
    checkpoint_dir: Option<PathBuf>,
}

/// `--mode`: one of the solver's modes, listed in the help.
fn mode_parser() -> impl clap::builder::TypedValueParser<Value = Mode> {
    use clap::builder::TypedValueParser as _;
    clap::builder::PossibleValuesParser::new(Mode::ALL.map(Mode::name))
        .try_map(|s| s.parse::<Mode>())
}

fn load_scene(path: &Path, mode: Option<Mode>) -> anyhow::Result<Scene> {
    let mut scene = Scene::load(path)?;
    if let Some(m) = mode {
        scene.spec.mode = m;
        scene.revalidate()?;
    }
    Ok(scene)
}

fn load(path: &Path, mode: Option<Mode>) -> anyhow::Result<World> {
    Ok(World::new(load_scene(path, mode)?)?)
}

fn check(path: &Path, mode: Option<Mode>) -> anyhow::Result<()> {
    use std::fmt::Write;
    let world = load(path, mode)?;
    let spec = &world.scene().spec;
    let mut out = String::new();
    writeln!(
        out,
        "scene {} ({}), mode {}",
        world.scene().name,
        path.display(),
        world.mode().name()
    )?;
    writeln!(
        out,
        "particles: {} fluid, {} wall",
        world.len(),
        world.boundary().len()
    )?;
    for (k, name) in world.sets().iter().enumerate() {
        let n = world
            .particles()
            .sets
            .iter()
            .filter(|m| *m & (1u64 << k) != 0)
            .count();
        writeln!(out, "  set {name}: {n} particles")?;
    }
    writeln!(
        out,
        "spacing {} m, h {} m (support {} m), c0 {} m/s, P0 {:.1} Pa",
        world.params().spacing,
        world.kernel().h,
        world.kernel().support,
        world.params().c0,
        world.tait().p0
    )?;
    let dt = world
        .params()
        .max_dt
        .min(world.params().cfl * world.kernel().h / world.params().c0);
    writeln!(
        out,
        "estimated dt {dt:.3e} s (acoustic limit at rest), about {:.0} steps to t = {} s",
        spec.time.end / dt as f64,
        spec.time.end
    )?;
    write!(out, "{}", world.plan())?;
    emit(&out)
}

/// Write `text` to standard output. A reader that has gone (`macsph check … | head -3`) ends
/// the output quietly, as `cat` does; any other failure is an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(|e| anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// Set `stop` on the first Ctrl-C (SIGINT); exit at once on the second. The signal is taken
/// by tokio, which the rerun server already links with signal support.
fn watch_ctrl_c(stop: Arc<AtomicBool>) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    std::thread::Builder::new()
        .name("ctrl-c".into())
        .spawn(move || {
            rt.block_on(async {
                while tokio::signal::ctrl_c().await.is_ok() {
                    if stop.swap(true, std::sync::atomic::Ordering::SeqCst) {
                        std::process::exit(130);
                    }
                }
            })
        })?;
    Ok(())
}

fn run_scene(args: &RunArgs) -> anyhow::Result<()> {
    let Some(from) = &args.from else {
        return drive(
            load(&args.scene, args.mode)?,
            Start::Fresh,
            &args.go,
            &args.scene,
        );
    };
    let scene = load_scene(&args.scene, args.mode)?;
    let checkpoint = open_checkpoint(from).map_err(|e| anyhow::anyhow!("--from: {e:#}"))?;
    let at = checkpoint.run_point();
    let world = (checkpoint.branch(scene))
        .map_err(|e| anyhow::anyhow!("--from {}: {e}", from.display()))?;
    // The branch's output starts with a frame now (numbered as the original's frame here when
    // it had one), then keeps the original's frame times.
    let start = RunPoint {
        frames: at.frames - u64::from(at.frame_here && at.frames > 0),
        ..at
    };
    drive(world, Start::Branch(start), &args.go, &args.scene)
}

fn resume(args: &ResumeArgs) -> anyhow::Result<()> {
    let path = &args.checkpoint;
    let checkpoint = open_checkpoint(path)?;
    let start = checkpoint.run_point();
    let world = (checkpoint.resume()).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    drive(world, Start::Resume(start), &args.go, path)
}

/// Read and check a checkpoint; the error names the file.
fn open_checkpoint(path: &Path) -> anyhow::Result<Checkpoint> {
    Checkpoint::read(path).map_err(|e| match e {
        e @ CheckpointError::Io { .. } => anyhow::anyhow!("{e}"),
        e => anyhow::anyhow!("{}: {e}", path.display()),
    })
}

/// The checkpoint plan the arguments give, its folder made; none without either flag.
fn checkpoint_plan(args: &GoArgs) -> anyhow::Result<Option<CheckpointPlan>> {
    let every = match args.checkpoint_every {
        Some(e) if !(e > 0.0 && e.is_finite()) => {
            anyhow::bail!("--checkpoint-every must be a positive number of seconds, got {e}")
        }
        Some(e) => e,
        None if args.checkpoint_dir.is_some() => f64::INFINITY,
        None => return Ok(None),
    };
    let dir = (args.checkpoint_dir.clone()).unwrap_or_else(|| PathBuf::from("checkpoints"));
    std::fs::create_dir_all(&dir)
        .map_err(|e| anyhow::anyhow!("--checkpoint-dir {}: {e}", dir.display()))?;
    Ok(Some(CheckpointPlan {
        every,
        dir,
        name: None,
    }))
}

/// Where a run's output starts.
enum Start {
    /// At frame 0, now.
    Fresh,
    /// Where a checkpoint's run left its output.
    Resume(RunPoint),
    /// With a frame now, then at the checkpoint's run's frame times.
    Branch(RunPoint),
}

/// Run `world` with the outputs and controls `args` ask for; `source` names the run in
/// messages.
fn drive(mut world: World, start: Start, args: &GoArgs, source: &Path) -> anyhow::Result<()> {
    let (start, branch) = match start {
        Start::Fresh => (None, false),
        Start::Resume(at) => (Some(at), false),
        Start::Branch(at) => (Some(at), true),
    };
    let mut checkpoints = checkpoint_plan(args)?;
    if let (Some(plan), true) = (checkpoints.as_mut(), branch) {
        let step = world.step_count();
        plan.name = Some(format!("{}_from{step}", world.scene().name));
    }
    // Open every output before the first step, so a bad path costs nothing.
    let mut outputs: Vec<Box<dyn Observer>> = Vec::new();
    let export = match &args.export {
        Some(dir) => Some(ExportObserver::create(args.export_args.options(dir)?)?),
        None if args.export_args.any() => {
            anyhow::bail!("--export-format and --surface need --export DIR")
        }
        None => None,
    };
    if let Some(p) = &args.metrics {
        outputs.push(Box::new(CsvObserver::create(p)?));
    }
    let recorder = stream::open_rerun(&args.stream)?;
    // The export runs first and finishes first; its handle keeps the recording open for the
    // surfaces it logs until it is done.
    if let Some(e) = export {
        let handle = recorder.as_ref().and_then(|r| r.stream_handle());
        outputs.insert(
            0,
            Box::new(e.with_recording(handle).with_report(!args.quiet)),
        );
    }
    if let Some(o) = recorder {
        outputs.push(Box::new(o));
    }
    if outputs.is_empty() && checkpoints.is_none() {
        eprintln!(
            "warning: {}: no output asked for, so the run keeps nothing; give --save FILE.rrd, \
             --serve, --connect, --spawn, --export DIR or --metrics FILE.csv",
            source.display()
        );
    }
    // Live control: the console, the TCP port and the panel feed one channel the run drains
    // between steps.
    if args.paused && !args.console && args.control.is_none() && args.panel.is_none() {
        anyhow::bail!(
            "--paused needs --console, --control or --panel: nothing could resume the run"
        );
    }
    let mut _server = None;
    let mut _panel = None;
    let mut controller = control::Controller::default();
    if args.console || args.control.is_some() || args.panel.is_some() {
        let (remote, inbox) = control::channel();
        if let Some(addr) = &args.panel {
            let addr = control::tcp::parse_addr(addr).map_err(|e| {
                anyhow::anyhow!("--panel: {}", e.replace("control address", "address"))
            })?;
            let viewer = if args.stream.serve_web {
                let grpc = stream::parse_serve_addr(
                    args.stream
                        .serve
                        .as_deref()
                        .unwrap_or(stream::DEFAULT_SERVE_ADDR),
                )?;
                Some(panel::http::Viewer {
                    web_port: args.stream.web_port,
                    grpc_port: grpc.port(),
                })
            } else {
                None
            };
            let hub = panel::Hub::new();
            let server = panel::http::PanelServer::bind(addr, remote.clone(), hub.clone(), viewer)
                .map_err(|e| anyhow::anyhow!("--panel: cannot listen on {addr}: {e}"))?;
            let bound = server.local_addr();
            if !bound.ip().is_loopback() {
                eprintln!(
                    "warning: the panel listens on {bound}, beyond this machine: anyone who can \
                     reach it can direct the run"
                );
            }
            eprintln!("panel: http://{bound}/");
            outputs.push(Box::new(panel::PanelObserver::new(hub)));
            _panel = Some(server);
        }
        if let Some(addr) = &args.control {
            let addr = control::tcp::parse_addr(addr).map_err(anyhow::Error::msg)?;
            let server = control::tcp::ControlServer::bind(addr, remote.clone())
                .map_err(|e| anyhow::anyhow!("cannot listen on {addr}: {e}"))?;
            eprintln!("control port listening on {}", server.local_addr());
            _server = Some(server);
        }
        if args.console {
            control::console::spawn(remote)?;
            if !args.quiet {
                eprintln!("console: type `help` for the commands");
            }
        }
        controller = control::Controller::new(Some(inbox));
        controller.set_paused(args.paused);
    }
    // Ctrl-C stops after the current step, so every observer is finished and a recording
    // opens with every frame written so far; a second Ctrl-C exits at once.
    let stop = Arc::new(AtomicBool::new(false));
    watch_ctrl_c(stop.clone())?;
    if !args.quiet && !args.console {
        outputs.push(Box::new(macsph::progress::ProgressBar::new()));
    }
    let opts = RunOptions {
        until: args.until,
        steps: args.steps,
        stop: Some(stop),
        start,
        checkpoints,
        frame_at_start: branch,
    };
    let mut observers: Vec<&mut dyn Observer> = outputs
        .iter_mut()
        .map(|b| b.as_mut() as &mut dyn Observer)
        .collect();
    let summary = run::run_controlled(&mut world, controller, &mut observers, &opts)?;
    if !args.quiet {
        eprintln!(
            "{} steps to t = {:.4} s in {:.2} s ({:.0} particle-steps/s), {} frames{}",
            summary.steps,
            summary.sim_time,
            summary.wall_seconds,
            summary.steps as f64 * world.len() as f64 / summary.wall_seconds.max(1e-9),
            summary.frames,
            if summary.ending == Ending::Stopped {
                ", stopped on request"
            } else {
                ""
            }
        );
    }
    Ok(())
}

fn study(args: &StudyArgs) -> anyhow::Result<()> {
    let opts = macsph::study::StudyOptions {
        names: args.study.clone(),
        out: args.out.clone(),
        quick: args.quick,
        references: args
            .reference
            .clone()
            .map_or(References::Embedded, References::Dir),
    };
    let t0 = std::time::Instant::now();
    let results = macsph::study::run_and_write(&opts, &mut |r| match &r.outcome {
        Ok(m) => eprintln!(
            "{} {}={}: {} in {:.1} s wall, {:.1} s cpu ({} steps, {} particles)",
            r.study,
            r.knob,
            r.value,
            m.errors
                .iter()
                .map(|(n, v)| format!("{n} {v:.3e}"))
                .collect::<Vec<_>>()
                .join(", "),
            m.wall_seconds,
            m.cpu_seconds,
            m.steps,
            m.particles
        ),
        Err(e) => eprintln!("{} {}={}: failed: {e}", r.study, r.knob, r.value),
    })?;
    for r in &results {
        for o in macsph::study::report::orders(r) {
            eprintln!(
                "{} {} {} -> {}: observed order of {} {:.2}",
                r.study.name, o.knob, o.coarse, o.fine, o.measure, o.order
            );
        }
    }
    for r in &results {
        for x in macsph::study::report::extrapolations(r) {
            eprintln!(
                "{} {} {}: Richardson: {} of order {:.2}, limit {:.4e}",
                r.study.name,
                x.knob,
                x.values.join(", "),
                x.measure,
                x.order,
                x.limit
            );
        }
    }
    let runs: usize = results.iter().map(|r| r.records.len()).sum();
    eprintln!(
        "{runs} runs in {:.0} s; wrote {}",
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn export_recording(rrd: &Path, dir: &Path, args: &ExportArgs) -> anyhow::Result<()> {
    let done = export::recording::export_recording(rrd, &args.options(dir)?)?;
    let s = done.stats;
    eprintln!(
        "export: {} frames of {}, {} files in {} ({:.1} ms a frame writing particles{})",
        s.frames,
        rrd.display(),
        s.files,
        dir.display(),
        1e3 * s.write_seconds / s.frames.max(1) as f64,
        if args.surface {
            format!(
                ", {:.1} ms meshing",
                1e3 * s.mesh_seconds / s.frames.max(1) as f64
            )
        } else {
            String::new()
        }
    );
    for (field, n) in &done.missing {
        let written = if *field == "id" { "4294967295" } else { "NaN" };
        eprintln!(
            "export: the recording has no {field} for {n} particle-frames: written as {written}"
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(args) => run_scene(args),
        Command::Resume(args) => resume(args),
        Command::Check { scene, mode } => check(scene, *mode),
        Command::Explain { scene, mode } => {
            load(scene, *mode).and_then(|world| emit(&world.plan().to_string()))
        }
        Command::Study(args) => study(args),
        Command::Export {
            recording,
            dir,
            export,
        } => export_recording(recording, dir, export),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
