//! The panel's HTTP server, on the `hyper` and `tokio` that the rerun crate already builds
//! (HTTP/1.1 only, one small current-thread runtime on its own thread).
//!
//! | request | answer |
//! | --- | --- |
//! | `GET /`, `/panel.js`, `/panel.css` | the page, compiled into the binary |
//! | `GET /events` | server-sent events: `config`, `info`, `log`, `status`, `ended` |
//! | `GET /state` | the latest status as JSON (for scripts; the page uses `/events`) |
//! | `POST /command` | one command line as the body; the reply line as the answer: 200 for `ok …`, 422 for `error …` |
//!
//! # Limits
//! Every refusal is a 4xx with the reason as its text and changes nothing:
//! - a body over [`MAX_LINE`] bytes (413), headers over [`MAX_HEAD`] bytes (431, from hyper);
//! - more than one line, or no command (400);
//! - a head or a body slower than [`READ_TIMEOUT`] (closed, or 408);
//! - a `POST` without the `X-Macsph-Panel` header, which a page of another site cannot add
//!   without the browser asking first (403);
//! - a `Host` that does not name loopback while bound to loopback (403, against DNS
//!   rebinding);
//! - more than [`RATE`] commands a second on average, from all pages together (429);
//! - more than [`super::MAX_PAGES`] pages (429), more than [`MAX_CONNECTIONS`] connections at
//!   once (closed at once).

use std::convert::Infallible;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use http_body_util::{BodyExt, Limited};
use hyper::body::{Bytes, Frame, Incoming, SizeHint};
use hyper::header::{self, HeaderValue};
use hyper::{Method, Request, Response, StatusCode};

use super::{Hub, PageQueue, Status};
use macsph_solver::control::lines::MAX_LINE;
use macsph_solver::control::{Remote, Source};

/// Commands a second, on average; [`BURST`] may come at once.
pub const RATE: f64 = 20.0;
/// Commands accepted back to back before [`RATE`] applies.
pub const BURST: f64 = 20.0;
/// Connections served at once (pages, commands, files); one more is closed unanswered.
pub const MAX_CONNECTIONS: usize = 32;
/// The longest request head (request line and headers), bytes.
pub const MAX_HEAD: usize = 16 * 1024;
/// How long a request's head, or a command's body, may take to arrive.
pub const READ_TIMEOUT: Duration = Duration::from_secs(10);
/// How much of an oversized body is read before it is refused, bytes.
const DRAIN: usize = 64 * 1024;
/// How often the state is asked for while a page is open.
pub const STATUS_PERIOD: Duration = Duration::from_millis(250);

const PAGE: &str = include_str!("page/index.html");
const SCRIPT: &str = include_str!("page/panel.js");
const STYLE: &str = include_str!("page/panel.css");

/// The header a `POST` must carry (any value).
pub const PANEL_HEADER: &str = "x-macsph-panel";

/// Where the web viewer is, when `--serve-web` runs beside the panel.
#[derive(Clone, Copy, Debug)]
pub struct Viewer {
    pub web_port: u16,
    pub grpc_port: u16,
}

/// The listening panel; dropping it closes the port and stops its threads.
pub struct PanelServer {
    addr: SocketAddr,
    shutdown: Arc<AtomicBool>,
    stop_tx: Option<tokio::sync::oneshot::Sender<()>>,
    threads: Vec<JoinHandle<()>>,
}

struct Shared {
    remote: Remote,
    hub: Arc<Hub>,
    bucket: Mutex<Bucket>,
    /// Wakes the status poller after a command, so the page sees its effect at once.
    kick: Sender<()>,
    loopback: bool,
    connections: AtomicUsize,
}

/// A token bucket: [`BURST`] tokens, refilled at [`RATE`] a second.
struct Bucket {
    tokens: f64,
    last: Instant,
}

