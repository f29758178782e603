//! The animator's control channel: commands from a console on standard input and a
//! line-protocol TCP port, fed into one bounded channel that the run loop's [`Controller`]
//! drains between steps ([`Controller::drain`]), never mid-step. The scene's `[[force]]` script
//! is the world's own: the world starts its forces at the top of a step, and the controller has
//! them brought up to date before it applies a live command, so a live command on a set comes
//! after the script's start and replaces it.
//!
//! # Who checks what
//! A source parses each line ([`Command::parse`]: syntax, finite numbers, static ranges) and
//! answers a malformed one at once, without queueing it. Everything that depends on the world
//! (does the set exist, is the parameter declared, is the region empty, is the run paused) is
//! checked by the simulation thread when it drains the command; it then sends the one reply
//! line (`ok …` or `error …`) back through the [`Request`]'s own reply channel. A refused
//! command changes nothing. So replies are always true of the state the command met, with no
//! shared catalogue to keep in step with the world.
//!
//! # Sets and forces
//! Every named scene block is a set; `select` adds sets (at most [`crate::sets::MAX_SETS`]). At most
//! one force acts on a set: a new one replaces it. Forces act on every particle of the set,
//! whatever its class ([`crate::effects::timed_force`]): SPH and MIXA particles take the
//! acceleration; MIXB and MAC particles, moved by the grid, through a velocity impulse on the
//! faces of the cells that hold them. Forces are applied in set order, so a run is repeatable.
//!
//! # Recording
//! Every applied command, every refused one and every force that ends is a log line
//! ([`LogLine`]) with the step and simulated time it took effect; the run loop hands them to the
//! observers (the recording's `log` entity). Active forces go into every frame as arrows at the
//! set's centre of mass.

pub mod command;
pub mod console;
pub mod lines;

pub mod tcp;

use std::fmt;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};

pub use crate::params::Param;
pub use command::{Command, ParseError, Push, Region, Until};

use crate::checkpoint::{CheckpointPlan, RunPoint};
use crate::observe::{LogLevel, LogLine};
use crate::sets;
use crate::world::World;

/// Commands that can wait in the channel; a source finding it full answers `error busy`.
pub const QUEUE: usize = 64;

/// Where a live command came from (the scene's script is the world's: it starts its forces at
/// the top of a step).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    Console,
    Remote(SocketAddr),
    /// The web panel ([`crate::panel`]), with the address of the page's browser.
    Panel(SocketAddr),
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::Console => f.write_str("console"),
            Source::Remote(a) => write!(f, "tcp {a}"),
            Source::Panel(a) => write!(f, "panel {a}"),
        }
    }
}

/// A parsed command on its way to the simulation thread.
#[derive(Debug)]
pub struct Request {
    pub command: Command,
    /// The line as typed, for the log.
    pub line: String,
    pub source: Source,
    /// Where the one reply line goes.
    pub reply: Option<Sender<String>>,
}

/// The sending side, one clone per source.
#[derive(Clone, Debug)]
pub struct Remote {
    tx: Sender<Request>,
    ended: Arc<AtomicBool>,
}

/// The receiving side, owned by the run loop's [`Controller`]; dropping it tells the sources
/// the run has ended.
#[derive(Debug)]
pub struct Inbox {
    rx: Receiver<Request>,
    ended: Arc<AtomicBool>,
}

impl Drop for Inbox {
    fn drop(&mut self) {
        self.ended.store(true, Ordering::SeqCst);
    }
}

/// A new control channel of [`QUEUE`] places.
pub fn channel() -> (Remote, Inbox) {
    let (tx, rx) = crossbeam_channel::bounded(QUEUE);
    let ended = Arc::new(AtomicBool::new(false));
    (
        Remote {
            tx,
            ended: ended.clone(),
        },
        Inbox { rx, ended },
    )
}

impl Remote {
    /// Parse `line`, queue it and wait for the simulation's reply; returns the reply line.
    pub fn submit(&self, line: &str, source: Source) -> String {
        let command = match Command::parse(line) {
            Ok(Command::Help) => return format!("ok {}", command::HELP),
            Ok(c) => c,
            Err(e) => return format!("error {e}"),
        };
        if self.ended.load(Ordering::SeqCst) {
            return "error the run has ended".into();
        }
        let (reply_tx, reply_rx) = crossbeam_channel::bounded(1);
        let request = Request {
            command,
            line: line.trim().to_string(),
            source,
            reply: Some(reply_tx),
        };
        match self.tx.try_send(request) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                return format!(
                    "error busy: {QUEUE} commands are already waiting; nothing was changed, send again later"
                )
            }
            Err(TrySendError::Disconnected(_)) => return "error the run has ended".into(),
        }
        loop {
            match reply_rx.recv_timeout(Duration::from_millis(100)) {
                Ok(r) => return r,
                Err(RecvTimeoutError::Disconnected) => return "error the run has ended".into(),
                Err(RecvTimeoutError::Timeout) if self.ended.load(Ordering::SeqCst) => {
                    return "error the run has ended".into()
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
        }
    }

    /// Commands waiting in the channel.
    pub fn queued(&self) -> usize {
        self.tx.len()
    }

    /// Whether the run has ended (the inbox is gone).
    pub fn ended(&self) -> bool {
        self.ended.load(Ordering::SeqCst)
    }
}

