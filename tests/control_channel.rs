//! The console and the TCP port speak the script's commands with the script's effect, bitwise;
//! bad input is answered with an error and changes nothing; the port binds loopback by default;
//! clients that disconnect mid-line, send 1 MB without a newline or flood the queue do not
//! disturb the run; applied commands are in the recording.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::thread;
use std::time::Duration;

use macsph_solver::control::{self, tcp::ControlServer, Source};
use macsph_solver::metrics::MemoryMetrics;
use macsph_solver::run::{run, run_controlled, RunOptions};
use macsph_solver::world::World;

/// Two blocks in a pool, the left one the set the tests push.
fn scene() -> String {
    common::scene::pool_with_left()
}

const STEPS: u64 = 150;

/// The command's effect as a script: `left` pushed up at 30 m/s² for 0.02 s from t = 0.
const SCRIPT: &str =
    "[[force]]\nset = \"left\"\nacceleration = [0.0, 30.0, 0.0]\nstart = 0.0\nend = 0.02\n";
const COMMAND: &str = "force left 0 30 0 for 0.02";

/// Commands that must each be refused without changing anything.
const BAD: [&str; 14] = [
    "force nobody 0 1 0",
    "force left nan 0 0",
    "force left 0 inf 0",
    "force left 0 1e9 0",
    "force left 0 1",
    "force left 0 1 0 for -1",
    "set viscosity 5",
    "set gravity 1",
    "set wall_friction 0.1",
    "select left box 0 0 0 1 1 1",
    "select far box 5 5 5 6 6 6",
    "stop left",
    "fly away",
    "",
];

fn steps(n: u64) -> RunOptions {
    RunOptions {
        steps: Some(n),
        ..RunOptions::default()
    }
}

fn scripted() -> World {
    let mut w = common::world_from(&format!("{}\n{SCRIPT}", scene()));
    run(&mut w, &mut [], &steps(STEPS)).expect("scripted run");
    w
}

/// A paused live run on a thread; returns the port and the handle giving back the world.
fn live(paused: bool, n: u64) -> (ControlServer, thread::JoinHandle<(World, MemoryMetrics)>) {
    let mut w = common::world_from(&scene());
    let (remote, inbox) = control::channel();
    let server = ControlServer::bind(control::tcp::parse_addr("0").unwrap(), remote).unwrap();
    let mut c = control::Controller::new(Some(inbox));
    c.set_paused(paused);
    let h = thread::spawn(move || {
        let mut m = MemoryMetrics::default();
        run_controlled(&mut w, c, &mut [&mut m], &steps(n)).expect("live run");
        (w, m)
    });
    (server, h)
}

struct Client {
    out: TcpStream,
    replies: BufReader<TcpStream>,
}

impl Client {
    fn connect(server: &ControlServer) -> Client {
        let out = TcpStream::connect(server.local_addr()).unwrap();
        out.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        let replies = BufReader::new(out.try_clone().unwrap());
        Client { out, replies }
    }
    fn send(&mut self, bytes: &[u8]) {
        self.out.write_all(bytes).unwrap();
    }
    fn reply(&mut self) -> String {
        let mut l = String::new();
        self.replies.read_line(&mut l).unwrap();
        l.trim_end().to_string()
    }
    fn ask(&mut self, line: &str) -> String {
        self.send(format!("{line}\n").as_bytes());
        self.reply()
    }
}

#[test]
fn tcp_command_equals_the_script_and_bad_input_changes_nothing() {
    let expected = scripted();
    let (server, run) = live(true, STEPS);
    let mut c = Client::connect(&server);
    for bad in BAD {
        if bad.is_empty() {
            continue; // a blank line has no reply
        }
        let r = c.ask(bad);
        assert!(r.starts_with("error "), "`{bad}` → `{r}`");
    }
    let r = c.ask(COMMAND);
    assert!(r.starts_with("ok force on `left`"), "{r}");
    let r = c.ask("list");
    assert!(
        r.starts_with("ok step 0") && r.contains("left [0.0, 30.0, 0.0]"),
        "{r}"
    );
    assert!(c.ask("resume").starts_with("ok"));
    let (w, _) = run.join().unwrap();
    assert_eq!(w.step_count(), STEPS);
    assert_eq!(w.sets(), expected.sets(), "refused selections made no set");
    assert!(
        common::positions(&w) == common::positions(&expected),
        "the TCP command must push exactly as the script does"
    );
}

