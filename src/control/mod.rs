//! The animator's control channel: commands from the scene's script, a console on standard
//! input and a line-protocol TCP port, all fed into one bounded channel that the simulation
//! thread drains at the top of every step ([`drain`]), never mid-step.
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
//! Every named scene block is a set; `select` adds sets (at most [`sets::MAX_SETS`]). At most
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
pub mod params;
pub mod sets;
pub mod tcp;

use std::collections::VecDeque;
use std::fmt;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender, TryRecvError, TrySendError};
use glam::Vec3;

pub use command::{Command, ParseError, Push, Region, Until};
pub use params::Param;

use crate::effects::TimedForce;
use crate::observe::LogLevel;
use crate::scene::SceneSpec;
use crate::world::World;

/// Commands that can wait in the channel; a source finding it full answers `error busy`.
pub const QUEUE: usize = 64;

/// Where a command came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    Script,
    Console,
    Remote(SocketAddr),
    /// The web panel ([`crate::panel`]), with the address of the page's browser.
    Panel(SocketAddr),
}

impl fmt::Display for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Source::Script => f.write_str("script"),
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

/// The receiving side, owned by the world's [`Controller`]; dropping it tells the sources the
/// run has ended.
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

/// A log line for the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct LogLine {
    pub step: u64,
    pub time: f64,
    pub level: LogLevel,
    pub text: String,
}

/// The control state a world carries: the script still to come, the live inbox, the active
/// forces, pause and quit.
#[derive(Debug, Default)]
pub struct Controller {
    /// The scene's script, by start time: `(start, command)`.
    script: VecDeque<(f64, Command)>,
    inbox: Option<Inbox>,
    /// Every live source has closed its sending side.
    sources_closed: bool,
    /// Active forces, one per set, in set order.
    forces: Vec<TimedForce>,
    paused: bool,
    /// Steps a paused run may still take (`step N`).
    step_credit: u64,
    quit: bool,
    log: Vec<LogLine>,
    /// Scratch: one flag per MAC cell.
    grid_flags: Vec<bool>,
}

impl Controller {
    /// The scene's `[[force]]` script (validated: sets exist, windows on a set do not overlap).
    pub fn from_scene(spec: &SceneSpec) -> Self {
        let mut script: Vec<(f64, Command)> = spec
            .forces
            .iter()
            .map(|f| {
                let push = match (f.acceleration, f.force) {
                    (_, Some(n)) => Push::Newton(Vec3::from(n)),
                    (Some(a), None) => Push::Accel(Vec3::from(a)),
                    (None, None) => Push::Accel(Vec3::ZERO),
                };
                let until = f.end.map_or(Until::Stopped, Until::At);
                let set = f.set.clone();
                (f.start, Command::Force { set, push, until })
            })
            .collect();
        script.sort_by(|a, b| a.0.total_cmp(&b.0));
        Self {
            script: script.into(),
            ..Self::default()
        }
    }

    /// Take commands from `inbox` from now on.
    pub fn attach(&mut self, inbox: Inbox) {
        self.inbox = Some(inbox);
        self.sources_closed = false;
    }

    /// Whether a live source is attached (then the step has a forces stage even without a
    /// script).
    pub fn is_live(&self) -> bool {
        self.inbox.is_some()
    }

    /// Drop the inbox: sources are told the run has ended.
    pub fn close(&mut self) {
        self.inbox = None;
    }

    /// The script's forces, for `macsph check`: `(start, command)`.
    pub fn script(&self) -> impl Iterator<Item = &(f64, Command)> {
        self.script.iter()
    }

