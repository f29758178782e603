//! The smoothing kernel of the paper (eq. 7): Desbrun & Cani's "spiky" shape with support
//! radius `2h`,
//!
//! `W(r) = 15 / (π (2h)³) · (1 − r/(2h))³` for `r ≤ 2h`, else 0.
//!
//! Its integral over space is 1 and its gradient does not vanish at `r → 0`, so close
//! particles keep repelling each other and do not cluster.

use glam::Vec3;

/// Spiky kernel with smoothing length `h` (support `2h`).
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    /// Smoothing length `h`, metres.
    pub h: f32,
    /// Support radius `2h`.
    pub support: f32,
    /// `support²`, for cheap range tests.
    pub support2: f32,
    inv_support: f32,
    /// `15 / (π (2h)³)`.
    w0: f32,
    /// `45 / (π (2h)⁴)`: magnitude factor of `dW/dr`.
    g0: f32,
}

impl Kernel {
    pub fn new(h: f32) -> Self {
        let support = 2.0 * h;
        let pi = std::f32::consts::PI;
        Self {
            h,
            support,
            support2: support * support,
            inv_support: 1.0 / support,
            w0: 15.0 / (pi * support.powi(3)),
            g0: 45.0 / (pi * support.powi(4)),
        }
    }

    /// `W(r)` for a distance `r ≥ 0`.
    #[inline(always)]
    pub fn w(&self, r: f32) -> f32 {
        if r >= self.support {
            return 0.0;
        }
        let q = 1.0 - r * self.inv_support;
        self.w0 * q * q * q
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
        let q = 1.0 - r * self.inv_support;
        d * (-self.g0 * q * q / r)
    }

    /// The factor `f` with `∇W = f · d` (for `0 < r < 2h`), for hot loops.
    #[inline(always)]
    pub fn grad_factor(&self, r: f32) -> f32 {
        let q = 1.0 - r * self.inv_support;
        -self.g0 * q * q / r
    }
}
