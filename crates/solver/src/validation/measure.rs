//! Running one configuration of a study's scene and measuring it: the wall time spent stepping
//! (measurement excluded) and the error measures of its kind.

use std::time::{Duration, Instant};

use glam::DVec3;

use crate::gauge::Gauge;
use crate::metrics::sloshing::{Schedule, Sloshing};
use crate::metrics::surge_front;
use crate::scene::{GaugeSpec, Scene};
use crate::world::World;

use super::errors::{
    against_table, centreline_error, hydrostatic_error, rms_difference, rms_relative,
    PressureProfile,
};
use super::reference::References;
use super::Setting;

/// What a study measures, and for how long it runs.
#[derive(Clone, Debug)]
pub enum Kind {
    /// A tank at rest: settle for `settle` seconds, then average the pressure profile over
    /// `average` seconds and compare it with `ρ·g·depth`.
    Hydrostatic { settle: f64, average: f64 },
    /// The Martin & Moyce dam break: front `Z(T)` and residual height `H(τ)` at the tabulated
    /// points up to `until` seconds.
    DamBreak { until: f64 },
    /// The lid-driven cavity at Re = 100, run to `until` seconds, against Ghia et al.
    Cavity { until: f64 },
    /// A sloshing tank rung by the scene's timed force: its first two gauges (beside the left
    /// and the right end wall) every `sample` seconds from `fit_from` for `periods` periods of
    /// linear theory, the first mode fitted ([`crate::metrics::sloshing`]) and its period
    /// compared with linear theory's.
    StandingWave(Schedule),
    /// The scene's gauges every `gauge_every` seconds and the surface height on an
    /// `field_n × field_n` grid every `field_every` seconds, up to `until`, against the run
    /// with the `reference` settings.
    Drop {
        reference: Vec<Setting>,
        until: f64,
        gauge_every: f64,
        field_every: f64,
        field_n: usize,
    },
}

/// What one run measured.
#[derive(Clone, Debug)]
pub struct Measured {
    /// Error measures, name and value (dimensionless unless the name says otherwise).
    pub errors: Vec<(&'static str, f64)>,
    /// Wall time spent stepping, seconds.
    pub wall_seconds: f64,
    /// CPU time of the process (every thread) during the run, stepping and sampling, seconds:
    /// on a shared machine a steadier cost than wall time. NaN where it cannot be read.
    pub cpu_seconds: f64,
    /// Simulated time reached, seconds.
    pub sim_seconds: f64,
    pub steps: u64,
    /// Particles (fluid particles, or markers in `mac` mode).
    pub particles: usize,
}

impl Measured {
    fn new(world: &World, clock: &Clock) -> Self {
        Self {
            errors: Vec::new(),
            wall_seconds: clock.wall.as_secs_f64(),
            cpu_seconds: process_cpu_seconds() - clock.cpu_start,
            sim_seconds: world.time,
            steps: clock.steps,
            particles: world.len(),
        }
    }

    /// Wall seconds per simulated second.
    pub fn wall_per_sim_second(&self) -> f64 {
        self.wall_seconds / self.sim_seconds
    }