#[test]
fn console_command_equals_the_script_and_bad_input_is_answered() {
    let dir = std::env::temp_dir().join(format!("macsph-control-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (live_scene, script_scene) = (dir.join("live.toml"), dir.join("script.toml"));
    std::fs::write(&live_scene, scene()).unwrap();
    std::fs::write(&script_scene, format!("{}\n{SCRIPT}", scene())).unwrap();
    let bin = env!("CARGO_BIN_EXE_macsph");
    let csv = |name: &str| dir.join(name);
    let n = STEPS.to_string();

    let mut child = Command::new(bin)
        .args([
            "run",
            live_scene.to_str().unwrap(),
            "--console",
            "--paused",
            "--quiet",
        ])
        .args([
            "--steps",
            &n,
            "--metrics",
            csv("live.csv").to_str().unwrap(),
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = String::new();
    for bad in BAD {
        input += bad;
        input += "\n";
    }
    input += &format!("{COMMAND}\nhelp\nresume\n");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let replies: Vec<&str> = stdout.lines().collect();
    assert_eq!(
        replies.len(),
        BAD.len() - 1 + 3,
        "one reply per non-blank line:\n{stdout}"
    );
    for (bad, r) in BAD.iter().filter(|b| !b.is_empty()).zip(&replies) {
        assert!(r.starts_with("error "), "`{bad}` → `{r}`");
    }
    assert!(replies[BAD.len() - 1].starts_with("ok force on `left`"));
    assert!(replies[BAD.len()].starts_with("ok commands: force SET"));

    let status = Command::new(bin)
        .args([
            "run",
            script_scene.to_str().unwrap(),
            "--quiet",
            "--steps",
            &n,
        ])
        .args(["--metrics", csv("script.csv").to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let columns = |name: &str| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(csv(name)).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let keep: Vec<usize> = (0..head.len())
            .filter(|&k| {
                head[k].starts_with("set_") || head[k] == "time" || head[k] == "kinetic_energy"
            })
            .collect();
        assert_eq!(keep.len(), 6, "{head:?}");
        lines
            .map(|l| {
                let v: Vec<&str> = l.split(',').collect();
                keep.iter().map(|&k| v[k].to_string()).collect()
            })
            .collect()
    };
    let (a, b) = (columns("live.csv"), columns("script.csv"));
    assert_eq!(a.len(), STEPS as usize);
    assert!(a == b, "console and script runs differ");
}

#[test]
fn port_binds_loopback_unless_a_host_is_given() {
    for text in ["7070", ":7070"] {
        let a = control::tcp::parse_addr(text).unwrap();
        assert!(a.ip().is_loopback() && a.port() == 7070, "{text} → {a}");
    }
    assert_eq!(
        control::tcp::parse_addr("0.0.0.0:7070")
            .unwrap()
            .to_string(),
        "0.0.0.0:7070"
    );
    assert!(control::tcp::parse_addr("no such host:x").is_err());
    let (remote, _inbox) = control::channel();
    let s = ControlServer::bind(control::tcp::parse_addr("0").unwrap(), remote).unwrap();
    assert!(s.local_addr().ip().is_loopback());
}

#[test]
fn half_lines_megabyte_lines_and_floods_do_not_disturb_the_run() {
    let mut quiet = common::world_from(&scene());
    run(&mut quiet, &mut [], &steps(STEPS)).unwrap();

    let (server, run) = live(true, STEPS);
    // A client that disconnects mid-line sent no command.
    let mut half = Client::connect(&server);
    half.send(b"force left 0 1000 0");
    drop(half);
    // 1 MB without a newline: one error as soon as it passes the limit, then it is skipped.
    let mut big = Client::connect(&server);
    big.send(&vec![b'x'; 1 << 20]);
    let r = big.reply();
    assert!(r.starts_with("error line longer than 4096 bytes"), "{r}");
    // The same client, after its newline, is served again.
    assert!(big.ask("\nlist").starts_with("ok step 0"));
    drop(big);
    let mut c = Client::connect(&server);
    // Single steps while paused: exactly as many as asked.
    assert!(c.ask("step 3").starts_with("ok stepping 3"));
    let mut r = String::new();
    for _ in 0..100 {
        r = c.ask("list");
        if r.starts_with("ok step 3,") {
            break;
        }
        thread::sleep(Duration::from_millis(20));
    }
    assert!(
        r.starts_with("ok step 3, t = ") && r.contains("paused"),
        "{r}"
    );
    assert!(c.ask("resume").starts_with("ok resumed"));
    let (w, m) = run.join().unwrap();
    assert_eq!(m.rows.len() as u64, STEPS, "every step has its row");
    assert!(
        common::positions(&w) == common::positions(&quiet),
        "nothing was pushed"
    );
    // After the run, the port answers that it has ended.
    let r = c.ask("list");
    assert_eq!(r, "error the run has ended");
}

#[test]
fn a_full_queue_answers_busy_and_changes_nothing() {
    let (remote, inbox) = control::channel();
    // Nobody drains: fill every place, then one more.
    let waiting: Vec<_> = (0..control::QUEUE)
        .map(|_| {
            let r = remote.clone();
            thread::spawn(move || r.submit("pause", Source::Console))
        })
        .collect();
    for _ in 0..500 {
        if remote.queued() == control::QUEUE {
            break;
        }
        thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(remote.queued(), control::QUEUE);
    let busy = remote.submit("force left 0 1 0", Source::Console);
    assert!(busy.starts_with("error busy"), "{busy}");
    let mut w = common::world_from(&scene());
    let mut c = control::Controller::new(Some(inbox));
    c.drain(&mut w);
    for h in waiting {
        assert!(h.join().unwrap().starts_with("ok paused"));
    }
    assert!(
        w.forces().active().is_empty(),
        "the refused force was never queued"
    );
}

#[test]
fn applied_commands_and_forces_are_in_the_recording() {
    let path = std::env::temp_dir().join(format!("macsph-control-{}.rrd", std::process::id()));
    let mut w = common::world_from(&format!("{}\n{SCRIPT}\n[output]\nfps = 500\n", scene()));
    let args = macsph::stream::StreamArgs {
        save: Some(path.clone()),
        ..Default::default()
    };
    let mut rec = macsph::stream::open(&args).unwrap().expect("recorder");
    run(&mut w, &mut [rec.as_mut()], &steps(STEPS)).unwrap();
    let s = macsph::stream::decode_rrd(&path).unwrap();
    let texts = s.entity(macsph::stream::layout::LOG).expect("log").texts();
    assert!(
        texts.iter().any(|t| t.contains("[script] force on `left`")),
        "{texts:?}"
    );
    assert!(
        texts.iter().any(|t| t.contains("force on `left` ended")),
        "{texts:?}"
    );
    let forces = s
        .entity(macsph::stream::layout::FORCES)
        .expect("force arrows");
    assert!(!forces.rows.is_empty(), "{forces:?}");
}

#[test]
fn a_force_in_newtons_is_spread_over_the_set_mass() {
    let mut w = common::world_from(&scene());
    let (remote, inbox) = control::channel();
    let mut c = control::Controller::new(Some(inbox));
    let k = w.sets().iter().position(|s| s == "left").unwrap();
    let mass = macsph_solver::sets::stats(w.particles(), k + 1)[k].mass;
    let asker = thread::spawn(move || remote.submit("force left newton 0 12 0", Source::Console));
    while w.forces().active().is_empty() {
        c.drain(&mut w);
        thread::sleep(Duration::from_millis(5));
    }
    assert!(asker.join().unwrap().starts_with("ok force on `left`"));
    let a = w.forces().active()[0].accel;
    assert!(
        (a.y as f64 - 12.0 / mass).abs() < 1e-6 * (12.0 / mass),
        "{a} for {mass} kg"
    );
    assert_eq!(w.forces().active()[0].until, None, "until stopped");
}

#[test]
fn a_parameter_change_keeps_the_forces_acting() {
    let mut w = common::world_from(&format!("{}\n{SCRIPT}", scene()));
    let (remote, inbox) = control::channel();
    let mut c = control::Controller::new(Some(inbox));
    let asker = thread::spawn(move || remote.submit("set viscosity 0.05", Source::Console));
    while !asker.is_finished() {
        c.drain(&mut w);
        thread::sleep(Duration::from_millis(5));
    }
    assert!(asker.join().unwrap().starts_with("ok viscosity = 0.05"));
    assert!(w
        .plan()
        .stages
        .iter()
        .any(|s| s.stage == macsph_solver::stage::Stage::Forces));
    let k = w.sets().iter().position(|s| s == "left").unwrap();
    let y0 = macsph_solver::sets::stats(w.particles(), k + 1)[k].com.y;
    run(&mut w, &mut [], &steps(STEPS)).unwrap();
    let y1 = macsph_solver::sets::stats(w.particles(), k + 1)[k].com.y;
    // 30 m/s² (20 net) for 0.02 s, then coasting: well over a millimetre by step 150.
    assert!(y1 - y0 > 2e-3, "the pushed set rose {} m", y1 - y0);
}

#[test]
fn quit_ends_the_run_before_the_next_step() {
    let (server, run) = live(true, 100_000);
    let mut c = Client::connect(&server);
    assert!(c.ask("step 5").starts_with("ok stepping 5"));
    while !c.ask("list").starts_with("ok step 5,") {
        thread::sleep(Duration::from_millis(10));
    }
    assert!(c.ask("quit").starts_with("ok quitting at step 5"));
    let (w, m) = run.join().unwrap();
    assert_eq!((w.step_count(), m.rows.len()), (5, 5));
}

#[test]
fn a_live_command_comes_after_the_scripts_start_at_the_same_step() {
    let mut w = common::world_from(&format!("{}\n{SCRIPT}", scene()));
    let (remote, inbox) = control::channel();
    let mut c = control::Controller::new(Some(inbox));
    let asker = thread::spawn(move || remote.submit("stop left", Source::Console));
    while !asker.is_finished() {
        c.drain(&mut w);
        thread::sleep(Duration::from_millis(5));
    }
    let reply = asker.join().unwrap();
    assert!(
        reply.starts_with("ok stopped the force on `left`"),
        "the script's force had started before the live stop: {reply}"
    );
    assert!(w.forces().active().is_empty(), "{:?}", w.forces().active());
    let log: Vec<String> = c.take_log().into_iter().map(|l| l.text).collect();
    let events: Vec<String> = w.take_events().into_iter().map(|l| l.text).collect();
    assert!(
        events
            .iter()
            .any(|t| t.starts_with("[script] force on `left`")),
        "{events:?}"
    );
    assert!(
        log.iter()
            .any(|t| t.contains("stopped the force on `left`")),
        "{log:?}"
    );
}
