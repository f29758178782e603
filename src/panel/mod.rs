//! `--panel`: the animator's web page. One static page (HTML, JS and CSS compiled into the
//! binary, [`http`]) shows the run and turns the person's clicks into the control channel's
//! text commands, submitted through [`macsph_solver::control::Remote`] like the console's and the TCP
//! port's, so they are validated, answered and recorded the same way (`[panel ADDR] …`).
//!
//! # How the page learns the state
//! The simulation knows nothing of HTTP. Two things feed the page, both over one server-sent
//! event stream (`GET /events`), and both cost nothing while no page is open:
//! - the [`PanelObserver`], one of the run's observers, which wants no frames and no metrics:
//!   it passes on the run's static facts ([`macsph_solver::observe::RunInfo`]: container, sets) and
//!   every log line (applied and refused commands from any source, forces that end);
//! - a poller thread that, only while at least one page is connected, asks the run `list` a
//!   few times a second through the control channel (a question, never recorded) and turns the
//!   answer into a [`Status`]: step, time, paused, sets with counts and centre heights, forces
//!   and the declared parameters. It is answered between two steps, also while paused, so it is
//!   always true of the state the run is in.
//!
//! The [`Hub`] is what they share: the latest facts for a page that connects late, and one
//! bounded queue per open page (a page that cannot keep up is dropped, never waited for).

pub mod http;

use std::collections::VecDeque;
use std::fmt::Write;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use hyper::body::Bytes;

use macsph_solver::control::Param;
use macsph_solver::observe::{LogLevel, Observer, RunInfo};

/// Pages open at once; one more is refused with 429.
pub const MAX_PAGES: usize = 8;

/// Log lines kept for a page that connects late.
const LOG_KEPT: usize = 200;

/// Events waiting for one page before it is dropped as too slow.
const PAGE_QUEUE: usize = 256;

/// What the open pages share with the run: the latest facts and one queue per page.
#[derive(Debug, Default)]
pub struct Hub {
    state: Mutex<HubState>,
    pages: AtomicUsize,
}

#[derive(Debug, Default)]
struct HubState {
    /// The `config` event: the server's limits and where the web viewer is.
    config: Option<String>,
    /// The `info` event: static facts of the run.
    info: Option<String>,
    /// The latest `status` event.
    status: Option<String>,
    /// The latest `log` events, oldest first.
    log: VecDeque<String>,
    queues: Vec<tokio::sync::mpsc::Sender<Bytes>>,
}

impl Hub {
    pub fn new() -> Arc<Self> {
        Arc::new(Self::default())
    }

    /// Pages connected now.
    pub fn pages(&self) -> usize {
        self.pages.load(Ordering::SeqCst)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HubState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The latest status as JSON, if the run has answered once.
    pub fn status_json(&self) -> Option<String> {
        self.lock().status.clone()
    }

    /// Register a page: returns its queue, already holding the facts so far, or `None` when
    /// [`MAX_PAGES`] are open.
    fn open_page(self: &Arc<Self>) -> Option<PageQueue> {
        let n = self.pages.fetch_add(1, Ordering::SeqCst);
        if n >= MAX_PAGES {
            self.pages.fetch_sub(1, Ordering::SeqCst);
            return None;
        }
        let (tx, rx) = tokio::sync::mpsc::channel(PAGE_QUEUE);
        let mut st = self.lock();
        let first = st
            .config
            .iter()
            .map(|d| sse("config", d))
            .chain(st.info.iter().map(|d| sse("info", d)))
            .chain(st.log.iter().map(|d| sse("log", d)))
            .chain(st.status.iter().map(|d| sse("status", d)))
            .collect();
        st.queues.push(tx);
        Some(PageQueue {
            first,
            rx,
            hub: self.clone(),
        })
    }

    /// Send an event to every open page; a page whose queue is full or gone is dropped.
    fn publish(&self, event: &str, data: String) {
        let mut st = self.lock();
        if !st.queues.is_empty() {
            let bytes = sse(event, &data);
            st.queues.retain(|q| q.try_send(bytes.clone()).is_ok());
        }
        match event {
            "config" => st.config = Some(data),
            "info" => st.info = Some(data),
            "status" => st.status = Some(data),
            "log" => {
                if st.log.len() == LOG_KEPT {
                    st.log.pop_front();
                }
                st.log.push_back(data);
            }
            _ => {}
        }
    }
}

/// One page's events: what it missed, then what comes; dropping it closes the page's place.
struct PageQueue {
    first: VecDeque<Bytes>,
    rx: tokio::sync::mpsc::Receiver<Bytes>,
    hub: Arc<Hub>,
}

impl Drop for PageQueue {
    fn drop(&mut self) {
        self.hub.pages.fetch_sub(1, Ordering::SeqCst);
    }
}

/// One server-sent event.
fn sse(event: &str, data: &str) -> Bytes {
    // JSON text has no raw newline, so one `data:` line carries it.
    Bytes::from(format!("event: {event}\ndata: {data}\n\n"))
}

/// The observer side of the panel: static facts and log lines to the [`Hub`]. It asks for no
/// frames and no metrics, so it adds nothing to a step.
pub struct PanelObserver {
    hub: Arc<Hub>,
}

impl PanelObserver {
    pub fn new(hub: Arc<Hub>) -> Self {
        Self { hub }
    }
}

impl Observer for PanelObserver {
    fn begin(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        self.hub.publish("info", info_json(info));
        Ok(())
    }

