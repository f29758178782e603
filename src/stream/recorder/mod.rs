//! The Rerun observer: the simulation thread copies each snapshot into an owned message and
//! hands it over a bounded channel to a recorder thread, which owns the `RecordingStream`,
//! builds the archetypes and logs them.
//!
//! Two channels run side by side: one for frames (bounded by [`RecorderOptions::queue_frames`],
//! where the policy applies) and one for metric rows and log lines (bounded by
//! [`RecorderOptions::event_capacity`]). With [`StreamPolicy::Block`] a full channel makes the
//! simulation wait, so every frame and row is recorded. With [`StreamPolicy::DropOldest`] the
//! simulation never waits: a full frame queue loses its oldest frame, and — only if the recorder
//! has been stuck long enough to fill the much larger event queue — the oldest event too. Both
//! are counted, logged into the recording as warnings and reported by [`RerunObserver::stats`]
//! and at [`Observer::finish`].

mod thread;

use thread::Recorder;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context as _};
use crossbeam_channel::{bounded, never, select, Receiver, Sender, TryRecvError, TrySendError};
use rerun::external::arrow::array::{Float32Array, StringArray, UInt32Array};
use rerun::RecordingStream;

use super::grid;
use super::layout::{self, TIMELINE_SIM_TIME, TIMELINE_STEP};
use macsph_solver::observe::{
    Frame, GridSlice, Layers, LogLevel, MetricsRow, Observer, Readings, RunInfo, StageFrame,
};
use macsph_solver::particles::ParticleClass;
use macsph_solver::sph::check::BlowUp;

/// What happens when the recorder falls behind the simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum StreamPolicy {
    /// The simulation waits for the recorder: every frame is recorded (default with `--save`).
    Block,
    /// The simulation never waits: when the queue is full the oldest queued frame is dropped
    /// (default for live viewing).
    DropOldest,
}

/// How the class point clouds are coloured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ColorBy {
    /// A fixed colour per class, from the annotation context (the legend names them).
    #[default]
    Class,
    /// Speed through a viridis colour map (its top is logged at `stream/speed_max`).
    Speed,
    /// Density error `|ρ/ρ0 − 1|` through viridis, from 0 to 2 % (fixed, so frames compare);
    /// MAC markers keep their class colour (the grid holds the bulk's density).
    Density,
    /// Pressure through viridis, from 0 to `ρ0·|g|·H` (`H` the container's height; `P0/10`
    /// without gravity), fixed so frames compare; MAC markers keep their class colour.
    Pressure,
}

/// Top of the density-error colour map: 2 %.
pub const DENSITY_ERROR_MAX: f32 = 0.02;

/// Everything the recorder needs to know besides the stream itself.
#[derive(Clone, Debug)]
pub struct RecorderOptions {
    pub policy: StreamPolicy,
    /// Frames that may wait in the queue.
    pub queue_frames: usize,
    /// Metric rows and log lines that may wait in their queue.
    pub event_capacity: usize,
    /// Log `fluid/velocity` arrows.
    pub arrows: bool,
    /// Draw an arrow for every `arrow_stride`-th particle.
    pub arrow_stride: usize,
    /// At most this many arrows a frame (the stride grows to fit); 0 = no limit.
    pub arrow_limit: usize,
    /// Arrow length per unit velocity, seconds (length = speed × scale).
    pub arrow_scale: f32,
    pub color_by: ColorBy,
    /// Top of the speed colour map, m/s; `None` = the largest speed seen so far.
    pub speed_max: Option<f32>,
    /// Attach to each point what the viewer shows when it is hovered or selected: the stable
    /// particle `id`, `speed` (m/s, when velocities are sent), the `sets` it belongs to, and
    /// for SPH, MIXA and MIXB particles `density` (kg/m³) and `pressure` (Pa). MAC markers
    /// carry no density or pressure of their own (the grid holds the bulk's).
    pub point_details: bool,
    /// Log every `mac_stride`-th MAC marker only (the deep markers are many and rarely
    /// looked at one by one).
    pub mac_stride: usize,
    /// Log the MAC grid's mid-plane (`grid/slice/…`) and its cell of largest divergence.
    pub mac_slice: bool,
    /// Log `sets/<name>` layers.
    pub show_sets: bool,
    /// Length of a force arrow per unit acceleration, s² (length = |a| × scale).
    pub force_scale: f32,
    /// Send pending metric rows at least this often (for live viewers); `None` sends them in
    /// columns of 1024 rows and at the end (smallest files).
    pub live_flush: Option<Duration>,
    /// Keep the stream (and any server) alive this long after the run ends.
    pub linger: Duration,
    /// Longest [`Observer::finish`] waits for the recorder to drain and finalise.
    pub finish_timeout: Duration,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            policy: StreamPolicy::Block,
            queue_frames: 4,
            event_capacity: 1 << 16,
            arrows: true,
            arrow_stride: 1,
            arrow_limit: 20_000,
            arrow_scale: 0.02,
            color_by: ColorBy::Class,
            speed_max: None,
            point_details: true,
            mac_stride: 1,
            mac_slice: true,
            show_sets: false,
            force_scale: 0.02,
            live_flush: Some(Duration::from_secs(1)),
            linger: Duration::ZERO,
            finish_timeout: Duration::from_secs(120),
        }
    }
}

