//! Wave gauges: the free-surface height above a horizontal position `(x, z)`, as the
//! highest level up to which the liquid is continuous from the floor or from a solid it rests on
//! (a DualSPHysics-style gauge). The liquid fraction of the kernel's open part,
//! `φ(y) = Σ_j (m_j/ρ0) W_j / (1 − Σ_b (ψ_b/ρ0) W_b)` over fluid particles `j` and wall
//! particles `b` around the point `g(y)`, is sampled upwards from the floor in steps of `s/4`;
//! the height is where φ first falls below ½, interpolated between samples; where a solid
//! stands over the floor's run (a vessel, a shelf over dry ground), the scan goes on from its
//! top, and the last run found is the surface. Why the walls
//! divide rather than add: added, a wall within `2h` of the gauge counts as liquid all the way
//! up, and the gauge beside a wall read the water too high (the dam break's back-wall gauge read
//! `H = 0.42` where the column had drained to 0.11).

use glam::{Vec3A, Vec4};
use rayon::prelude::*;

use crate::geometry::Aabb;
use crate::kernel::Kernel;
use crate::particles::Particles;
use crate::scene::GaugeSpec;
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

    /// Surface height, metres (the floor's height when there is no liquid at the gauge).
    pub fn height(&self, p: &Particles, frame: &GaugeFrame) -> f32 {
        let k = frame.kernel;
        let (gx, gz) = (self.x, self.z);
        let inv_rho0 = 1.0 / frame.rho0;
        // Fluid particles carry `+m/ρ0`, wall particles `−ψ/ρ0`: one list, split by sign.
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
        let c = frame.container;
        let floor = c.min.y;
        // The liquid fraction at height `y`.
        let phi = |y: f32| -> f32 {
            let g = Vec3A::new(gx, y, gz);
            let (mut liquid, mut wall) = (0.0f32, 0.0f32);
            for q in &near {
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
            // A point whose kernel is mostly wall lies inside a solid (`OPEN`): it counts as
            // filled, so that a gauge over a solid box reads the liquid on top of it.
            let open = 1.0 - wall;
            if open < OPEN {
                1.0
            } else {
                liquid / open
            }
        };
        let dy = 0.25 * frame.spacing;
        // From the floor, and again from the top of every solid over the floor's run (a vessel
        // or a shelf standing over dry ground): the top of the last run that starts there.
        let mut surface = floor;
        let mut y = floor;
        while y <= c.max.y {
            let f = phi(y);
            if f >= 0.5 {
                let (mut y_prev, mut phi_prev) = (y, f);
                y += dy;
                loop {
                    if y > c.max.y {
                        return c.max.y;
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
                Some(&top) => y = top,
                None => return surface,
            }
        }
        surface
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
