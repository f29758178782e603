//! The smoothing kernels, each with support radius `2h` and unit integral over space; `q = r/h`.
//!
//! - **Spiky** (the paper's eq. 7, Desbrun & Cani 1996):
//!   `W = 15 / (π (2h)³) · (1 − r/(2h))³`. Its gradient does not vanish at `r → 0`, so close
//!   particles keep repelling each other and do not cluster.
//! - **Wendland C2** (Wendland 1995; in SPH Dehnen & Aly 2012):
//!   `W = 21 / (16 π h³) · (1 − q/2)⁴ (2q + 1)`, with `∇W = −(105 / (16 π h⁵)) (1 − q/2)³ · x`.
//!   Positive definite, so no pairing instability, and smooth at `r = 0`.
//! - **Cubic spline** (Monaghan & Lattanzio 1985, M4):
//!   `W = 1/(π h³) · (1 − 1.5q² + 0.75q³)` for `q < 1`, `1/(π h³) · ¼(2 − q)³` for `q < 2`.
//!
//! The kernel is chosen per scene (`particles.kernel`). The spiky kernel's discrete gradient is
//! short on a lattice (0.944 of the true one at `h = 1.2 s`, 0.990 at `1.5 s`), which biases
//! every pressure force; the two bell-shaped kernels are within 2 % already at `1.2 s`.

use glam::Vec3;

/// The shape of the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// The paper's spiky kernel (eq. 7).
    #[default]
    Spiky,
    /// Wendland's C2 kernel.
    Wendland,
    /// The M4 cubic spline.
    CubicSpline,
}

impl Shape {
    /// The name a scene file uses.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Spiky => "spiky",
            Shape::Wendland => "wendland",
            Shape::CubicSpline => "cubic_spline",
        }
    }
}

/// A kernel with smoothing length `h` (support `2h`).
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub shape: Shape,
    /// Smoothing length `h`, metres.
    pub h: f32,
    /// Support radius `2h`.
    pub support: f32,
    /// `support²`, for cheap range tests.
    pub support2: f32,
    inv_h: f32,
    /// The normalisation: `15 / (π (2h)³)` (spiky), `21 / (16 π h³)` (Wendland),
    /// `1 / (π h³)` (cubic spline).
    w0: f32,
    /// The gradient's factor: `45 / (π (2h)⁴)` (spiky), `5·w0/h²` (Wendland), `w0/h²` (cubic).
    g0: f32,
}

impl Kernel {
    /// The paper's spiky kernel.
    pub fn new(h: f32) -> Self {
        Self::with_shape(Shape::Spiky, h)
    }

    pub fn with_shape(shape: Shape, h: f32) -> Self {
        let support = 2.0 * h;
        let pi = std::f32::consts::PI;
        let (w0, g0) = match shape {
            Shape::Spiky => (15.0 / (pi * support.powi(3)), 45.0 / (pi * support.powi(4))),
            Shape::Wendland => {
                let w0 = 21.0 / (16.0 * pi * h.powi(3));
                (w0, 5.0 * w0 / (h * h))
            }
            Shape::CubicSpline => {
                let w0 = 1.0 / (pi * h.powi(3));
                (w0, w0 / (h * h))
            }
        };
        Self {
            shape,
            h,
            support,
            support2: support * support,
            inv_h: 1.0 / h,
            w0,
            g0,
        }
    }

    /// `W(r)` for a distance `r ≥ 0`.
    #[inline(always)]
    pub fn w(&self, r: f32) -> f32 {
        if r >= self.support {
            return 0.0;
        }
        let q = r * self.inv_h;
        match self.shape {
            Shape::Spiky => {
                let t = 1.0 - 0.5 * q;
                self.w0 * t * t * t
            }
            Shape::Wendland => {
                let t = 1.0 - 0.5 * q;
                let t2 = t * t;
                self.w0 * t2 * t2 * (2.0 * q + 1.0)
            }
            Shape::CubicSpline => {
                if q < 1.0 {
                    self.w0 * (1.0 - q * q * (1.5 - 0.75 * q))
                } else {
                    let t = 2.0 - q;
                    self.w0 * 0.25 * t * t * t
                }
            }
        }
    }

    /// `W` at offset `d` (a vector).
    #[inline(always)]
    pub fn w_vec(&self, d: Vec3) -> f32 {
        self.w(d.length())
    }

    /// `∇_i W(x_i − x_j)` given `d = x_i − x_j` and `r = |d| > 0` (`r < 2h`).
    /// Points from `j` towards `i` scaled by `dW/dr < 0`, i.e. towards `j`.
    #[inline(always)]
    pub fn grad(&self, d: Vec3, r: f32) -> Vec3 {
        d * self.grad_factor(r)
    }

    /// The factor `f` with `∇W = f · d` (for `0 < r < 2h`), for hot loops.
    #[inline(always)]
    pub fn grad_factor(&self, r: f32) -> f32 {
        let q = r * self.inv_h;
        match self.shape {
            Shape::Spiky => {
                let t = 1.0 - 0.5 * q;
                -self.g0 * t * t / r
            }
            Shape::Wendland => {
                let t = 1.0 - 0.5 * q;
                -self.g0 * t * t * t
            }
            Shape::CubicSpline => {
                if q < 1.0 {
                    self.g0 * (2.25 * q - 3.0)
                } else {
                    let t = 2.0 - q;
                    -0.75 * self.g0 * t * t / q
                }
            }
        }
    }
}