impl Bucket {
    fn take(&mut self) -> bool {
        let now = Instant::now();
        let dt = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * RATE).min(BURST);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

impl PanelServer {
    /// Listen on `addr`, submitting the page's commands through `remote`; the run's facts
    /// come from `hub` (fed by a [`super::PanelObserver`]).
    pub fn bind(
        addr: SocketAddr,
        remote: Remote,
        hub: Arc<Hub>,
        viewer: Option<Viewer>,
    ) -> std::io::Result<Self> {
        let listener = std::net::TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        let config = match viewer {
            Some(v) => format!(
                "{{\"viewer\":{{\"web_port\":{},\"grpc_port\":{}}},\"max_line\":{MAX_LINE},\"rate\":{RATE}}}",
                v.web_port, v.grpc_port
            ),
            None => format!("{{\"viewer\":null,\"max_line\":{MAX_LINE},\"rate\":{RATE}}}"),
        };
        hub.publish("config", config);
        let (kick, kicked) = crossbeam_channel::bounded(1);
        let shared = Arc::new(Shared {
            remote: remote.clone(),
            hub: hub.clone(),
            bucket: Mutex::new(Bucket {
                tokens: BURST,
                last: Instant::now(),
            }),
            kick,
            loopback: addr.ip().is_loopback(),
            connections: AtomicUsize::new(0),
        });
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel();
        let serve = std::thread::Builder::new()
            .name("panel-http".into())
            .spawn(move || {
                rt.block_on(async move {
                    match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => accept(l, shared, stop_rx).await,
                        Err(e) => eprintln!("panel: cannot listen: {e}"),
                    }
                });
                rt.shutdown_timeout(Duration::from_secs(1));
            })?;
        let shutdown = Arc::new(AtomicBool::new(false));
        let stop = shutdown.clone();
        let poll = std::thread::Builder::new()
            .name("panel-status".into())
            .spawn(move || poll_status(&remote, &hub, addr, &kicked, &stop))?;
        Ok(Self {
            addr,
            shutdown,
            stop_tx: Some(stop_tx),
            threads: vec![serve, poll],
        })
    }

    /// The address actually bound (port 0 picks a free one).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }
}

