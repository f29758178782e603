//! The panel's HTTP API end to end on loopback: a force from the panel pushes a set exactly as
//! the same console command does, bit for bit, and is recorded with its source; refused and
//! malformed requests get a 4xx with a reason and change nothing; more pages than allowed and
//! more commands a second than allowed are refused; the page and its event stream are served.

mod common;

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use macsph::panel::http::{PanelServer, BURST};
use macsph::panel::{Hub, PanelObserver, MAX_PAGES};
use macsph_solver::control::{self, Source};
use macsph_solver::observe::{LogLevel, Observer};
use macsph_solver::run::{run_controlled, RunOptions};
use macsph_solver::world::World;

const STEPS: u64 = 120;
const COMMAND: &str = "force left 0 30 0 for 0.02";

/// Commands the run must refuse (422), each changing nothing.
const REFUSED: [&str; 8] = [
    "force nobody 0 1 0",
    "force left 0 1e9 0",
    "force left 0 1",
    "set viscosity 5",
    "set wall_friction 0.1",
    "select left box 0 0 0 1 1 1",
    "stop left",
    "fly away",
];

/// Keeps the run's log lines.
#[derive(Clone, Default)]
struct Logs(Arc<Mutex<Vec<String>>>);
impl Observer for Logs {
    fn log(&mut self, _step: u64, _time: f64, _level: LogLevel, text: &str) {
        self.0.lock().unwrap().push(text.to_string());
    }
}

struct Live {
    server: Option<PanelServer>,
    hub: Arc<Hub>,
    remote: control::Remote,
    logs: Logs,
    run: thread::JoinHandle<World>,
}

/// A paused run of `STEPS` steps with a panel on a free loopback port.
fn live() -> Live {
    let mut w = common::world_from(&common::scene::pool_with_left());
    let (remote, inbox) = control::channel();
    let hub = Hub::new();
    let server = PanelServer::bind(
        control::tcp::parse_addr("0").unwrap(),
        remote.clone(),
        hub.clone(),
        None,
    )
    .unwrap();
    let mut c = control::Controller::new(Some(inbox));
    c.set_paused(true);
    let logs = Logs::default();
    let (mut l, mut p) = (logs.clone(), PanelObserver::new(hub.clone()));
    let run = thread::spawn(move || {
        let opts = RunOptions {
            steps: Some(STEPS),
            ..RunOptions::default()
        };
        run_controlled(&mut w, c, &mut [&mut l, &mut p], &opts).expect("live run");
        w
    });
    Live {
        server: Some(server),
        hub,
        remote,
        logs,
        run,
    }
}

impl Live {
    fn addr(&self) -> SocketAddr {
        self.server.as_ref().unwrap().local_addr()
    }
    fn finish(mut self) -> (World, Vec<String>) {
        let w = self.run.join().unwrap();
        self.server.take();
        let logs = self.logs.0.lock().unwrap().clone();
        (w, logs)
    }
}

/// Send raw bytes, read the whole answer: (status, body).
fn raw(addr: SocketAddr, request: &[u8]) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    s.write_all(request).unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out).to_string();
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status line in `{text}`"));
    let body = text.split_once("\r\n\r\n").map_or("", |b| b.1).to_string();
    (status, body)
}