impl ColorBy {
    /// Whether this colouring reads densities and pressures.
    pub fn needs_fields(self) -> bool {
        matches!(self, ColorBy::Density | ColorBy::Pressure)
    }
}

impl RecorderOptions {
    /// Whether frames must carry velocities.
    pub fn needs_velocities(&self) -> bool {
        self.arrows || self.color_by == ColorBy::Speed
    }
}

/// Counts of what went through the observer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Frames handed to the observer.
    pub frames_sent: u64,
    /// Frames logged into the recording.
    pub frames_recorded: u64,
    /// Frames the drop-oldest policy discarded.
    pub frames_dropped: u64,
    /// Metric rows handed to the observer.
    pub rows_sent: u64,
    /// Metric rows logged into the recording.
    pub rows_recorded: u64,
    /// Log lines logged into the recording.
    pub log_lines: u64,
    /// Metric rows and log lines discarded because their queue was full (drop-oldest only).
    pub events_dropped: u64,
}

#[derive(Default)]
struct Counters {
    frames_sent: AtomicU64,
    frames_recorded: AtomicU64,
    frames_dropped: AtomicU64,
    rows_sent: AtomicU64,
    rows_recorded: AtomicU64,
    log_lines: AtomicU64,
    events_dropped: AtomicU64,
}

impl Counters {
    fn snapshot(&self) -> StreamStats {
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        StreamStats {
            frames_sent: g(&self.frames_sent),
            frames_recorded: g(&self.frames_recorded),
            frames_dropped: g(&self.frames_dropped),
            rows_sent: g(&self.rows_sent),
            rows_recorded: g(&self.rows_recorded),
            log_lines: g(&self.log_lines),
            events_dropped: g(&self.events_dropped),
        }
    }
}

#[derive(Default)]
struct Gate {
    paused: Mutex<bool>,
    cv: Condvar,
}