    /// The named error measure.
    pub fn error(&self, name: &str) -> Option<f64> {
        self.errors.iter().find(|e| e.0 == name).map(|e| e.1)
    }
}

/// User plus system CPU time of this process, all threads, seconds, from `/proc/self/stat`
/// (Linux; clock ticks of 10 ms). NaN where it cannot be read.
pub fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name (which may hold spaces) start at field 3; utime and stime
    // are fields 14 and 15.
    let Some((_, rest)) = stat.rsplit_once(')') else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |k: usize| f.get(k).and_then(|v| v.parse::<f64>().ok());
    match (tick(11), tick(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// Wall time and steps spent stepping, and the process's CPU time when the run started.
struct Clock {
    wall: Duration,
    steps: u64,
    cpu_start: f64,
}

impl Default for Clock {
    fn default() -> Self {
        Self {
            wall: Duration::ZERO,
            steps: 0,
            cpu_start: process_cpu_seconds(),
        }
    }
}

impl Clock {
    fn step(&mut self, world: &mut World) -> Result<(), String> {
        let t0 = Instant::now();
        world.step().map_err(|e| e.to_string())?;
        self.wall += t0.elapsed();
        self.steps += 1;
        Ok(())
    }

    /// Step until the world's time reaches `t`.
    fn advance(&mut self, world: &mut World, t: f64) -> Result<(), String> {
        while world.time < t - 1e-12 {
            self.step(world)?;
        }
        Ok(())
    }
}

fn build(scene: Scene) -> Result<World, String> {
    World::new(scene).map_err(|e| e.to_string())
}

/// `(E − E0)/E_pot,0`: the change of kinetic plus potential energy, relative to the initial
/// potential energy above the floor (`y = 0` in every bundled scene).
struct Energy {
    e0: f64,
    pe0: f64,
}

impl Energy {
    fn start(world: &World) -> Self {
        let pe0 = world.potential_energy();
        Self {
            e0: world.kinetic_energy() + pe0,
            pe0,
        }
    }
    fn change(&self, world: &World) -> f64 {
        (world.kinetic_energy() + world.potential_energy() - self.e0) / self.pe0.abs()
    }
}

/// Run `scene` and measure it as `kind` says; `baseline` is the reference run's trace for
/// [`Kind::Drop`]. A failed run (a blow-up, a scene the solver refuses) is the error's text.
pub fn measure(
    scene: Scene,
    kind: &Kind,
    refs: &References,
    baseline: Option<&DropTrace>,
) -> Result<Measured, String> {
    match kind {
        Kind::Hydrostatic { settle, average } => hydrostatic(scene, *settle, *average),
        Kind::DamBreak { until } => dam_break(scene, *until, refs),
        Kind::Cavity { until } => cavity(scene, *until, refs),
        Kind::StandingWave(schedule) => standing_wave(scene, schedule),
        Kind::Drop { .. } => {
            let base = baseline.ok_or("no reference run to compare with")?;
            let (mut m, trace) = drop_trace(scene, kind)?;
            m.errors.extend(trace.against(base));
            Ok(m)
        }
    }
}

fn hydrostatic(scene: Scene, settle: f64, average: f64) -> Result<Measured, String> {
    let mut w = build(scene)?;
    let mut clock = Clock::default();
    let energy = Energy::start(&w);
    clock.advance(&mut w, settle)?;
    let surface = *w
        .gauge_heights()
        .first()
        .ok_or("the hydrostatic study needs a gauge")?;
    let margin = w.kernel.support;
    let mut profile = PressureProfile::new(w.params.spacing as f64, surface as f64);
    while w.time < settle + average {
        for _ in 0..10 {
            clock.step(&mut w)?;
        }
        profile.sample(&w, surface, margin);
    }
    let g = w.gravity().map_or(0.0, |g| g.g.length()) as f64;
    let rho_g = w.tait.rho0 as f64 * g;
    let (l2, max) = hydrostatic_error(&profile.layers(10), rho_g, 2.0 * margin as f64);
    let mut m = Measured::new(&w, &clock);
    m.errors = vec![
        ("pressure_l2", l2),
        ("pressure_max", max),
        ("density_error", w.density_error().1),
        ("energy_change", energy.change(&w)),
    ];
    Ok(m)
}

fn dam_break(scene: Scene, until: f64, refs: &References) -> Result<Measured, String> {
    let mm = refs.martin_moyce().map_err(|e| format!("{e:#}"))?;
    let a = scene
        .spec
        .blocks
        .first()
        .and_then(|b| b.box_)
        .map(|b| (b.max[0] - b.min[0]) as f64)
        .ok_or("the dam-break study needs a box column as its first block")?;
    let mut w = build(scene)?;
    let g = w.gravity().map_or(0.0, |g| g.g.length()) as f64;
    let (front_scale, height_scale) = ((2.0 * g / a).sqrt(), (g / a).sqrt());
    // Sample after the first step (the front needs the neighbour grid) and just after each
    // tabulated time, so interpolation at a tabulated point uses a sample less than one step
    // after it.
    let mut times: Vec<f64> = mm
        .front
        .iter()
        .map(|p| p.0 / front_scale)
        .chain(mm.height.iter().map(|p| p.0 / height_scale))
        .filter(|&t| t <= until)
        .chain([0.0])
        .collect();
    times.sort_by(f64::total_cmp);
    let energy = Energy::start(&w);
    let mut clock = Clock::default();
    clock.step(&mut w)?;
    let (mut front, mut height) = (Vec::new(), Vec::new());
    for t in times {
        clock.advance(&mut w, t)?;
        front.push((w.time * front_scale, surge_front(&w) as f64 / a));
        let h = *w
            .gauge_heights()
            .first()
            .ok_or("the dam-break study needs a gauge at the back wall")?;
        height.push((w.time * height_scale, h as f64 / (2.0 * a)));
    }
    let mut m = Measured::new(&w, &clock);
    m.errors = vec![
        ("front_rms", rms_relative(&against_table(&front, &mm.front))),
        (
            "height_rms",
            rms_relative(&against_table(&height, &mm.height)),
        ),
        ("density_error", w.density_error().1),
        ("energy_change", energy.change(&w)),
    ];
    Ok(m)
}

fn cavity(scene: Scene, until: f64, refs: &References) -> Result<Measured, String> {
    let ghia = refs.ghia_re100().map_err(|e| format!("{e:#}"))?;
    let lid = scene.spec.mac.lid_velocity[0];
    let mut w = build(scene)?;
    let mut clock = Clock::default();
    clock.advance(&mut w, until)?;
    let grid = w.mac_grid().ok_or("the cavity study runs in mac mode")?;
    let (lo, hi) = grid.bounds();
    let side = hi.x - lo.x;
    let zmid = 0.5 * (lo.z + hi.z);
    let at = |x: f64, y: f64| grid.velocity_at(DVec3::new(lo.x + x * side, lo.y + y * side, zmid));
    let err = centreline_error(&ghia, |y| at(0.5, y).x, |x| at(x, 0.5).y, lid);
    let divergence = w.mac_stats().map_or(f64::NAN, |s| s.max_divergence);
    let mut m = Measured::new(&w, &clock);
    m.errors = vec![
        ("centreline_max", err.max),
        ("centreline_rms", err.rms),
        ("max_divergence", divergence),
    ];
    Ok(m)
}

fn standing_wave(scene: Scene, schedule: &Schedule) -> Result<Measured, String> {
    let c = scene.spec.container;
    let length = (c.max[0] - c.min[0]) as f64;
    let depth = scene
        .spec
        .blocks
        .first()
        .and_then(|b| b.box_)
        .map(|b| (b.max[1] - c.min[1]) as f64)
        .ok_or("the standing-wave study needs a box of water as its first block")?;
    let mut w = build(scene)?;
    let g = w.gravity().map_or(0.0, |g| g.g.length()) as f64;
    let mut clock = Clock::default();
    let ring =
        Sloshing::new(length, depth, g).ring(&mut w, schedule, |w, t| clock.advance(w, t))?;
    let mut m = Measured::new(&w, &clock);
    m.errors = vec![
        ("period_error", ring.period_error().abs()),
        ("period_shift", ring.period_error()),
        ("asymmetry", ring.relative_asymmetry()),
        ("density_error", w.density_error().1),
    ];
    Ok(m)
}

/// The surface of one drop run, sampled on a fixed schedule so that runs compare sample by
/// sample.
#[derive(Clone, Debug)]
pub struct DropTrace {
    /// The scene's gauge heights at every gauge sample, metres.
    pub gauges: Vec<f64>,
    /// The surface height on the field grid at every field sample, metres.
    pub field: Vec<f64>,
}

impl DropTrace {
    /// RMS differences of the gauges and of the height field from `base`, metres.
    pub fn against(&self, base: &DropTrace) -> [(&'static str, f64); 2] {
        let pairs = |a: &[f64], b: &[f64]| -> Vec<(f64, f64)> {
            a.iter().copied().zip(b.iter().copied()).collect()
        };
        [
            (
                "gauge_rms_m",
                rms_difference(&pairs(&self.gauges, &base.gauges)),
            ),
            (
                "surface_rms_m",
                rms_difference(&pairs(&self.field, &base.field)),
            ),
        ]
    }
}

/// Run a drop configuration, tracing its surface; its errors hold the conservation measures.
pub fn drop_trace(scene: Scene, kind: &Kind) -> Result<(Measured, DropTrace), String> {
    let Kind::Drop {
        until,
        gauge_every,
        field_every,
        field_n,
        ..
    } = kind
    else {
        return Err("not a drop study".into());
    };
    let mut w = build(scene)?;
    let c = w.walls.container;
    let field: Vec<Gauge> = (0..field_n * field_n)
        .map(|k| {
            let (i, j) = (k % field_n, k / field_n);
            let spec = GaugeSpec::at(
                format!("field_{i}_{j}"),
                c.min.x + (i as f32 + 0.5) / *field_n as f32 * (c.max.x - c.min.x),
                c.min.z + (j as f32 + 0.5) / *field_n as f32 * (c.max.z - c.min.z),
            );
            Gauge::new(&spec, &w.boundary, &w.gauge_frame())
        })
        .collect();
    let energy = Energy::start(&w);
    let mut clock = Clock::default();
    let mut trace = DropTrace {
        gauges: Vec::new(),
        field: Vec::new(),
    };
    let per_field = (field_every / gauge_every).round().max(1.0) as usize;
    let samples = (until / gauge_every).round() as usize;
    for k in 0..=samples {
        clock.advance(&mut w, k as f64 * gauge_every)?;
        trace
            .gauges
            .extend(w.gauge_heights().into_iter().map(|h| h as f64));
        if k % per_field == 0 {
            trace
                .field
                .extend(field.iter().map(|g| w.gauge_height(g) as f64));
        }
    }
    let mut m = Measured::new(&w, &clock);
    m.errors = vec![
        ("density_error", w.density_error().1),
        ("energy_change", energy.change(&w)),
    ];
    Ok((m, trace))
}
