//! Wave gauges: the free-surface height above a horizontal position `(x, z)`, from the liquid
//! fraction of the kernel's open part along the vertical line there,
//! `φ(y) = Σ_j (m_j/ρ0) W_j / (1 − Σ_b (ψ_b/ρ0) W_b)` over fluid particles `j` and wall
//! particles `b` around the point `g(y)`, sampled upwards from the floor in steps of `s/4`.
//! Two readings ([`GaugeReading`]):
//! - `wire` (the default), as a resistance or capacitance wire probe reads: the base (the floor,
//!   or the top of the highest solid under the liquid) plus the wetted length of the line above
//!   it, the length where `φ ≥ ½`. Where the flow splashes, a broken film on the floor still
//!   adds what it wets, so the reading does not flicker to zero under liquid standing above.
//! - `continuous` (a DualSPHysics-style gauge): the highest level up to which the liquid is
//!   continuous from the floor, or from a solid it rests on; the first crossing of `φ = ½`
//!   from below, interpolated between samples. In calm flow both read the same.
//!
//! Why the walls divide rather than add: added, a wall within `2h` of the gauge counts as liquid
//! all the way up, and the gauge beside a wall read the water too high (the dam break's back-wall
//! gauge read `H = 0.42` where the column had drained to 0.11). A point whose kernel is more than
//! three quarters wall lies inside a solid: the continuous reading counts it as filled (so a
//! gauge over a solid box reads the liquid on top of it), the wire reading as neither.
//! Each sample reads only the particles within `2h` of its height (the line's particles sorted
//! by height), so a gauge costs `O(n_line·log n_line + samples·n_slab)`.

use glam::{Vec3A, Vec4};
use rayon::prelude::*;

use crate::geometry::Aabb;
use crate::kernel::Kernel;
use crate::particles::Particles;
use crate::scene::{GaugeReading, GaugeSpec};
use crate::sph::boundary::Boundary;

/// What a gauge reads besides the particles, fixed for a run.
#[derive(Clone, Copy, Debug)]
pub struct GaugeFrame<'a> {
    pub kernel: &'a Kernel,
    /// Rest density `ρ0`, kg/m³.
    pub rho0: f32,
    /// The container: the gauge samples from its floor to its top.
    pub container: &'a Aabb,
    /// Particle spacing `s`, metres (the samples are `s/4` apart).
    pub spacing: f32,
}

#[derive(Clone, Debug)]
pub struct Gauge {
    pub name: String,
    pub x: f32,
    pub z: f32,
    pub reading: GaugeReading,
    /// Wall particles within `2h` of the gauge's vertical line: `(x, y, z, ψ)`.
    walls: Vec<Vec4>,
    /// The first sample over each solid the line passes through (above the floor's `2h`),
    /// bottom up, metres: where a run of liquid resting on a solid can start.
    solid_tops: Vec<f32>,
}

impl Gauge {
    /// The gauge `spec` over the walls of `boundary`, sampled as `frame` says.
    pub fn new(spec: &GaugeSpec, boundary: &Boundary, frame: &GaugeFrame) -> Self {
        let kernel = frame.kernel;
        let near = |p: &Vec4| (p.x - spec.x).powi(2) + (p.z - spec.z).powi(2) < kernel.support2;
        let walls = boundary
            .packed
            .iter()
            .filter(|p| near(p))
            .copied()
            .collect();
        let mut gauge = Self {
            name: spec.name.clone(),
            x: spec.x,
            z: spec.z,
            reading: spec.reading,
            walls,
            solid_tops: Vec::new(),
        };
        // The walls are static: where the line leaves a solid, found once, on the samples of
        // [`Gauge::height`].
        let (c, dy) = (frame.container, 0.25 * frame.spacing);
        let (mut y, mut inside) = (c.min.y, false);
        while y <= c.max.y {
            let solid =
                y > c.min.y + kernel.support && gauge.inside_solid(y, kernel, 1.0 / frame.rho0);
            if inside && !solid {
                gauge.solid_tops.push(y);
            }
            inside = solid;
            y += dy;
        }
        gauge
    }

    /// Surface height, metres (the floor's height when there is no liquid at the gauge), as the
    /// gauge's [`GaugeReading`] reads it.
    pub fn height(&self, p: &Particles, frame: &GaugeFrame) -> f32 {
        let k = frame.kernel;
        let (gx, gz) = (self.x, self.z);
        let inv_rho0 = 1.0 / frame.rho0;
        // Fluid particles carry `+m/ρ0`, wall particles `−ψ/ρ0`: one list, split by sign, sorted
        // by height, so that a sample reads only the slab `y ± 2h` of it.
        let mut near: Vec<Vec4> =
            p.x.par_iter()
                .zip(p.mass.par_iter())
                .with_min_len(4096)
                .filter(|(x, _)| (x.x - gx).powi(2) + (x.z - gz).powi(2) < k.support2)
                .map(|(x, &m)| x.extend(m * inv_rho0))
                .collect();
        near.extend(
            self.walls
                .iter()
                .map(|w| w.truncate().extend(-w.w * inv_rho0)),
        );
        near.sort_unstable_by(|a, b| a.y.total_cmp(&b.y));
        let c = frame.container;
        let dy = 0.25 * frame.spacing;
        let samples = Samples {
            near: &near,
            gx,
            gz,
            kernel: k,
        };
        match self.reading {
            GaugeReading::Wire => self.wetted(&samples, c.min.y, c.max.y, dy),
            GaugeReading::Continuous => self.continuous(&samples, c.min.y, c.max.y, dy),
        }
    }

