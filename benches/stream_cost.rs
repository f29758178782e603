//! What recording costs at the paper's scale (~71k particles): the simulation thread's share
//! (the snapshot copy and hand-over), the recorder's throughput, the `.rrd` bytes per frame and
//! per particle, and the slow-down of a CPU-bound stand-in for the simulation when a frame is
//! saved every few hundred milliseconds, with the per-point data (`--point-details`, on by
//! default) and without; and what the MAC grid's slice (`--mac-slice`, on by default) adds:
//! taking it from the grid, handing it over, recording it. `cargo bench --bench stream_cost`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use glam::{DVec3, Vec3};
use macsph::stream::{self, testing, StreamArgs, StreamPolicy, Switch};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{MacGrid, MacParams};
use macsph_solver::observe::{Frame, NoopObserver, Observer};
use macsph_solver::run;
use rayon::prelude::*;

const N: usize = 71_000;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("macsph-stream-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Jittered positions (a lattice compresses unrealistically well).
fn realistic_frames(count: u64) -> Vec<Frame> {
    (0..count)
        .map(|k| {
            let mut f = testing::frame(k, N);
            let mut s = 0x9e37_79b9_u32.wrapping_mul(k as u32 + 1);
            let mut rnd = || {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s as f32 / u32::MAX as f32 - 0.5) * 1e-3
            };
            for (p, v) in f.positions.iter_mut().zip(&mut f.velocities) {
                for c in 0..3 {
                    p[c] += rnd();
                    v[c] += 100.0 * rnd();
                }
            }
            f
        })
        .collect()
}

/// `args` saving to `name` with the recorder never in the way of the simulation thread
/// (drop-oldest, a deep queue): what `frame()` costs is then the copy and the hand-over only.
fn never_waiting(name: &str, args: StreamArgs) -> StreamArgs {
    StreamArgs {
        save: Some(tmp(name)),
        stream_policy: Some(StreamPolicy::DropOldest),
        stream_queue: 64,
        ..args
    }
}

struct Run {
    wall: Duration,
    frame_calls: Duration,
    worst_call: Duration,
    bytes: u64,
}

fn save_run(args: &StreamArgs, frames: &[Frame]) -> Run {
    let mut obs = stream::open(args).unwrap().unwrap();
    obs.begin(&testing::run_info()).unwrap();
    let t = Instant::now();
    let mut calls = Duration::ZERO;
    let mut worst = Duration::ZERO;
    for f in frames {
        let c = Instant::now();
        obs.frame(f).unwrap();
        let d = c.elapsed();
        calls += d;
        worst = worst.max(d);
    }
    obs.finish().unwrap();
    let wall = t.elapsed();
    let bytes = args
        .save
        .as_ref()
        .map_or(0, |p| std::fs::metadata(p).unwrap().len());
    Run {
        wall,
        frame_calls: calls,
        worst_call: worst,
        bytes,
    }
}

fn recording_71k_particles() {
    let frames = realistic_frames(24);
    let nf = frames.len() as f64;

    // The simulation thread's share.
    for details in [Switch::On, Switch::Off] {
        let copy = save_run(
            &never_waiting(
                "copy.rrd",
                StreamArgs {
                    point_details: details,
                    ..StreamArgs::default()
                },
            ),
            &frames,
        );
        let per_call_ms = copy.frame_calls.as_secs_f64() * 1e3 / nf;
        println!(
            "point details {details:?}: sim-thread cost of frame(): {per_call_ms:.2} ms a frame on \
             average, worst {:.2} ms",
            copy.worst_call.as_secs_f64() * 1e3
        );
    }

    // Recorder throughput and file size, block policy (every frame written).
    for (label, arrows, details) in [
        ("with arrows (≤20k), point details", Switch::On, Switch::On),
        (
            "with arrows (≤20k), no point details",
            Switch::On,
            Switch::Off,
        ),
        ("without arrows, point details", Switch::Off, Switch::On),
        ("without arrows, no point details", Switch::Off, Switch::Off),
    ] {
        let path = tmp(&format!("size-{arrows:?}-{details:?}.rrd"));
        let r = save_run(
            &StreamArgs {
                save: Some(path.clone()),
                arrows,
                point_details: details,
                ..StreamArgs::default()
            },
            &frames,
        );
        let fps = nf / r.wall.as_secs_f64();
        let per_frame = r.bytes as f64 / nf;
        println!(
            "{label}: {fps:.1} frames/s = {:.1} M points/s end to end; {:.0} kB a frame, {:.2} \
             bytes a particle",
            fps * N as f64 / 1e6,
            per_frame / 1e3,
            per_frame / N as f64
        );
        let s = stream::decode_rrd(&path).unwrap();
        assert_eq!(s.entity("fluid/sph").unwrap().frames("step"), frames.len());
        assert!(per_frame / (N as f64) < 60.0, "{per_frame} bytes a frame");
    }
}

/// A CPU-bound stand-in for a step, on every core.
fn busy_step(buf: &mut [f32]) -> f32 {
    buf.par_iter_mut()
        .map(|x| {
            let mut y = *x;
            for _ in 0..16 {
                y = (y * 1.000_1 + 0.5).sin();
            }
            *x = y;
            y
        })
        .sum()
}

fn simulate(obs: &mut dyn Observer, frames: &[Frame], steps_per_frame: usize) -> Duration {
    let mut buf = vec![0.5f32; 1 << 18];
    obs.begin(&testing::run_info()).unwrap();
    let t = Instant::now();
    let mut sink = 0.0;
    for f in frames {
        for _ in 0..steps_per_frame {
            sink += busy_step(&mut buf);
        }
        obs.frame(f).unwrap();
    }
    obs.finish().unwrap();
    assert!(sink.is_finite());
    t.elapsed()
}