    fn log(&mut self, step: u64, time: f64, level: LogLevel, text: &str) {
        let level = match level {
            LogLevel::Info => "info",
            LogLevel::Warn => "warn",
            LogLevel::Error => "error",
        };
        let mut j = String::new();
        let _ = write!(
            j,
            "{{\"step\":{step},\"time\":{},\"level\":\"{level}\",\"text\":{}}}",
            num(time),
            quote(text)
        );
        self.hub.publish("log", j);
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        self.hub.publish("ended", "{}".into());
        Ok(())
    }
}

fn info_json(info: &RunInfo) -> String {
    let c = info.container;
    let v = |a: glam::Vec3| format!("[{},{},{}]", num32(a.x), num32(a.y), num32(a.z));
    let sets: Vec<String> = info.sets.iter().map(|s| quote(s)).collect();
    let params: Vec<String> = Param::ALL
        .iter()
        .map(|p| {
            let (lo, lo_in, hi) = p.range();
            format!(
                "{{\"name\":\"{}\",\"field\":\"{}\",\"lo\":{},\"lo_included\":{lo_in},\"hi\":{}}}",
                p.name(),
                p.field(),
                num32(lo),
                num32(hi)
            )
        })
        .collect();
    format!(
        "{{\"scene\":{},\"mode\":{},\"container\":{{\"min\":{},\"max\":{}}},\"sets\":[{}],\"params\":[{}],\"max_accel\":{}}}",
        quote(&info.scene_name),
        quote(&info.mode),
        v(c.min),
        v(c.max),
        sets.join(","),
        params.join(","),
        num32(macsph_solver::control::command::MAX_ACCEL)
    )
}

/// A set as `list` reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct SetStatus {
    pub name: String,
    pub count: u64,
    /// Height of the centre of mass, m.
    pub centre_y: f64,
}

/// An active force as `list` reports it.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceStatus {
    pub set: String,
    /// m/s².
    pub accel: [f64; 3],
    /// `until stopped` or `until t = T s`.
    pub until: String,
}

/// The run's state, read from the answer to `list`.
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    pub step: u64,
    pub time: f64,
    pub paused: bool,
    pub sets: Vec<SetStatus>,
    pub forces: Vec<ForceStatus>,
    /// Every runtime parameter, with its value when the scene declares it.
    pub params: Vec<(String, Option<f64>)>,
}