impl Drop for PanelServer {
    fn drop(&mut self) {
        self.shutdown.store(true, Ordering::SeqCst);
        if let Some(tx) = self.stop_tx.take() {
            let _ = tx.send(());
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// While a page is open, ask the run `list` every [`STATUS_PERIOD`] (or at once after a
/// command) and publish the answer.
fn poll_status(
    remote: &Remote,
    hub: &Hub,
    addr: SocketAddr,
    kicked: &Receiver<()>,
    shutdown: &AtomicBool,
) {
    let mut last: Option<(Instant, u64)> = None;
    let mut steps_per_s = 0.0;
    let mut last_error = String::new();
    while !shutdown.load(Ordering::SeqCst) {
        if hub.pages() == 0 || remote.ended() {
            last = None;
            std::thread::sleep(Duration::from_millis(50));
            continue;
        }
        let reply = remote.submit("list", Source::Panel(addr));
        match Status::parse(&reply) {
            Ok(s) => {
                let now = Instant::now();
                if let Some((t0, s0)) = last {
                    let dt = now.duration_since(t0).as_secs_f64();
                    if dt >= 0.2 {
                        steps_per_s = s.step.saturating_sub(s0) as f64 / dt;
                        last = Some((now, s.step));
                    }
                } else {
                    last = Some((now, s.step));
                }
                hub.publish("status", s.to_json(steps_per_s));
            }
            Err(_) if remote.ended() => {}
            // Said once, not four times a second.
            Err(e) if e == last_error => {}
            Err(e) => {
                hub.publish(
                    "log",
                    format!(
                        "{{\"step\":null,\"time\":null,\"level\":\"error\",\"text\":{}}}",
                        super::quote(&format!("panel: {e}"))
                    ),
                );
                last_error = e;
            }
        }
        let _ = kicked.recv_timeout(STATUS_PERIOD);
    }
}

async fn accept(
    listener: tokio::net::TcpListener,
    shared: Arc<Shared>,
    mut stop: tokio::sync::oneshot::Receiver<()>,
) {
    loop {
        let (stream, peer) = tokio::select! {
            _ = &mut stop => return,
            r = listener.accept() => match r {
                Ok(x) => x,
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
        };
        if shared.connections.fetch_add(1, Ordering::SeqCst) >= MAX_CONNECTIONS {
            shared.connections.fetch_sub(1, Ordering::SeqCst);
            drop(stream);
            continue;
        }
        let shared = shared.clone();
        tokio::spawn(async move {
            let service = hyper::service::service_fn({
                let shared = shared.clone();
                move |req| {
                    let shared = shared.clone();
                    async move { Ok::<_, Infallible>(handle(req, peer, &shared).await) }
                }
            });
            let _ = hyper::server::conn::http1::Builder::new()
                .timer(hyper_util::rt::TokioTimer::new())
                .header_read_timeout(READ_TIMEOUT)
                .max_buf_size(MAX_HEAD)
                .serve_connection(hyper_util::rt::TokioIo::new(stream), service)
                .await;
            shared.connections.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

/// A response body: a whole text, or a page's event stream.
enum Body {
    Full(Option<Bytes>),
    Events(PageQueue),
}

impl hyper::body::Body for Body {
    type Data = Bytes;
    type Error = Infallible;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Bytes>, Infallible>>> {
        match self.get_mut() {
            Body::Full(b) => Poll::Ready(b.take().map(|b| Ok(Frame::data(b)))),
            Body::Events(q) => {
                if let Some(b) = q.first.pop_front() {
                    return Poll::Ready(Some(Ok(Frame::data(b))));
                }
                q.rx.poll_recv(cx).map(|b| b.map(|b| Ok(Frame::data(b))))
            }
        }
    }

    fn is_end_stream(&self) -> bool {
        matches!(self, Body::Full(None))
    }

    fn size_hint(&self) -> SizeHint {
        match self {
            Body::Full(b) => SizeHint::with_exact(b.as_ref().map_or(0, |b| b.len() as u64)),
            Body::Events(_) => SizeHint::default(),
        }
    }
}

fn respond(status: StatusCode, kind: &'static str, body: impl Into<Bytes>) -> Response<Body> {
    let mut r = Response::new(Body::Full(Some(body.into())));
    *r.status_mut() = status;
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(kind));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    r
}

fn text(status: StatusCode, msg: impl Into<String>) -> Response<Body> {
    let mut m = msg.into();
    m.push('\n');
    respond(status, "text/plain; charset=utf-8", m)
}

/// Whether the `Host` header names this machine's loopback (or is absent, as from HTTP/1.0).
fn loopback_host(req: &Request<Incoming>) -> bool {
    let Some(host) = req.headers().get(header::HOST) else {
        return true;
    };
    let Ok(host) = host.to_str() else {
        return false;
    };
    let name = match host.rsplit_once(':') {
        Some((n, port)) if port.bytes().all(|b| b.is_ascii_digit()) => n,
        _ => host,
    };
    matches!(name, "localhost" | "[::1]") || name.starts_with("127.")
}

async fn handle(req: Request<Incoming>, peer: SocketAddr, shared: &Shared) -> Response<Body> {
    if shared.loopback && !loopback_host(&req) {
        return text(
            StatusCode::FORBIDDEN,
            "error the Host header does not name this machine's loopback: refused",
        );
    }
    let path = req.uri().path().to_string();
    match (req.method().clone(), path.as_str()) {
        (Method::GET, "/" | "/index.html") => {
            respond(StatusCode::OK, "text/html; charset=utf-8", PAGE)
        }
        (Method::GET, "/panel.js") => {
            respond(StatusCode::OK, "text/javascript; charset=utf-8", SCRIPT)
        }
        (Method::GET, "/panel.css") => respond(StatusCode::OK, "text/css; charset=utf-8", STYLE),
        (Method::GET, "/state") => match shared.hub.status_json() {
            Some(j) => respond(StatusCode::OK, "application/json", j),
            None => text(
                StatusCode::SERVICE_UNAVAILABLE,
                "error no state yet: it is asked for while a page is open",
            ),
        },
        (Method::GET, "/events") => match shared.hub.open_page() {
            Some(q) => {
                let _ = shared.kick.try_send(());
                let mut r = Response::new(Body::Events(q));
                let h = r.headers_mut();
                h.insert(
                    header::CONTENT_TYPE,
                    HeaderValue::from_static("text/event-stream"),
                );
                h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
                r
            }
            None => text(
                StatusCode::TOO_MANY_REQUESTS,
                format!(
                    "error too many pages: {} are open; close one first",
                    super::MAX_PAGES
                ),
            ),
        },
        (Method::POST, "/command") => command(req, peer, shared).await,
        (_, "/" | "/index.html" | "/panel.js" | "/panel.css" | "/state" | "/events") => text(
            StatusCode::METHOD_NOT_ALLOWED,
            format!("error {path} is read with GET"),
        ),
        (_, "/command") => text(
            StatusCode::METHOD_NOT_ALLOWED,
            "error /command takes a POST of one command line",
        ),
        _ => text(StatusCode::NOT_FOUND, format!("error no such page: {path}")),
    }
}

async fn command(req: Request<Incoming>, peer: SocketAddr, shared: &Shared) -> Response<Body> {
    if !req.headers().contains_key(PANEL_HEADER) {
        return text(
            StatusCode::FORBIDDEN,
            "error a command needs the X-Macsph-Panel header (refused: it could come from \
             another site's page)",
        );
    }
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let too_long = || {
        text(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("error a command is at most {MAX_LINE} bytes: nothing was changed"),
        )
    };
    if declared.is_some_and(|n| n > MAX_LINE as u64) {
        // Read (and drop) some of it first: closing on unread bytes would reset the
        // connection, and the client might lose the answer.
        let drain = Limited::new(req.into_body(), DRAIN).collect();
        let _ = tokio::time::timeout(READ_TIMEOUT, drain).await;
        return too_long();
    }
    let body = Limited::new(req.into_body(), MAX_LINE).collect();
    let body = match tokio::time::timeout(READ_TIMEOUT, body).await {
        Err(_) => {
            return text(
                StatusCode::REQUEST_TIMEOUT,
                format!(
                    "error the command did not arrive within {} s: nothing was changed",
                    READ_TIMEOUT.as_secs()
                ),
            )
        }
        Ok(Ok(b)) => b.to_bytes(),
        Ok(Err(e))
            if e.downcast_ref::<http_body_util::LengthLimitError>()
                .is_some() =>
        {
            return too_long()
        }
        Ok(Err(e)) => {
            return text(
                StatusCode::BAD_REQUEST,
                format!("error the request body could not be read: {e}"),
            )
        }
    };
    let Ok(line) = std::str::from_utf8(&body) else {
        return text(
            StatusCode::BAD_REQUEST,
            "error the command is not UTF-8 text: nothing was changed",
        );
    };
    let line = line.trim();
    if line.is_empty() {
        return text(
            StatusCode::BAD_REQUEST,
            "error no command in the request body",
        );
    }
    if line.contains(['\n', '\r']) {
        return text(
            StatusCode::BAD_REQUEST,
            "error one command per request: the body holds more than one line",
        );
    }
    let allowed = shared.bucket.lock().map(|mut b| b.take()).unwrap_or(false);
    if !allowed {
        return text(
            StatusCode::TOO_MANY_REQUESTS,
            format!(
                "error more than {RATE} commands a second from the panel: nothing was changed, \
                 send again later"
            ),
        );
    }
    let (remote, line) = (shared.remote.clone(), line.to_string());
    let reply = tokio::task::spawn_blocking(move || remote.submit(&line, Source::Panel(peer)))
        .await
        .unwrap_or_else(|_| "error the command was lost: nothing was changed".into());
    let _ = shared.kick.try_send(());
    let status = if reply.starts_with("ok") {
        StatusCode::OK
    } else {
        StatusCode::UNPROCESSABLE_ENTITY
    };
    text(status, reply)
}