fn post(addr: SocketAddr, body: &[u8]) -> (u16, String) {
    let mut r = format!(
        "POST /command HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Macsph-Panel: 1\r\nContent-Type: \
         text/plain\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    )
    .into_bytes();
    r.extend_from_slice(body);
    raw(addr, &r)
}

fn get(addr: SocketAddr, path: &str) -> (u16, String) {
    raw(
        addr,
        format!("GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").as_bytes(),
    )
}

/// An open event stream: reads until `needle` has arrived.
struct Page(TcpStream, String);
impl Page {
    fn open(addr: SocketAddr) -> Page {
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        s.write_all(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            .unwrap();
        Page(s, String::new())
    }
    fn until(&mut self, needle: &str) -> &str {
        let mut buf = [0u8; 4096];
        while !self.1.contains(needle) {
            let n = self.0.read(&mut buf).unwrap();
            assert!(n > 0, "the stream ended before `{needle}`:\n{}", self.1);
            self.1.push_str(&String::from_utf8_lossy(&buf[..n]));
        }
        &self.1
    }
}

#[test]
fn a_panel_force_equals_the_console_command_bit_for_bit() {
    // The same command from the console (through the same channel, as console::spawn does).
    let console = live();
    let r = console.remote.submit(COMMAND, Source::Console);
    assert!(r.starts_with("ok force on `left`"), "{r}");
    assert!(console
        .remote
        .submit("resume", Source::Console)
        .starts_with("ok"));
    let (expected, _) = console.finish();

    let panel = live();
    let addr = panel.addr();
    for bad in REFUSED {
        let (status, body) = post(addr, bad.as_bytes());
        assert_eq!(status, 422, "`{bad}` → {status} {body}");
        assert!(body.starts_with("error "), "`{bad}` → `{body}`");
    }
    let (status, body) = post(addr, COMMAND.as_bytes());
    assert_eq!(status, 200, "{body}");
    assert!(body.starts_with("ok force on `left`"), "{body}");
    let (status, body) = post(addr, b"list");
    assert!(
        status == 200 && body.starts_with("ok step 0") && body.contains("left [0.0, 30.0, 0.0]"),
        "{status} {body}"
    );
    assert_eq!(post(addr, b"resume").0, 200);
    let (w, logs) = panel.finish();
    assert_eq!(w.step_count(), STEPS);
    assert_eq!(w.sets(), expected.sets(), "refused selections made no set");
    assert!(
        common::positions(&w) == common::positions(&expected),
        "the panel's command must push exactly as the console's does"
    );
    let source = "[panel 127.0.0.1:";
    assert!(
        logs.iter()
            .any(|l| l.starts_with(source) && l.contains("force on `left`")),
        "the force is recorded with its source: {logs:?}"
    );
    assert!(
        logs.iter()
            .any(|l| l.starts_with(source) && l.contains("refused `force nobody 0 1 0`")),
        "refusals are recorded with their source: {logs:?}"
    );
}

#[test]
fn bad_requests_get_a_reason_and_change_nothing() {
    let untouched = live();
    assert!(untouched
        .remote
        .submit("resume", Source::Console)
        .starts_with("ok"));
    let (expected, _) = untouched.finish();

    let panel = live();
    let addr = panel.addr();
    let long = vec![b'a'; 5000];
    let cases: Vec<(Vec<u8>, u16, &str)> = vec![
        (post_bytes(&long, true, "127.0.0.1"), 413, "at most 4096 bytes"),
        (post_bytes(b"pause\nresume", true, "127.0.0.1"), 400, "one command per request"),
        (post_bytes(b"\xff\xfe", true, "127.0.0.1"), 400, "not UTF-8"),
        (post_bytes(b"   ", true, "127.0.0.1"), 400, "no command"),
        (post_bytes(b"resume", false, "127.0.0.1"), 403, "X-Macsph-Panel"),
        (post_bytes(b"resume", true, "example.com"), 403, "Host"),
        (
            b"GET /command HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".to_vec(),
            405,
            "POST",
        ),
        (
            b"POST /events HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
                .to_vec(),
            405,
            "GET",
        ),
        (
            b"GET /secrets HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".to_vec(),
            404,
            "no such page",
        ),
    ];
    for (request, want, reason) in &cases {
        let (status, body) = raw(addr, request);
        assert_eq!(status, *want, "{body}");
        assert!(
            body.contains(reason),
            "{want}: `{body}` should say `{reason}`"
        );
    }
    // Headers past the limit: hyper answers 431 before any of it reaches the run.
    let mut big = b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: ".to_vec();
    big.extend(vec![b'b'; 20_000]);
    big.extend_from_slice(b"\r\nConnection: close\r\n\r\n");
    assert_eq!(raw(addr, &big).0, 431);
    // Nothing of that reached the run: still at step 0, paused, with no force.
    let (_, list) = post(addr, b"list");
    assert!(
        list.starts_with("ok step 0, t = 0 s, paused") && list.contains("forces: none"),
        "{list}"
    );
    assert_eq!(post(addr, b"resume").0, 200);
    let (w, logs) = panel.finish();
    assert!(
        common::positions(&w) == common::positions(&expected),
        "bad requests changed the run"
    );
    assert!(
        logs.iter().filter(|l| l.starts_with("[panel ")).count() == 1,
        "only `resume` reached the run: {logs:?}"
    );
}

fn post_bytes(body: &[u8], header: bool, host: &str) -> Vec<u8> {
    let mut r = format!(
        "POST /command HTTP/1.1\r\nHost: {host}\r\n{}Content-Length: {}\r\nConnection: close\r\n\r\n",
        if header { "X-Macsph-Panel: 1\r\n" } else { "" },
        body.len()
    )
    .into_bytes();
    r.extend_from_slice(body);
    r
}

#[test]
fn pages_see_the_run_and_too_many_pages_or_commands_are_refused() {
    let panel = live();
    let addr = panel.addr();
    let (status, page) = get(addr, "/");
    assert!(
        status == 200 && page.contains("<script src=\"/panel.js\">"),
        "{page}"
    );
    let (status, js) = get(addr, "/panel.js");
    assert!(status == 200 && js.contains("new EventSource(\"/events\")"));
    assert_eq!(get(addr, "/panel.css").0, 200);

    let mut pages: Vec<Page> = (0..MAX_PAGES).map(|_| Page::open(addr)).collect();
    let first = pages[0].until("event: status").to_string();
    assert!(first.starts_with("HTTP/1.1 200"), "{first}");
    assert!(first.contains("\"sets\":[\"pool\",\"left\"]"), "{first}");
    assert!(first.contains("\"paused\":true"), "{first}");
    for p in &mut pages {
        p.until("event: info");
    }
    let (status, body) = get(addr, "/events");
    assert_eq!(status, 429, "{body}");
    assert!(body.contains("too many pages"), "{body}");

    // A closed page frees its place (noticed at the next event, a fraction of a second).
    drop(pages.pop());
    for _ in 0..200 {
        if panel.hub.pages() < MAX_PAGES {
            break;
        }
        thread::sleep(Duration::from_millis(25));
    }
    assert!(
        panel.hub.pages() < MAX_PAGES,
        "the closed page still counts"
    );
    let mut again = Page::open(addr);
    assert!(again.until("event: info").starts_with("HTTP/1.1 200"));

    // The command rate: the burst passes, then commands are refused until tokens come back.
    let n = 5 * BURST as usize;
    let answers: Vec<(u16, String)> = (0..n).map(|_| post(addr, b"list")).collect();
    let ok = answers.iter().filter(|a| a.0 == 200).count();
    let limited: Vec<&(u16, String)> = answers.iter().filter(|a| a.0 == 429).collect();
    assert_eq!(ok + limited.len(), n, "{answers:?}");
    assert!(ok >= BURST as usize, "the burst passes: {ok} of {n}");
    assert!(
        !limited.is_empty(),
        "{n} commands at once were all accepted"
    );
    assert!(limited.iter().all(|a| a.1.contains("commands a second")));

    // Commands from another source show on the pages, with their source.
    assert!(panel
        .remote
        .submit("resume", Source::Console)
        .starts_with("ok"));
    again.until("[console] resumed");
    drop(pages);
    drop(again);
    let (w, _) = panel.finish();
    assert_eq!(w.step_count(), STEPS);
}

#[test]
fn the_command_line_binds_loopback_and_warns_elsewhere() {
    let bin = env!("CARGO_BIN_EXE_macsph");
    let dir = std::env::temp_dir().join(format!("macsph-panel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("pool.toml");
    std::fs::write(&scene, common::scene::pool_with_left()).unwrap();
    let run = |panel: &str| {
        Command::new(bin)
            .args([
                "run",
                scene.to_str().unwrap(),
                "--steps",
                "1",
                "--quiet",
                panel,
            ])
            .output()
            .unwrap()
    };
    let out = run("--panel=0");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("panel: http://127.0.0.1:"), "{err}");
    assert!(!err.contains("beyond this machine"), "{err}");

    let out = run("--panel=0.0.0.0:0");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: the panel listens on 0.0.0.0:"),
        "{err}"
    );

    let out = run("--panel=no-such-host-:x");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("--panel") && err.contains("no-such-host-:x"),
        "{err}"
    );
}