impl Status {
    /// Read the reply to `list` (`ok step N, t = T s, running; sets: …; forces: …;
    /// parameters: …`); an error names the part that did not read.
    pub fn parse(reply: &str) -> Result<Status, String> {
        let body = reply
            .strip_prefix("ok ")
            .ok_or_else(|| format!("`list` was refused: {reply}"))?;
        let parts: Vec<&str> = split_top(body, "; ");
        let [head, sets, forces, params] = parts[..] else {
            return Err(format!("`list` answered in {} parts, not 4", parts.len()));
        };
        let bad = |what: &str, text: &str| format!("cannot read {what} from `{text}`");
        let h: Vec<&str> = head.split(", ").collect();
        let [step, time, state] = h[..] else {
            return Err(bad("the step, time and state", head));
        };
        let step = step
            .strip_prefix("step ")
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("the step", step))?;
        let time = time
            .strip_prefix("t = ")
            .and_then(|s| s.strip_suffix(" s"))
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| bad("the time", time))?;
        let paused = match state {
            "paused" => true,
            "running" => false,
            _ => return Err(bad("the state", state)),
        };
        let sets = sets
            .strip_prefix("sets: ")
            .ok_or_else(|| bad("sets", sets))?;
        let sets = split_top(sets, ", ")
            .into_iter()
            .filter(|s| !s.is_empty())
            .map(|s| {
                let (name, rest) = s.split_once(" (").ok_or_else(|| bad("a set", s))?;
                let (count, y) = rest
                    .strip_suffix(" m)")
                    .and_then(|r| r.split_once(" particles, centre y = "))
                    .ok_or_else(|| bad("a set", s))?;
                Ok(SetStatus {
                    name: name.to_string(),
                    count: count.parse().map_err(|_| bad("a set's count", s))?,
                    centre_y: y.parse().map_err(|_| bad("a set's centre", s))?,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let forces = forces
            .strip_prefix("forces: ")
            .ok_or_else(|| bad("forces", forces))?;
        let forces = if forces == "none" {
            Vec::new()
        } else {
            split_top(forces, ", ")
                .into_iter()
                .map(|f| {
                    let (set, rest) = f.split_once(" [").ok_or_else(|| bad("a force", f))?;
                    let (v, until) = rest
                        .split_once("] m/s² ")
                        .ok_or_else(|| bad("a force", f))?;
                    let a: Vec<f64> = v
                        .split(", ")
                        .map(|x| x.parse().map_err(|_| bad("a force", f)))
                        .collect::<Result<_, _>>()?;
                    let accel: [f64; 3] = a.try_into().map_err(|_| bad("a force", f))?;
                    Ok(ForceStatus {
                        set: set.to_string(),
                        accel,
                        until: until.to_string(),
                    })
                })
                .collect::<Result<Vec<_>, String>>()?
        };
        let params = params
            .strip_prefix("parameters: ")
            .ok_or_else(|| bad("parameters", params))?;
        let params = split_top(params, ", ")
            .into_iter()
            .map(|p| match p.split_once(" = ") {
                Some((n, v)) => v
                    .parse()
                    .map(|v| (n.to_string(), Some(v)))
                    .map_err(|_| bad("a parameter", p)),
                None => p
                    .strip_suffix(" (not declared)")
                    .map(|n| (n.to_string(), None))
                    .ok_or_else(|| bad("a parameter", p)),
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(Status {
            step,
            time,
            paused,
            sets,
            forces,
            params,
        })
    }

    /// The `status` event's JSON, with the measured steps per second.
    pub fn to_json(&self, steps_per_s: f64) -> String {
        let sets: Vec<String> = self
            .sets
            .iter()
            .map(|s| {
                format!(
                    "{{\"name\":{},\"count\":{},\"centre_y\":{}}}",
                    quote(&s.name),
                    s.count,
                    num(s.centre_y)
                )
            })
            .collect();
        let forces: Vec<String> = self
            .forces
            .iter()
            .map(|f| {
                format!(
                    "{{\"set\":{},\"accel\":[{},{},{}],\"until\":{}}}",
                    quote(&f.set),
                    num(f.accel[0]),
                    num(f.accel[1]),
                    num(f.accel[2]),
                    quote(&f.until)
                )
            })
            .collect();
        let params: Vec<String> = self
            .params
            .iter()
            .map(|(n, v)| {
                format!(
                    "{{\"name\":{},\"value\":{}}}",
                    quote(n),
                    v.map_or("null".into(), num)
                )
            })
            .collect();
        format!(
            "{{\"step\":{},\"time\":{},\"paused\":{},\"steps_per_s\":{},\"sets\":[{}],\"forces\":[{}],\"params\":[{}]}}",
            self.step,
            num(self.time),
            self.paused,
            num(steps_per_s),
            sets.join(","),
            forces.join(","),
            params.join(",")
        )
    }
}

/// Split at `sep` where no bracket or parenthesis is open.
fn split_top<'a>(s: &'a str, sep: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let (mut depth, mut start) = (0i32, 0usize);
    let mut i = 0;
    while i < s.len() {
        let rest = &s[i..];
        if depth == 0 && rest.starts_with(sep) {
            out.push(&s[start..i]);
            i += sep.len();
            start = i;
            continue;
        }
        let c = rest.chars().next().unwrap_or(' ');
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            _ => {}
        }
        i += c.len_utf8();
    }
    out.push(&s[start..]);
    out
}

/// A JSON number (non-finite numbers, which JSON lacks, as `null`).
fn num(x: impl Into<f64>) -> String {
    let x = x.into();
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

/// A JSON number from an `f32`, as short as reads back the same `f32`.
fn num32(x: f32) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

/// A JSON string.
fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_list_reply() {
        let r = "ok step 12, t = 0.0125 s, paused; sets: pool (2448 particles, centre y = 0.1 m), \
                 cube_a (216 particles, centre y = 0.18 m); forces: cube_a [0.0, 15.81, 0.0] m/s² \
                 until t = 0.2 s, pool [1.0, 0.0, -2.5] m/s² until stopped; parameters: viscosity \
                 = 0.02, wall_friction (not declared), cfl = 0.25, max_dt = 0.001";
        let s = Status::parse(r).unwrap();
        assert_eq!((s.step, s.time, s.paused), (12, 0.0125, true));
        assert_eq!(s.sets.len(), 2);
        assert_eq!(s.sets[1].name, "cube_a");
        assert_eq!((s.sets[1].count, s.sets[1].centre_y), (216, 0.18));
        assert_eq!(s.forces.len(), 2);
        assert_eq!(s.forces[0].accel, [0.0, 15.81, 0.0]);
        assert_eq!(s.forces[1].until, "until stopped");
        assert_eq!(s.params[1], ("wall_friction".to_string(), None));
        assert_eq!(s.params[3], ("max_dt".to_string(), Some(0.001)));
        let j = s.to_json(100.0);
        assert!(
            j.contains("\"paused\":true") && j.contains("\"value\":null"),
            "{j}"
        );
    }

    #[test]
    fn a_refused_or_strange_list_is_an_error() {
        assert!(Status::parse("error the run has ended").is_err());
        assert!(
            Status::parse("ok step x, t = 0 s, running; sets: ; forces: none; parameters: ")
                .is_err()
        );
    }

    #[test]
    fn quotes_json() {
        assert_eq!(quote("a\"b\\c\nd\u{1}"), "\"a\\\"b\\\\c\\nd\\u0001\"");
    }
}