/// The animator's side of a run, owned by the run loop: the live inbox, pause and quit, and the
/// log of what the commands did. The forces and parameters they change are the world's.
#[derive(Debug, Default)]
pub struct Controller {
    inbox: Option<Inbox>,
    /// Every live source has closed its sending side.
    sources_closed: bool,
    paused: bool,
    /// Steps a paused run may still take (`step N`).
    step_credit: u64,
    quit: bool,
    log: Vec<LogLine>,
    /// Where the `checkpoint` command writes (none: it is refused).
    checkpoints: Option<CheckpointPlan>,
    /// The run's place in its output before the next step, for the `checkpoint` command.
    here: RunPoint,
    /// The next step goes stage by stage (`step --stages`).
    staged: bool,
}

impl Controller {
    /// A controller taking commands from `inbox` (`None`: no live source, only the scene's
    /// script acts).
    pub fn new(inbox: Option<Inbox>) -> Self {
        Self {
            inbox,
            ..Self::default()
        }
    }

    /// Whether a live source is attached (then the step has a forces stage even without a
    /// script).
    pub fn is_live(&self) -> bool {
        self.inbox.is_some()
    }

    /// Whether the step about to run goes stage by stage (asked by `step --stages`); asking
    /// clears it.
    pub fn take_staged(&mut self) -> bool {
        std::mem::take(&mut self.staged)
    }

    /// Where the `checkpoint` command writes (none: it is refused); set once, at the run's
    /// start.
    pub fn set_checkpoints(&mut self, plan: Option<CheckpointPlan>) {
        self.checkpoints = plan;
    }

    /// The run's place in its output before the next step (what a checkpoint records).
    pub fn set_run_point(&mut self, here: RunPoint) {
        self.here = here;
    }

    /// Drop the inbox: sources are told the run has ended.
    pub fn close(&mut self) {
        self.inbox = None;
    }

    pub fn is_paused(&self) -> bool {
        self.paused
    }

