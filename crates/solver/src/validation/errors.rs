//! Error measures against references: pure functions of sampled series and tables, so they can
//! be checked on synthetic inputs with known answers, plus the pressure-profile accumulator of
//! a tank at rest.

use crate::world::World;

use super::reference::Ghia;

/// Linear interpolation of a series `(t, value)` (ascending `t`) at `t`; `None` outside it.
pub fn interpolate(series: &[(f64, f64)], t: f64) -> Option<f64> {
    let k = series.partition_point(|p| p.0 < t);
    if k == series.len() {
        return None;
    }
    let (t1, v1) = series[k];
    if t1 == t {
        return Some(v1);
    }
    if k == 0 {
        return None;
    }
    let (t0, v0) = series[k - 1];
    Some(v0 + (v1 - v0) * (t - t0) / (t1 - t0))
}

/// `(model, reference)` at each tabulated point `(t, reference)` that the model series covers.
pub fn against_table(series: &[(f64, f64)], table: &[(f64, f64)]) -> Vec<(f64, f64)> {
    table
        .iter()
        .filter_map(|&(t, r)| interpolate(series, t).map(|m| (m, r)))
        .collect()
}

/// Root-mean-square relative error `sqrt(mean(((m − r)/r)²))` of `(model, reference)` pairs;
/// NaN for no pairs.
pub fn rms_relative(pairs: &[(f64, f64)]) -> f64 {
    let sum: f64 = pairs.iter().map(|(m, r)| ((m - r) / r).powi(2)).sum();
    (sum / pairs.len() as f64).sqrt()
}

/// Root-mean-square difference `sqrt(mean((m − r)²))`, in the pairs' unit; NaN for no pairs.
pub fn rms_difference(pairs: &[(f64, f64)]) -> f64 {
    let sum: f64 = pairs.iter().map(|(m, r)| (m - r).powi(2)).sum();
    (sum / pairs.len() as f64).sqrt()
}

/// Largest `|m − r|` of `(model, reference)` pairs; NaN for no pairs.
pub fn max_difference(pairs: &[(f64, f64)]) -> f64 {
    pairs
        .iter()
        .map(|(m, r)| (m - r).abs())
        .reduce(f64::max)
        .unwrap_or(f64::NAN)
}

/// One depth layer of a time-averaged pressure profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    /// Mean depth of the layer's samples below the surface, metres.
    pub depth: f64,
    /// Mean pressure, Pa.
    pub pressure: f64,
    /// Particle samples that fell in the layer.
    pub count: usize,
}

/// Relative L2 error `‖p − ρ·g·d‖₂ / ‖ρ·g·d‖₂` and largest relative error
/// `max |p − ρ·g·d| / (ρ·g·d)` of the layers deeper than `min_depth` (metres), against the
/// hydrostatic pressure with `rho_g = ρ·g` (Pa/m). NaN when no layer is deep enough.
pub fn hydrostatic_error(layers: &[Layer], rho_g: f64, min_depth: f64) -> (f64, f64) {
    let deep = layers.iter().filter(|l| l.depth > min_depth);
    let (mut num, mut den, mut max, mut n) = (0.0, 0.0, 0.0f64, 0);
    for l in deep {
        let expect = rho_g * l.depth;
        num += (l.pressure - expect).powi(2);
        den += expect.powi(2);
        max = max.max((l.pressure - expect).abs() / expect);
        n += 1;
    }
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    ((num / den).sqrt(), max)
}

/// The pressure profile of a tank at rest, averaged over samples: interior particles (further
/// than `margin` from the side walls and the floor, deeper than `margin`) binned by depth below
/// the surface in layers one spacing thick.
#[derive(Clone, Debug)]
pub struct PressureProfile {
    spacing: f64,
    sum_p: Vec<f64>,
    sum_d: Vec<f64>,
    count: Vec<usize>,
    /// Samples taken.
    pub samples: usize,
}

impl PressureProfile {
    /// Layers one `spacing` thick (metres) down to `max_depth` (metres).
    pub fn new(spacing: f64, max_depth: f64) -> Self {
        let n = (max_depth / spacing).ceil() as usize + 1;
        Self {
            spacing,
            sum_p: vec![0.0; n],
            sum_d: vec![0.0; n],
            count: vec![0; n],
            samples: 0,
        }
    }

    /// Add the world's interior particles, depths taken below `surface` (metres).
    pub fn sample(&mut self, world: &World, surface: f32, margin: f32) {
        let c = world.walls.container;
        self.samples += 1;
        for (x, p) in world.particles.x.iter().zip(&world.particles.p) {
            let depth = surface - x.y;
            let interior = depth > margin
                && x.y > c.min.y + margin
                && x.x > c.min.x + margin
                && x.x < c.max.x - margin;
            let k = (depth as f64 / self.spacing) as usize;
            if interior && k < self.count.len() {
                self.sum_p[k] += *p as f64;
                self.sum_d[k] += depth as f64;
                self.count[k] += 1;
            }
        }
    }

    /// The layers holding at least `min_per_sample` particles per sample on average.
    pub fn layers(&self, min_per_sample: usize) -> Vec<Layer> {
        (0..self.count.len())
            .filter(|&k| self.count[k] > 0 && self.count[k] >= min_per_sample * self.samples)
            .map(|k| Layer {
                depth: self.sum_d[k] / self.count[k] as f64,
                pressure: self.sum_p[k] / self.count[k] as f64,
                count: self.count[k],
            })
            .collect()
    }
}

/// Centreline velocity errors of a lid-driven cavity against Ghia et al., in units of the lid
/// speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentrelineError {
    /// Largest `|u − u_ref|` or `|v − v_ref|` over the reference points.
    pub max: f64,
    /// Root-mean-square of the same differences.
    pub rms: f64,
}

/// Compare `u(0.5, y)` (from `u_at(y)`) and `v(x, 0.5)` (from `v_at(x)`) with the reference
/// at its points, for a unit cavity; `lid` is the lid speed, m/s.
pub fn centreline_error(
    reference: &Ghia,
    u_at: impl Fn(f64) -> f64,
    v_at: impl Fn(f64) -> f64,
    lid: f64,
) -> CentrelineError {
    let pairs: Vec<(f64, f64)> = reference
        .u
        .iter()
        .map(|&(y, u)| (u_at(y) / lid, u))
        .chain(reference.v.iter().map(|&(x, v)| (v_at(x) / lid, v)))
        .collect();
    CentrelineError {
        max: max_difference(&pairs),
        rms: rms_difference(&pairs),
    }
}