    /// [`GaugeReading::Continuous`]: the top of the run of liquid that starts at the floor, or at
    /// the top of the last solid over the floor's run that liquid rests on.
    fn continuous(&self, samples: &Samples, floor: f32, top: f32, dy: f32) -> f32 {
        let mut window = Window::default();
        let mut phi = |y: f32| samples.phi(y, &mut window).unwrap_or(1.0);
        let mut surface = floor;
        let mut y = floor;
        while y <= top {
            let f = phi(y);
            if f >= 0.5 {
                let (mut y_prev, mut phi_prev) = (y, f);
                y += dy;
                loop {
                    if y > top {
                        return top;
                    }
                    let f = phi(y);
                    if f < 0.5 {
                        let t = (phi_prev - 0.5) / (phi_prev - f).max(1e-12);
                        surface = y_prev + t * (y - y_prev);
                        break;
                    }
                    (y_prev, phi_prev) = (y, f);
                    y += dy;
                }
            }
            // On from the first sample over the next solid above, if one is.
            match self.solid_tops.iter().find(|&&t| t > y) {
                Some(&t) => y = t,
                None => return surface,
            }
        }
        surface
    }

    /// [`GaugeReading::Wire`]: the base plus the wetted length of the line above it, the base
    /// being the floor, or the top of the highest solid under the highest wetted sample (a
    /// vessel's or a shelf's floor, as a probe mounted there would read). Between two samples
    /// on either side of `φ = ½` the wetted part is interpolated; samples inside a solid are
    /// not wetted.
    fn wetted(&self, samples: &Samples, floor: f32, top: f32, dy: f32) -> f32 {
        let mut window = Window::default();
        let (mut base, mut length) = (floor, 0.0f32);
        let mut tops = self.solid_tops.iter().peekable();
        let mut prev: Option<f32> = None;
        let mut y = floor;
        while y <= top {
            if tops.peek().is_some_and(|&&t| t <= y) {
                // The first sample over a solid: a new base, if liquid lies above it.
                let t = *tops.next().expect("peeked");
                let mut ahead = window;
                let found = self.wetted_from(samples, &mut ahead, t, top, dy);
                if found > 0.0 {
                    (base, length, prev) = (t - 0.5 * dy, 0.0, None);
                }
            }
            let f = samples.phi(y, &mut window);
            if let (Some(a), Some(b)) = (prev, f) {
                length += wet_part(a, b) * dy;
            }
            prev = f;
            y += dy;
        }
        base + length
    }

    /// The wetted length of the line from `from` to `top`, metres (no solid base taken).
    fn wetted_from(
        &self,
        samples: &Samples,
        window: &mut Window,
        from: f32,
        top: f32,
        dy: f32,
    ) -> f32 {
        let (mut length, mut prev, mut y) = (0.0f32, None, from);
        while y <= top {
            let f = samples.phi(y, window);
            if let (Some(a), Some(b)) = (prev, f) {
                length += wet_part(a, b) * dy;
            }
            prev = f;
            y += dy;
        }
        length
    }

    /// Whether the gauge's point at height `y` lies inside a solid: its kernel's open part
    /// (`1 − Σ_b (ψ_b/ρ0) W_b`) under [`OPEN`].
    fn inside_solid(&self, y: f32, k: &Kernel, inv_rho0: f32) -> bool {
        let g = Vec3A::new(self.x, y, self.z);
        let wall: f32 = (self.walls.iter())
            .map(|q| {
                let r2 = (g - Vec3A::from_vec4(*q)).length_squared();
                if r2 < k.support2 {
                    q.w * inv_rho0 * k.w(r2.sqrt())
                } else {
                    0.0
                }
            })
            .sum();
        1.0 - wall < OPEN
    }
}

/// The open part of the kernel under which a point counts as inside a solid.
const OPEN: f32 = 0.25;

/// The wetted share of the segment between two samples of liquid fraction `a` and `b`: whole
/// when both are at or above ½, none when both are below, else the part on the wet side of
/// the linear interpolation's crossing.
fn wet_part(a: f32, b: f32) -> f32 {
    match (a >= 0.5, b >= 0.5) {
        (true, true) => 1.0,
        (false, false) => 0.0,
        (true, false) => (a - 0.5) / (a - b).max(1e-12),
        (false, true) => (b - 0.5) / (b - a).max(1e-12),
    }
}

/// What a gauge samples: the particles near its line, sorted by height.
struct Samples<'a> {
    near: &'a [Vec4],
    gx: f32,
    gz: f32,
    kernel: &'a Kernel,
}

/// The range of [`Samples::near`] within `2h` of the last sample's height (samples rise).
#[derive(Clone, Copy, Default)]
struct Window {
    lo: usize,
    hi: usize,
}

impl Samples<'_> {
    /// The liquid fraction of the kernel's open part at height `y`, or `None` inside a solid
    /// (open part under [`OPEN`]). `y` must not fall below the last height asked through
    /// `window`.
    fn phi(&self, y: f32, window: &mut Window) -> Option<f32> {
        let k = self.kernel;
        while window.lo < self.near.len() && self.near[window.lo].y <= y - k.support {
            window.lo += 1;
        }
        window.hi = window.hi.max(window.lo);
        while window.hi < self.near.len() && self.near[window.hi].y < y + k.support {
            window.hi += 1;
        }
        let g = Vec3A::new(self.gx, y, self.gz);
        let (mut liquid, mut wall) = (0.0f32, 0.0f32);
        for q in &self.near[window.lo..window.hi] {
            let r2 = (g - Vec3A::from_vec4(*q)).length_squared();
            if r2 < k.support2 {
                let w = q.w * k.w(r2.sqrt());
                if w > 0.0 {
                    liquid += w;
                } else {
                    wall -= w;
                }
            }
        }
        let open = 1.0 - wall;
        (open >= OPEN).then(|| liquid / open)
    }
}
