//! What `--panel` costs the simulation: the same scene stepped with no live control, with the
//! control channel live (as `--control` or `--console` leave it), with the control channel and
//! a panel listening but no page open, and with one page open (reading its event stream, so the
//! panel asks the run `list` four times a second). The variants run in turns, one round of
//! each after the other, starting each round with the next variant, so they see the same machine
//! load; each round sets its variant up (binding the panel, opening the page) outside the
//! timing and tears it down after, so no panel's threads are alive during another variant's
//! steps. Reported: the median time a step per variant, and the median over rounds of each
//! variant's step time over the live control channel's in the same round (the panel's own cost).
//!
//! `cargo bench --bench panel_cost [-- SCENE ROUNDS STEPS]` (defaults `scenes/cubes_coarse.toml`,
//! 21 rounds of 40 steps, after 20 warm-up steps).

mod shared;
use shared::{median, Args};

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use macsph::panel::http::PanelServer;
use macsph::panel::{Hub, PanelObserver};
use macsph_solver::control;
use macsph_solver::observe::Observer;
use macsph_solver::run::{run, run_controlled, RunOptions};
use macsph_solver::scene::Scene;
use macsph_solver::world::World;

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Bare,
    Control,
    PanelNoPage,
    PanelOnePage,
}

const KINDS: [(Kind, &str); 4] = [
    (Kind::Bare, "no live control"),
    (Kind::Control, "control channel live"),
    (Kind::PanelNoPage, "control + panel, no page open"),
    (Kind::PanelOnePage, "control + panel, one page open"),
];

/// A page: reads the event stream on its own thread until told to stop.
struct Page {
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<usize>,
}

impl Page {
    fn open(server: &PanelServer, hub: &Hub) -> Page {
        let mut s = TcpStream::connect(server.local_addr()).unwrap();
        s.write_all(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            .unwrap();
        s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::spawn(move || {
            let (mut buf, mut total) = ([0u8; 8192], 0);
            while !flag.load(Ordering::SeqCst) {
                if let Ok(n) = s.read(&mut buf) {
                    total += n;
                }
            }
            total
        });
        while hub.pages() == 0 {
            std::thread::sleep(Duration::from_millis(5));
        }
        Page { stop, thread }
    }
    fn close(self) -> usize {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.join().unwrap()
    }
}

/// `steps` steps of `world` set up as `kind`; ms a step, and the event bytes a page read.
fn round(world: &mut World, kind: Kind, steps: u64) -> (f64, usize) {
    let opts = RunOptions {
        steps: Some(steps),
        ..RunOptions::default()
    };
    let (remote, inbox) = control::channel();
    let controller = if kind == Kind::Bare {
        control::Controller::default()
    } else {
        control::Controller::new(Some(inbox))
    };
    let hub = Hub::new();
    let server = matches!(kind, Kind::PanelNoPage | Kind::PanelOnePage).then(|| {
        PanelServer::bind(
            control::tcp::parse_addr("0").unwrap(),
            remote.clone(),
            hub.clone(),
            None,
        )
        .unwrap()
    });
    let page = match (&server, kind) {
        (Some(s), Kind::PanelOnePage) => Some(Page::open(s, &hub)),
        _ => None,
    };
    let mut observer = PanelObserver::new(hub.clone());
    let mut observers: Vec<&mut dyn Observer> = Vec::new();
    if server.is_some() {
        observers.push(&mut observer);
    }
    let t = Instant::now();
    run_controlled(world, controller, &mut observers, &opts).unwrap();
    let ms = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
    let read = page.map_or(0, Page::close);
    drop(server);
    (ms, read)
}

fn main() {
    let args = Args::from_env("panel_cost -- [SCENE] [ROUNDS] [STEPS]", &[], &[]);
    let scene = args.at(0, "a scene file", "scenes/cubes_coarse.toml".to_string());
    let rounds: usize = args.at(1, "a count of rounds", 21);
    let steps: u64 = args.at(2, "a count of steps", 40);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(&scene);
    let base = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut worlds: Vec<World> = KINDS
        .iter()
        .map(|_| World::new(base.clone()).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    for w in &mut worlds {
        run(
            w,
            &mut [],
            &RunOptions {
                steps: Some(20),
                ..RunOptions::default()
            },
        )
        .unwrap();
    }
    println!(
        "panel_cost: {scene}, {} particles, {rounds} rounds of {steps} steps, {} threads",
        worlds[0].len(),
        rayon::current_num_threads()
    );
    let mut ms = vec![Vec::new(); KINDS.len()];
    let mut page_bytes = 0;
    for r in 0..rounds {
        let mut this = vec![0.0; KINDS.len()];
        for k in 0..KINDS.len() {
            let v = (r + k) % KINDS.len();
            let (t, read) = round(&mut worlds[v], KINDS[v].0, steps);
            this[v] = t;
            page_bytes += read;
        }
        for (v, t) in this.into_iter().enumerate() {
            ms[v].push(t);
        }
    }
    let control = 1;
    println!("| variant | median ms a step | paired ratio to the live control channel |");
    println!("|---|---|---|");
    for (v, (_, name)) in KINDS.iter().enumerate() {
        let ratios: Vec<f64> = ms[v].iter().zip(&ms[control]).map(|(a, b)| a / b).collect();
        println!(
            "| {name} | {:.3} | {:.3} |",
            median(&ms[v]),
            median(&ratios)
        );
    }
    println!(
        "(the open pages read {page_bytes} bytes of events in all; the steps are the same in \
         every variant)"
    );
}