    /// Active forces, in set order.
    pub fn forces(&self) -> &[TimedForce] {
        &self.forces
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

    /// Push the grid's share of the pushed sets ([`crate::effects::timed_force`]); returns the
    /// work done on the grid's liquid (of density `rho0`), J.
    pub(crate) fn push_grid(
        &mut self,
        grid: &mut crate::mac::MacGrid,
        p: &crate::particles::Particles,
        dt: f64,
        rho0: f64,
    ) -> f64 {
        crate::effects::timed_force::apply_to_grid(
            &self.forces,
            grid,
            p,
            dt,
            rho0,
            &mut self.grid_flags,
        )
    }

    fn note(&mut self, world: &World, level: LogLevel, text: String) {
        self.log.push(LogLine {
            step: world.step,
            time: world.time,
            level,
            text,
        });
    }

    /// Apply one command to the world, or refuse it and change nothing.
    fn apply(&mut self, world: &mut World, cmd: &Command) -> Result<String, String> {
        match cmd {
            Command::Force { set, push, until } => {
                let k = find_set(world, set)?;
                let (accel, how) = match *push {
                    Push::Accel(a) => (a, String::new()),
                    Push::Newton(f) => {
                        let m = sets::stats(&world.particles, k + 1)[k].mass;
                        if m <= 0.0 {
                            return Err(format!("set `{set}` holds no particle"));
                        }
                        (
                            (f.as_dvec3() / m).as_vec3(),
                            format!(" ({:?} N over {m:.4} kg)", f.to_array()),
                        )
                    }
                };
                if !accel.is_finite() || accel.length() > command::MAX_ACCEL {
                    return Err(format!(
                        "the acceleration {:?} m/s² exceeds {} m/s²",
                        accel.to_array(),
                        command::MAX_ACCEL
                    ));
                }
                let until = match *until {
                    Until::Stopped => None,
                    Until::For(d) => Some(world.time + d),
                    Until::At(t) => Some(t),
                };
                let bit = 1u64 << k;
                self.forces.retain(|f| f.bit != bit);
                let at = self.forces.partition_point(|f| f.bit < bit);
                self.forces.insert(
                    at,
                    TimedForce {
                        set: set.clone(),
                        bit,
                        accel,
                        until,
                    },
                );
                let end = until.map_or("until stopped".to_string(), |u| format!("until t = {u} s"));
                Ok(format!(
                    "force on `{set}`: {:?} m/s²{how} {end}",
                    accel.to_array()
                ))
            }
            Command::Stop { set: Some(set) } => {
                let bit = 1u64 << find_set(world, set)?;
                let before = self.forces.len();
                self.forces.retain(|f| f.bit != bit);
                if self.forces.len() == before {
                    return Err(format!("no force acts on `{set}`"));
                }
                Ok(format!("stopped the force on `{set}`"))
            }
            Command::Stop { set: None } => {
                let names: Vec<String> = self
                    .forces
                    .drain(..)
                    .map(|f| format!("`{}`", f.set))
                    .collect();
                if names.is_empty() {
                    Ok("no force was acting".into())
                } else {
                    Ok(format!("stopped the forces on {}", names.join(", ")))
                }
            }
            Command::Pause => {
                self.set_paused(true);
                Ok(format!(
                    "paused at step {}, t = {} s",
                    world.step, world.time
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
                Ok(format!("stepping {n} from step {}", world.step))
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
            Command::Select { name, region } => {
                if world.sets.iter().any(|s| s == name) {
                    return Err(format!("a set named `{name}` exists already"));
                }
                if world.sets.len() >= sets::MAX_SETS {
                    return Err(format!("a run has at most {} sets", sets::MAX_SETS));
                }
                if !sets::any_inside(&world.particles, region) {
                    return Err("the region holds no particle".into());
                }
                let bit = 1u64 << world.sets.len();
                let n = sets::select(&mut world.particles, region, bit);
                world.sets.push(name.clone());
                Ok(format!("set `{name}`: {n} particles"))
            }
            Command::List => Ok(self.list(world)),
            Command::Quit => {
                self.quit = true;
                Ok(format!(
                    "quitting at step {}, t = {} s",
                    world.step, world.time
                ))
            }
            Command::Help => Ok(command::HELP.into()),
        }
    }

    fn list(&self, world: &World) -> String {
        let st = sets::stats(&world.particles, world.sets.len());
        let sets: Vec<String> = world
            .sets
            .iter()
            .zip(&st)
            .map(|(n, s)| format!("{n} ({} particles, centre y = {:.4} m)", s.count, s.com.y))
            .collect();
        let forces: Vec<String> = self
            .forces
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
            world.step,
            world.time,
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
}

fn find_set(world: &World, name: &str) -> Result<usize, String> {
    world
        .sets
        .iter()
        .position(|s| s == name)
        .ok_or_else(|| format!("unknown set `{name}` (sets: {})", world.sets.join(", ")))
}

/// Drain the control channel at the top of a step: end expired forces, start the script's
/// commands that are due, apply every queued command, in that order.
pub fn drain(world: &mut World) {
    let mut c = std::mem::take(&mut world.control);
    let t = world.time;
    let mut ended = Vec::new();
    c.forces.retain(|f| {
        let on = f.active(t);
        if !on {
            ended.push(f.set.clone());
        }
        on
    });
    for set in ended {
        c.note(world, LogLevel::Info, format!("force on `{set}` ended"));
    }
    while c.script.front().is_some_and(|(start, _)| t >= *start) {
        let (_, command) = c.script.pop_front().expect("front");
        c.handle(
            world,
            Request {
                command,
                line: String::new(),
                source: Source::Script,
                reply: None,
            },
        );
    }
    while let Some(next) = c.inbox.as_ref().map(|inbox| inbox.rx.try_recv()) {
        match next {
            Ok(req) => c.handle(world, req),
            Err(TryRecvError::Empty) => break,
            Err(TryRecvError::Disconnected) => {
                c.sources_closed = true;
                break;
            }
        }
    }
    world.control = c;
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

/// Drain, then wait while paused (draining as commands arrive) until the run may step, quits,
/// or `stop` is raised. A paused run whose every live source has closed resumes, with a warning:
/// nothing could resume it otherwise.
pub fn gate(world: &mut World, stop: Option<&AtomicBool>) -> Gate {
    drain(world);
    loop {
        let c = &mut world.control;
        if c.quit {
            return Gate::Quit;
        }
        if !c.paused {
            return Gate::Step;
        }
        if c.step_credit > 0 {
            c.step_credit -= 1;
            return Gate::Step;
        }
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Gate::Interrupted;
        }
        let next = match (&c.inbox, c.sources_closed) {
            (Some(inbox), false) => inbox.rx.recv_timeout(Duration::from_millis(100)),
            _ => Err(RecvTimeoutError::Disconnected),
        };
        match next {
            Ok(req) => {
                let mut c = std::mem::take(&mut world.control);
                c.handle(world, req);
                world.control = c;
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                c.sources_closed = true;
                c.set_paused(false);
                let mut c = std::mem::take(&mut world.control);
                c.note(
                    world,
                    LogLevel::Warn,
                    "paused with no control source left open: resuming".into(),
                );
                world.control = c;
            }
        }
    }
}

/// Active forces as arrows for a frame: (set, centre of mass, acceleration).
pub fn arrows(world: &World) -> Vec<(String, [f32; 3], [f32; 3])> {
    let forces = world.control.forces();
    let Some(last) = forces.last() else {
        return Vec::new();
    };
    let st = sets::stats(&world.particles, last.bit.trailing_zeros() as usize + 1);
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
