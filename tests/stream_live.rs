//! Live outputs against the `rerun` CLI of the `rerun-sdk==0.36.3` Python package:
//! `--serve` accepts a viewer that connects late (it still gets the static scene and the
//! frames logged before it came), a viewer that goes away mid-run does not stop the run, and
//! `--connect` reaches a headless receiver (`rerun --save FILE`).
//!
//! The `rerun` executable is looked up on PATH (or `RERUN_BIN`); these tests fail with a clear
//! message when it is missing.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use macsph::stream::{
    self, decode_rrd_lenient, layout, testing, RrdSummary, StreamArgs, StreamPolicy,
};

const TIMEOUT: Duration = Duration::from_secs(30);

fn rerun_bin() -> PathBuf {
    if let Some(p) = std::env::var_os("RERUN_BIN") {
        return PathBuf::from(p);
    }
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("rerun"))
            .find(|p| p.is_file())
    });
    let Some(bin) = found else {
        panic!(
            "these tests need the `rerun` CLI on PATH: install it with \
             `pip install rerun-sdk==0.36.3` (or point RERUN_BIN at it)"
        );
    };
    let out = Command::new(&bin)
        .arg("--version")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", bin.display()));
    let version = String::from_utf8_lossy(&out.stdout);
    assert!(
        version.contains("0.36.3"),
        "{} is `{}`; these tests need rerun 0.36.3 (`pip install rerun-sdk==0.36.3`)",
        bin.display(),
        version.trim()
    );
    bin
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn wait_for_port(port: u16) {
    let addr = SocketAddr::from(([127, 0, 0, 1], port));
    let t = Instant::now();
    while t.elapsed() < TIMEOUT {
        if TcpStream::connect_timeout(&addr, Duration::from_millis(100)).is_ok() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("nothing listens on port {port} after {TIMEOUT:?}");
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-stream-live-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A `rerun` process in its own process group (the PATH entry may be a wrapper script that
/// starts the real binary as a child); the whole group is ended on drop.
struct Viewer {
    child: Child,
}

impl Viewer {
    fn start(args: &[&str], log: &Path) -> Self {
        let log = std::fs::File::create(log).unwrap();
        let child = Command::new(rerun_bin())
            .args(args)
            .env("RERUN_ANALYTICS", "0")
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .process_group(0)
            .spawn()
            .expect("cannot start rerun");
        Self { child }
    }

    fn kill(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            let group = format!("-{}", self.child.id());
            let _ = Command::new("kill").args(["-TERM", "--", &group]).status();
            let t = Instant::now();
            while t.elapsed() < Duration::from_secs(5) {
                if self.child.try_wait().ok().flatten().is_some() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            let _ = Command::new("kill").args(["-KILL", "--", &group]).status();
            let _ = self.child.wait();
        }
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Decodes `path` until `done` holds (the file is still being written) or the timeout.
fn wait_for_recording(path: &Path, done: impl Fn(&RrdSummary) -> bool) -> RrdSummary {
    let t = Instant::now();
    let mut last = None;
    while t.elapsed() < TIMEOUT {
        if let Ok(s) = decode_rrd_lenient(path) {
            if done(&s) {
                return s;
            }
            last = Some(s);
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    panic!(
        "{} did not get the expected data within {TIMEOUT:?}; last read: {:?}",
        path.display(),
        last.map(|s| s.paths().iter().map(|p| p.to_string()).collect::<Vec<_>>())
    );
}

fn frames_of(s: &RrdSummary, path: &str) -> usize {
    s.entity(path)
        .map_or(0, |e| e.frames(layout::TIMELINE_STEP))
}

#[test]
fn serve_feeds_a_late_viewer_and_survives_it_leaving() {
    let port = free_port();
    let args = StreamArgs {
        serve: Some(format!("127.0.0.1:{port}")),
        // Every frame, so the late viewer's count is exact.
        stream_policy: Some(StreamPolicy::Block),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    wait_for_port(port);
    // Frames before any viewer is there.
    for k in 0..5 {
        obs.frame(&testing::frame(k, 400)).unwrap();
    }
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let got = tmp("late-viewer.rrd");
    let own_port = free_port().to_string();
    let mut viewer = Viewer::start(
        &[
            "--save",
            got.to_str().unwrap(),
            "--bind",
            "127.0.0.1",
            "--port",
            &own_port,
            &url,
        ],
        &tmp("late-viewer.log"),
    );
    // The late viewer receives the static scene and the frames logged before it came.
    let s = wait_for_recording(&got, |s| {
        frames_of(s, "fluid/sph") >= 5 && s.entity("scene/file").is_some()
    });
    assert!(s.entity("scene/container").unwrap().has_static());
    assert!(
        s.entity("fluid").unwrap().has_static(),
        "the legend reaches a late viewer"
    );

    // The viewer goes away; the run carries on and finishes normally.
    viewer.kill();
    let t = Instant::now();
    for k in 5..40 {
        obs.frame(&testing::frame(k, 400)).unwrap();
    }
    obs.finish().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "took {:?}",
        t.elapsed()
    );
}

#[test]
fn serve_delivers_every_frame_to_a_viewer_that_stays() {
    let port = free_port();
    let args = StreamArgs {
        serve: Some(format!("{port}")),
        stream_policy: Some(StreamPolicy::Block),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    wait_for_port(port);
    let got = tmp("staying-viewer.rrd");
    let own_port = free_port().to_string();
    let mut viewer = Viewer::start(
        &[
            "--save",
            got.to_str().unwrap(),
            "--bind",
            "127.0.0.1",
            "--port",
            &own_port,
            &format!("rerun+http://127.0.0.1:{port}/proxy"),
        ],
        &tmp("staying-viewer.log"),
    );
    wait_for_recording(&got, |s| s.entity("scene/file").is_some());
    for k in 0..20 {
        obs.frame(&testing::frame(k, 400)).unwrap();
    }
    let t = Instant::now();
    obs.finish().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "took {:?}",
        t.elapsed()
    );
    // The server stops taking new viewers at the end of the run; a connected one keeps its
    // stream until the process exits, so the test reads its file as it is written.
    let s = wait_for_recording(&got, |s| {
        macsph_solver::particles::ParticleClass::ALL
            .iter()
            .all(|c| frames_of(s, &layout::class_path(*c)) == 20)
    });
    assert!(s.entity("metrics/dt").is_none(), "no metrics were sent");
    viewer.kill();
}

#[test]
fn connect_reaches_a_headless_receiver() {
    let port = free_port();
    let got = tmp("receiver.rrd");
    let _receiver = Viewer::start(
        &[
            "--save",
            got.to_str().unwrap(),
            "--bind",
            "127.0.0.1",
            "--port",
            &port.to_string(),
        ],
        &tmp("receiver.log"),
    );
    wait_for_port(port);
    let args = StreamArgs {
        connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")),
        stream_policy: Some(StreamPolicy::Block),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    let info = testing::run_info();
    obs.begin(&info).unwrap();
    for k in 0..15 {
        let f = testing::frame(k, 400);
        obs.metrics(&testing::metrics_row(f.step, f.time, &f))
            .unwrap();
        obs.frame(&f).unwrap();
    }
    obs.finish().unwrap();
    let s = wait_for_recording(&got, |s| {
        frames_of(s, "fluid/mac") == 15 && frames_of(s, "metrics/dt") == 15
    });
    assert_eq!(
        s.entity("scene/file").unwrap().texts(),
        vec![info.scene_text.as_str()]
    );
    assert!(
        s.blueprint_messages > 0,
        "the blueprint travels with the stream"
    );
}

#[test]
fn connect_to_nobody_never_blocks_the_run() {
    // Nothing listens on this port: the client keeps retrying, the run must not notice.
    let port = free_port();
    let args = StreamArgs {
        connect: Some(format!("rerun+http://127.0.0.1:{port}/proxy")),
        save: Some(tmp("with-absent-viewer.rrd")),
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    let t = Instant::now();
    for k in 0..30 {
        obs.frame(&testing::frame(k, 2000)).unwrap();
    }
    obs.finish().unwrap();
    assert!(
        t.elapsed() < Duration::from_secs(25),
        "took {:?}",
        t.elapsed()
    );
    // The file next to the absent viewer is complete.
    let s = stream::decode_rrd(tmp("with-absent-viewer.rrd")).unwrap();
    assert!(s.has_footer);
    assert_eq!(frames_of(&s, "fluid/sph"), 30);
}

#[test]
fn serve_refuses_a_port_in_use() {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    let err = stream::open(&StreamArgs {
        serve: Some(format!("127.0.0.1:{port}")),
        ..StreamArgs::default()
    })
    .err()
    .expect("a port in use is refused");
    assert!(format!("{err:#}").contains(&port.to_string()), "{err:#}");
}

/// By hand: `MACSPH_LOOK_SECS=120 cargo test --release --test stream_live -- --ignored
/// --nocapture serve_web_for_a_look`, then open the printed web-viewer URL in a browser.
#[test]
#[ignore = "by hand: serves the web viewer for a person (or a headless browser) to look at"]
fn serve_web_for_a_look() {
    let secs: u64 = std::env::var("MACSPH_LOOK_SECS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60);
    let web_port: u16 = std::env::var("MACSPH_LOOK_WEB_PORT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let args = StreamArgs {
        serve: Some(format!("127.0.0.1:{}", free_port())),
        serve_web: true,
        web_port,
        show_sets: true,
        stream_policy: Some(StreamPolicy::Block),
        linger: secs as f64,
        ..StreamArgs::default()
    };
    let mut obs = stream::open(&args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    for k in 0..50 {
        let f = testing::frame(k, 20_000);
        obs.metrics(&testing::metrics_row(f.step, f.time, &f))
            .unwrap();
        obs.frame(&f).unwrap();
    }
    obs.log(
        490,
        1.96,
        macsph_solver::observe::LogLevel::Info,
        "served for a look",
    );
    obs.finish().unwrap();
}