    /// Pause (or resume) before the next step, e.g. to start a run paused.
    pub fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
        self.step_credit = 0;
    }

    pub fn quit_requested(&self) -> bool {
        self.quit
    }

    /// The log lines since the last call.
    pub fn take_log(&mut self) -> Vec<LogLine> {
        std::mem::take(&mut self.log)
    }

    fn note(&mut self, world: &World, level: LogLevel, text: String) {
        self.log.push(LogLine {
            step: world.step_count(),
            time: world.time(),
            level,
            text,
        });
    }

    /// Apply one command to the world, or refuse it and change nothing.
    fn apply(&mut self, world: &mut World, cmd: &Command) -> Result<String, String> {
        match cmd {
            Command::Force { set, push, until } => world.start_force(set, *push, *until),
            Command::Stop { set: Some(set) } => world.stop_force(set),
            Command::Stop { set: None } => Ok(world.stop_all_forces()),
            Command::Pause => {
                self.set_paused(true);
                Ok(format!(
                    "paused at step {}, t = {} s",
                    world.step_count(),
                    world.time()
                ))
            }
            Command::Resume => {
                let was = self.paused;
                self.set_paused(false);
                Ok(if was {
                    "resumed"
                } else {
                    "not paused: running"
                }
                .into())
            }
            Command::Step(n) => {
                if !self.paused {
                    return Err("not paused: `step` advances a paused run (`pause` first)".into());
                }
                self.step_credit += n;
                Ok(format!("stepping {n} from step {}", world.step_count()))
            }
            Command::StepStages => {
                if self.paused {
                    self.step_credit += 1;
                }
                self.staged = true;
                Ok(format!(
                    "step {} stage by stage ({} stages)",
                    world.step_count() + 1,
                    world.stages().len()
                ))
            }
            Command::Set { param, value } => {
                let p = Param::from_name(param)?;
                let v = p.check(*value)?;
                let Some(old) = world.parameter(p) else {
                    return Err(format!(
                        "`{}` ({}) is not declared by the scene: declare it to change it",
                        p.name(),
                        p.field()
                    ));
                };
                world.set_parameter(p, v);
                Ok(format!("{} = {v} (was {old})", p.name()))
            }
            Command::Select { name, region } => world.select(name, region),
            Command::List => Ok(self.list(world)),
            Command::Checkpoint => {
                let (Some(plan), here) = (&self.checkpoints, self.here) else {
                    return Err("this run writes no checkpoints (start it with \
                                --checkpoint-dir DIR)"
                        .into());
                };
                let path = plan.path(world);
                let bytes = world
                    .write_checkpoint(&path, here)
                    .map_err(|e| e.to_string())?;
                Ok(format!(
                    "checkpoint {} at step {}, t = {} s ({:.1} MB)",
                    path.display(),
                    world.step_count(),
                    world.time(),
                    bytes as f64 / 1e6
                ))
            }
            Command::Quit => {
                self.quit = true;
                Ok(format!(
                    "quitting at step {}, t = {} s",
                    world.step_count(),
                    world.time()
                ))
            }
            Command::Help => Ok(command::HELP.into()),
        }
    }

    fn list(&self, world: &World) -> String {
        let st = sets::stats(world.particles(), world.sets().len());
        let sets: Vec<String> = world
            .sets()
            .iter()
            .zip(&st)
            .map(|(n, s)| format!("{n} ({} particles, centre y = {:.4} m)", s.count, s.com.y))
            .collect();
        let forces: Vec<String> = world
            .forces()
            .active()
            .iter()
            .map(|f| {
                let end = f
                    .until
                    .map_or("until stopped".into(), |u| format!("until t = {u} s"));
                format!("{} {:?} m/s² {end}", f.set, f.accel.to_array())
            })
            .collect();
        let params: Vec<String> = Param::ALL
            .iter()
            .map(|&p| match world.parameter(p) {
                Some(v) => format!("{} = {v}", p.name()),
                None => format!("{} (not declared)", p.name()),
            })
            .collect();
        format!(
            "step {}, t = {} s, {}; sets: {}; forces: {}; parameters: {}",
            world.step_count(),
            world.time(),
            if self.paused { "paused" } else { "running" },
            sets.join(", "),
            if forces.is_empty() {
                "none".into()
            } else {
                forces.join(", ")
            },
            params.join(", ")
        )
    }

    /// Apply a drained request, reply, and log it.
    fn handle(&mut self, world: &mut World, req: Request) {
        let result = self.apply(world, &req.command);
        let (level, text, reply) = match &result {
            Ok(msg) => (
                LogLevel::Info,
                format!("[{}] {msg}", req.source),
                format!("ok {msg}"),
            ),
            Err(e) => (
                LogLevel::Warn,
                format!("[{}] refused `{}`: {e}", req.source, req.line),
                format!("error {e}"),
            ),
        };
        // List is a question, not a change: answered, not recorded.
        if req.command != Command::List {
            self.note(world, level, text);
        }
        if let Some(r) = req.reply {
            let _ = r.try_send(reply);
        }
    }

    /// Between two steps: bring the world's forces up to date (end the expired ones, start the
    /// scripted ones that are due), then apply every queued command in the order they came. A
    /// live controller declares its forces to the world the first time, so the step has its
    /// forces stage.
    pub fn drain(&mut self, world: &mut World) {
        if self.is_live() && !world.forces().is_live() {
            world.declare_live_forces();
        }
        world.update_forces();
        while let Some(next) = self.inbox.as_ref().map(|inbox| inbox.rx.try_recv()) {
            match next {
                Ok(req) => self.handle(world, req),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    self.sources_closed = true;
                    break;
                }
            }
        }
    }

    /// Drain, then wait while paused (draining as commands arrive) until the run may step,
    /// quits, or `stop` is raised. A paused run whose every live source has closed resumes,
    /// with a warning: nothing could resume it otherwise.
    pub fn gate(&mut self, world: &mut World, stop: Option<&AtomicBool>) -> Gate {
        self.drain(world);
        loop {
            if self.quit {
                return Gate::Quit;
            }
            if !self.paused {
                return Gate::Step;
            }
            if self.step_credit > 0 {
                self.step_credit -= 1;
                return Gate::Step;
            }
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Gate::Interrupted;
            }
            let next = match (&self.inbox, self.sources_closed) {
                (Some(inbox), false) => inbox.rx.recv_timeout(Duration::from_millis(100)),
                _ => Err(RecvTimeoutError::Disconnected),
            };
            match next {
                Ok(req) => self.handle(world, req),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    self.sources_closed = true;
                    self.set_paused(false);
                    self.note(
                        world,
                        LogLevel::Warn,
                        "paused with no control source left open: resuming".into(),
                    );
                }
            }
        }
    }
}

/// What the run loop does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Gate {
    /// Take a step.
    Step,
    /// A `quit` command: end the run.
    Quit,
    /// The stop flag was raised while paused.
    Interrupted,
}

/// Active forces as arrows for a frame: (set, centre of mass, acceleration).
pub fn arrows(world: &World) -> Vec<(String, [f32; 3], [f32; 3])> {
    let forces = world.forces().active();
    let Some(last) = forces.last() else {
        return Vec::new();
    };
    let st = sets::stats(world.particles(), last.bit.trailing_zeros() as usize + 1);
    forces
        .iter()
        .map(|f| {
            let s = &st[f.bit.trailing_zeros() as usize];
            (
                f.set.clone(),
                s.com.as_vec3().to_array(),
                f.accel.to_array(),
            )
        })
        .collect()
}