fn busy_simulation_with_and_without_sinks() {
    let frames = realistic_frames(12);
    // Calibrate: about 250 ms of work between frames.
    let mut buf = vec![0.5f32; 1 << 18];
    let t = Instant::now();
    for _ in 0..5 {
        busy_step(&mut buf);
    }
    let step = t.elapsed() / 5;
    let steps = ((0.25 / step.as_secs_f64()).ceil() as usize).max(1);

    let base = simulate(&mut NoopObserver, &frames, steps);
    let mut saving = stream::open(&StreamArgs {
        save: Some(tmp("busy.rrd")),
        ..StreamArgs::default()
    })
    .unwrap()
    .unwrap();
    let saved = simulate(saving.as_mut(), &frames, steps);
    let mut bare = stream::open(&StreamArgs {
        save: Some(tmp("busy-bare.rrd")),
        point_details: Switch::Off,
        ..StreamArgs::default()
    })
    .unwrap()
    .unwrap();
    let saved_bare = simulate(bare.as_mut(), &frames, steps);
    let mut serving = stream::open(&StreamArgs {
        serve: Some(format!(
            "127.0.0.1:{}",
            std::net::TcpListener::bind("127.0.0.1:0")
                .unwrap()
                .local_addr()
                .unwrap()
                .port()
        )),
        ..StreamArgs::default()
    })
    .unwrap()
    .unwrap();
    let served = simulate(serving.as_mut(), &frames, steps);
    let slow = |d: Duration| 100.0 * (d.as_secs_f64() / base.as_secs_f64() - 1.0);
    println!(
        "{} frames of 71k particles, one every {:.0} ms of work: no sink {:.2} s, --save {:.2} s \
         ({:+.1} %; {:.2} s, {:+.1} % with --point-details off), --serve {:.2} s ({:+.1} %)",
        frames.len(),
        steps as f64 * step.as_secs_f64() * 1e3,
        base.as_secs_f64(),
        saved.as_secs_f64(),
        slow(saved),
        saved_bare.as_secs_f64(),
        slow(saved_bare),
        served.as_secs_f64(),
        slow(served)
    );
}

/// The median of `reps` timings of `f`, ms.
fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let c = Instant::now();
            f();
            c.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// The slice's cost: taking it from a grid (the simulation thread, once a frame: the mid-plane
/// and a pass over every cell for the largest divergence), and what it adds to the frames of
/// 71k particles handed over and recorded.
fn mac_grid_slice() {
    for dims in [[20, 9, 20], [64, 64, 64], [128, 128, 128]] {
        let h = 0.025;
        let size = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) * h as f32;
        let mut g = MacGrid::new(
            Aabb::new(Vec3::ZERO, size),
            &MacParams {
                cell_size: Some(h),
                ..MacParams::default()
            },
            1e-6,
        )
        .unwrap();
        g.set_velocity_field(|x| DVec3::new((7.0 * x.y).sin(), (5.0 * x.z).cos(), x.x));
        let mut cells = 0;
        let ms = median_ms(21, || {
            cells = std::hint::black_box(run::grid_slice(&g, 1000.0))
                .centres
                .len();
        });
        println!(
            "grid slice of a {}×{}×{} grid ({cells} cells in the plane): {ms:.3} ms to take",
            dims[0], dims[1], dims[2]
        );
    }

    let plain = realistic_frames(24);
    for (nx, ny) in [(20, 9), (128, 128)] {
        let slice = testing::grid_slice(nx, ny, 0.5 / nx as f32);
        let with: Vec<Frame> = plain
            .iter()
            .map(|f| Frame {
                grid: Some(slice.clone()),
                ..f.clone()
            })
            .collect();
        let nf = with.len() as f64;
        // Rounds alternate without and with, so a change of load hits both; medians.
        const ROUNDS: usize = 5;
        let mut calls = [[0.0; ROUNDS]; 2];
        let mut fps = [[0.0; ROUNDS]; 2];
        let mut kb = [0.0; 2];
        for r in 0..ROUNDS {
            for (w, frames, on) in [(0, &plain, Switch::Off), (1, &with, Switch::On)] {
                let args = StreamArgs {
                    mac_slice: on,
                    ..StreamArgs::default()
                };
                let copy = save_run(&never_waiting("slice-copy.rrd", args.clone()), frames);
                let saved = save_run(
                    &StreamArgs {
                        save: Some(tmp("slice.rrd")),
                        ..args
                    },
                    frames,
                );
                calls[w][r] = copy.frame_calls.as_secs_f64() * 1e3 / nf;
                fps[w][r] = nf / saved.wall.as_secs_f64();
                kb[w] = saved.bytes as f64 / nf / 1e3;
            }
        }
        let median = |mut v: [f64; ROUNDS]| {
            v.sort_by(f64::total_cmp);
            v[ROUNDS / 2]
        };
        println!(
            "71k particles + a {nx}×{ny} slice ({ROUNDS} rounds, medians): frame() {:.2} ms without, \
             {:.2} ms with; recorded {:.1} frames/s without, {:.1} with; {:.0} kB a frame \
             without, {:.0} with",
            median(calls[0]),
            median(calls[1]),
            median(fps[0]),
            median(fps[1]),
            kb[0],
            kb[1]
        );
    }
}

fn main() {
    recording_71k_particles();
    busy_simulation_with_and_without_sinks();
    mac_grid_slice();
}