impl Gate {
    fn set(&self, paused: bool) {
        *self.paused.lock().unwrap_or_else(|e| e.into_inner()) = paused;
        self.cv.notify_all();
    }
    fn wait(&self) {
        let mut g = self.paused.lock().unwrap_or_else(|e| e.into_inner());
        while *g {
            g = self.cv.wait(g).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// Holds the recorder thread between messages (a paused viewer, or a test of the policies).
/// While paused the queues fill; the policy decides what the simulation does then.
#[derive(Clone)]
pub struct PauseHandle(Arc<Gate>);

impl PauseHandle {
    pub fn pause(&self) {
        self.0.set(true);
    }
    pub fn resume(&self) {
        self.0.set(false);
    }
}

/// An owned frame snapshot, as the recorder needs it.
#[derive(Default)]
struct FrameMsg {
    step: u64,
    time: f64,
    positions: Vec<[f32; 3]>,
    velocities: Vec<[f32; 3]>,
    ids: Vec<u32>,
    densities: Vec<f32>,
    pressures: Vec<f32>,
    classes: Vec<ParticleClass>,
    set_bits: Vec<u64>,
    layers: Option<Layers>,
    forces: Vec<(String, [f32; 3], [f32; 3])>,
    grid: Option<GridSlice>,
    readings: Readings,
}

impl FrameMsg {
    /// Copies what the recorder will use, reusing this message's buffers. Ids are always
    /// copied: a blow-up report is drawn on its particle in the last frame.
    fn fill(&mut self, f: &Frame, velocities: bool, sets: bool, details: bool, grid: bool) {
        self.step = f.step;
        self.time = f.time;
        copy_into(&mut self.positions, &f.positions);
        copy_into(&mut self.classes, &f.classes);
        copy_into(&mut self.ids, &f.ids);
        if velocities {
            copy_into(&mut self.velocities, &f.velocities);
        } else {
            self.velocities.clear();
        }
        if details {
            copy_into(&mut self.densities, &f.densities);
            copy_into(&mut self.pressures, &f.pressures);
        } else {
            self.densities.clear();
            self.pressures.clear();
        }
        if sets || details {
            copy_into(&mut self.set_bits, &f.set_bits);
        } else {
            self.set_bits.clear();
        }
        self.layers.clone_from(&f.layers);
        self.forces.clone_from(&f.forces);
        self.readings.clone_from(&f.readings);
        if grid {
            self.grid.clone_from(&f.grid);
        } else {
            self.grid = None;
        }
    }
}

fn copy_into<T: Copy>(dst: &mut Vec<T>, src: &[T]) {
    dst.clear();
    dst.extend_from_slice(src);
}

enum Event {
    Metrics(MetricsRow),
    Log {
        step: u64,
        time: f64,
        level: LogLevel,
        text: String,
    },
    BlowUp(BlowUp),
    /// The particles after one stage of a stage-by-stage step.
    Stage(Box<StageFrame>),
}

/// Streams a run into Rerun. See the module documentation for the threading and the policies,
/// and [`super::layout`] for the entity layout.
pub struct RerunObserver {
    opts: RecorderOptions,
    rec: Option<RecordingStream>,
    frame_tx: Option<Sender<FrameMsg>>,
    /// A second receiver for the frame queue, used by drop-oldest to pop the oldest frame.
    frame_rx: Option<Receiver<FrameMsg>>,
    event_tx: Option<Sender<Event>>,
    event_rx: Option<Receiver<Event>>,
    recycle_tx: Option<Sender<FrameMsg>>,
    recycle_rx: Receiver<FrameMsg>,
    thread: Option<JoinHandle<anyhow::Result<()>>>,
    counters: Arc<Counters>,
    gate: Arc<Gate>,
    keep_alive: Vec<Box<dyn Send>>,
    finished: bool,
}

impl RerunObserver {
    /// An observer logging into `rec` (any sink: a file, a server, memory).
    pub fn new(rec: RecordingStream, opts: RecorderOptions) -> Self {
        let (frame_tx, frame_rx) = bounded(opts.queue_frames.max(1));
        let (event_tx, event_rx) = bounded(opts.event_capacity.max(16));
        let (recycle_tx, recycle_rx) = bounded(opts.queue_frames.max(1) + 2);
        // The default timelines would add a wall-clock column to every row; a recording is
        // navigated by `step` and `sim_time` only.
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        Self {
            opts,
            rec: Some(rec),
            frame_tx: Some(frame_tx),
            frame_rx: Some(frame_rx),
            event_tx: Some(event_tx),
            event_rx: Some(event_rx),
            recycle_tx: Some(recycle_tx),
            recycle_rx,
            thread: None,
            counters: Arc::default(),
            gate: Arc::default(),
            keep_alive: Vec::new(),
            finished: false,
        }
    }

    /// Keeps `thing` (e.g. a web-viewer server) alive until the observer has finished.
    pub fn keep_alive(&mut self, thing: Box<dyn Send>) {
        self.keep_alive.push(thing);
    }

    pub fn options(&self) -> &RecorderOptions {
        &self.opts
    }

    /// Another handle to the recording stream, for an observer that logs entities of its own
    /// (the export's surfaces); `None` once the recorder has started. The file is finalised
    /// when the last handle is dropped.
    pub fn stream_handle(&self) -> Option<RecordingStream> {
        self.rec.clone()
    }

    /// Counts so far (final after [`Observer::finish`]).
    pub fn stats(&self) -> StreamStats {
        self.counters.snapshot()
    }

    /// A handle that pauses and resumes the recorder thread.
    pub fn pause_handle(&self) -> PauseHandle {
        PauseHandle(self.gate.clone())
    }

    /// The recorder's error, if it stopped before being asked to.
    fn check_recorder(&mut self) -> anyhow::Result<()> {
        if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
            let t = self.thread.take().expect("checked");
            self.finished = true;
            return match t.join() {
                Ok(Ok(())) => Err(anyhow!("the Rerun recorder stopped early")),
                Ok(Err(e)) => Err(e.context("the Rerun recorder stopped")),
                Err(_) => Err(anyhow!("the Rerun recorder panicked")),
            };
        }
        Ok(())
    }

    fn send_event(&mut self, ev: Event) -> anyhow::Result<()> {
        let Some(tx) = self.event_tx.as_ref() else {
            bail!("the Rerun observer has finished");
        };
        if self.thread.is_none() {
            // Before `begin` nobody drains the queue: never wait.
            if tx.try_send(ev).is_err() {
                self.counters.events_dropped.fetch_add(1, Ordering::Relaxed);
            }
            return Ok(());
        }
        match self.opts.policy {
            StreamPolicy::Block => tx
                .send(ev)
                .map_err(|_| anyhow!("the Rerun recorder has stopped")),
            StreamPolicy::DropOldest => {
                let rx = self.event_rx.as_ref().expect("kept until finish");
                let mut ev = ev;
                loop {
                    match tx.try_send(ev) {
                        Ok(()) => return Ok(()),
                        Err(TrySendError::Full(back)) => {
                            ev = back;
                            if rx.try_recv().is_ok() {
                                self.counters.events_dropped.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                        Err(TrySendError::Disconnected(_)) => {
                            bail!("the Rerun recorder has stopped")
                        }
                    }
                }
            }
        }
    }

    fn join_recorder(&mut self) -> anyhow::Result<()> {
        let Some(t) = self.thread.take() else {
            return Ok(());
        };
        let deadline = Instant::now() + self.opts.finish_timeout + self.opts.linger;
        while !t.is_finished() {
            if Instant::now() > deadline {
                // Leave the thread behind; it ends with the process.
                bail!(
                    "the Rerun recorder did not finish within {:.0} s; the recording may be \
                     incomplete",
                    (self.opts.finish_timeout + self.opts.linger).as_secs_f64()
                );
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        match t.join() {
            Ok(r) => r,
            Err(_) => Err(anyhow!("the Rerun recorder panicked")),
        }
    }
}

impl Observer for RerunObserver {
    fn begin(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        if self.thread.is_some() || self.finished {
            bail!("the Rerun observer was already started");
        }
        let rec = self
            .rec
            .take()
            .ok_or_else(|| anyhow!("the Rerun observer has no stream"))?;
        let frames = self.frame_rx.clone().expect("kept until finish");
        let events = self.event_rx.clone().expect("kept until finish");
        let recycle = self.recycle_tx.take().expect("taken once");
        let recorder = Recorder::new(rec, info.clone(), self.opts.clone(), self.counters.clone());
        let gate = self.gate.clone();
        let handle = std::thread::Builder::new()
            .name("macsph-recorder".into())
            .spawn(move || recorder.run(frames, events, recycle, gate))
            .context("cannot start the Rerun recorder thread")?;
        self.thread = Some(handle);
        if self.opts.policy == StreamPolicy::Block {
            // A blocking sender must see the channel close if the recorder dies, so the
            // observer keeps no receiver of its own.
            self.frame_rx = None;
            self.event_rx = None;
        }
        Ok(())
    }

    fn wants_velocities(&self) -> bool {
        self.opts.needs_velocities()
    }

    fn wants_frames(&self) -> bool {
        true
    }

    fn wants_grid_slice(&self) -> bool {
        self.opts.mac_slice
    }

    fn wants_metrics(&self) -> bool {
        true
    }

    fn wants_stages(&self) -> bool {
        true
    }

    fn stage(&mut self, stage: &StageFrame) -> anyhow::Result<()> {
        self.check_recorder()?;
        self.send_event(Event::Stage(Box::new(stage.clone())))
    }

    fn frame(&mut self, frame: &Frame) -> anyhow::Result<()> {
        if self.thread.is_none() {
            self.check_recorder()?;
            bail!("Observer::frame called before Observer::begin (or after finish)");
        }
        self.check_recorder()?;
        let mut msg = self.recycle_rx.try_recv().unwrap_or_default();
        msg.fill(
            frame,
            self.opts.needs_velocities(),
            self.opts.show_sets,
            self.opts.point_details || self.opts.color_by.needs_fields(),
            self.opts.mac_slice,
        );
        self.counters.frames_sent.fetch_add(1, Ordering::Relaxed);
        let tx = self.frame_tx.as_ref().expect("kept until finish");
        match self.opts.policy {
            StreamPolicy::Block => tx
                .send(msg)
                .map_err(|_| anyhow!("the Rerun recorder has stopped")),
            StreamPolicy::DropOldest => {
                let rx = self.frame_rx.as_ref().expect("kept until finish");
                loop {
                    match tx.try_send(msg) {
                        Ok(()) => return Ok(()),
                        Err(TrySendError::Full(back)) => {
                            msg = back;
                            if rx.try_recv().is_ok() {
                                self.counters.frames_dropped.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                        Err(TrySendError::Disconnected(_)) => {
                            bail!("the Rerun recorder has stopped")
                        }
                    }
                }
            }
        }
    }

    fn metrics(&mut self, row: &MetricsRow) -> anyhow::Result<()> {
        self.check_recorder()?;
        self.counters.rows_sent.fetch_add(1, Ordering::Relaxed);
        self.send_event(Event::Metrics(row.clone()))
    }

    fn log(&mut self, step: u64, time: f64, level: LogLevel, text: &str) {
        if self.finished {
            return;
        }
        let _ = self.send_event(Event::Log {
            step,
            time,
            level,
            text: text.to_owned(),
        });
    }

    fn blow_up(&mut self, report: &BlowUp) {
        if self.finished {
            return;
        }
        let _ = self.send_event(Event::BlowUp(report.clone()));
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        if self.finished {
            return Ok(());
        }
        if self.thread.is_none() && self.rec.is_some() {
            // Never begun: still drain what was queued and finalise the outputs.
            self.begin(&RunInfo::default())?;
        }
        self.finished = true;
        self.gate.set(false);
        self.frame_tx = None;
        self.event_tx = None;
        self.frame_rx = None;
        self.event_rx = None;
        let result = self.join_recorder();
        self.keep_alive.clear();
        let s = self.stats();
        if s.frames_dropped > 0 || s.events_dropped > 0 {
            eprintln!(
                "stream: the recorder fell behind: dropped {} of {} frames and {} metric rows \
                 or log lines (policy drop-oldest)",
                s.frames_dropped, s.frames_sent, s.events_dropped
            );
        }
        result
    }
}

impl Drop for RerunObserver {
    fn drop(&mut self) {
        if !self.finished {
            if let Err(e) = self.finish() {
                eprintln!("stream: {e:#}");
            }
        }
    }
}
