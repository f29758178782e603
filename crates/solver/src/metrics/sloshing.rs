//! A sloshing tank's first mode from two gauges near its end walls, against linear theory.
//!
//! Linear theory for mode `n` of a closed tank `L` long and `d` deep: `ω² = g·k·tanh(k·d)`,
//! `k = nπ/L` (Lamb 1932, §257). The gauges' antisymmetric half `(η_left − η_right)/2` holds the
//! odd modes; a damped first and third mode, `A·e^{−γt}·cos(ωt + φ)` each plus a constant, are
//! fitted to it by least squares, alternately each to what the other leaves. Their symmetric
//! half is what keeps the two ends from mirroring each other: a standing wave of finite
//! amplitude has some of it at second order, so a run is judged beside another, not against
//! zero. Why fit rather than count zero crossings: two periods hold only four crossings, each
//! moved by the third mode riding on the first; the fit uses every sample.

use crate::world::World;

/// Mode `n`'s period in linear theory, seconds, for a tank `length` long and `depth` deep under
/// gravity `g` (m, m, m/s²).
pub fn linear_period(length: f64, depth: f64, g: f64, n: u32) -> f64 {
    2.0 * std::f64::consts::PI / linear_omega(length, depth, g, n)
}

/// Mode `n`'s angular frequency in linear theory, rad/s.
fn linear_omega(length: f64, depth: f64, g: f64, n: u32) -> f64 {
    let k = n as f64 * std::f64::consts::PI / length;
    (g * k * (k * depth).tanh()).sqrt()
}

/// A damped mode `A·e^{−γt}·cos(ωt + φ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damped {
    /// Angular frequency, rad/s.
    pub omega: f64,
    /// Decay rate, 1/s.
    pub gamma: f64,
    /// Amplitude at the first sample, metres.
    pub amplitude: f64,
}

/// What a tank's two end gauges show.
#[derive(Clone, Copy, Debug)]
pub struct Ringing {
    /// The first mode's fitted period, s.
    pub period: f64,
    /// The first mode's period in linear theory, s.
    pub linear_period: f64,
    /// Its amplitude at the first sample, m.
    pub amplitude: f64,
    /// Its decay rate, 1/s.
    pub decay: f64,
    /// RMS of the gauges' symmetric half about its mean, m.
    pub asymmetry: f64,
}

impl Ringing {
    /// `T/T_linear − 1`.
    pub fn period_error(&self) -> f64 {
        self.period / self.linear_period - 1.0
    }

    /// The asymmetry as a fraction of the first mode's amplitude.
    pub fn relative_asymmetry(&self) -> f64 {
        self.asymmetry / self.amplitude
    }
}

/// The two end gauges of a tank, sampled in time.
#[derive(Clone, Debug)]
pub struct Sloshing {
    length: f64,
    depth: f64,
    g: f64,
    t: Vec<f64>,
    odd: Vec<f64>,
    even: Vec<f64>,
}

impl Sloshing {
    /// A tank `length` long, `depth` deep (still), under gravity `g` (m, m, m/s²).
    pub fn new(length: f64, depth: f64, g: f64) -> Self {
        Self {
            length,
            depth,
            g,
            t: Vec::new(),
            odd: Vec::new(),
            even: Vec::new(),
        }
    }

    /// One sample at time `t` (s, from the start of the fit) of the surface heights beside
    /// the left and the right end walls (m).
    pub fn sample(&mut self, t: f64, left: f64, right: f64) {
        self.t.push(t);
        self.odd.push(0.5 * (left - right));
        self.even.push(0.5 * (left + right));
    }

    /// The first mode fitted to the samples; `None` with fewer than 8 samples.
    pub fn fit(&self) -> Option<Ringing> {
        if self.t.len() < 8 {
            return None;
        }
        let w1 = linear_omega(self.length, self.depth, self.g, 1);
        let w3 = linear_omega(self.length, self.depth, self.g, 3);
        let (first, _) = fit_two_modes(&self.t, &self.odd, w1, w3);
        let n = self.even.len() as f64;
        let mean = self.even.iter().sum::<f64>() / n;
        let asymmetry = (self.even.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        Some(Ringing {
            period: 2.0 * std::f64::consts::PI / first.omega,
            linear_period: 2.0 * std::f64::consts::PI / w1,
            amplitude: first.amplitude,
            decay: first.gamma,
            asymmetry,
        })
    }
}

/// When a ringing tank is sampled: every `sample` seconds from `fit_from` (after the push that
/// rings it) for `periods` periods of linear theory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    pub fit_from: f64,
    pub periods: f64,
    pub sample: f64,
}

impl Sloshing {
    /// Ring `world` down on `schedule`: `advance(world, t)` steps it to time `t`, then its first
    /// two gauges (beside the left and the right end wall) are sampled; the first mode is
    /// fitted at the end. The study and the tests sample the same way through this.
    pub fn ring(
        mut self,
        world: &mut World,
        schedule: &Schedule,
        mut advance: impl FnMut(&mut World, f64) -> Result<(), String>,
    ) -> Result<Ringing, String> {
        if world.gauge_heights().len() < 2 {
            return Err("a sloshing tank needs two gauges, left and right".into());
        }
        let until = schedule.fit_from
            + schedule.periods * linear_period(self.length, self.depth, self.g, 1);
        let mut k = 0;
        loop {
            let t = schedule.fit_from + k as f64 * schedule.sample;
            if t > until {
                break;
            }
            advance(world, t)?;
            let h = world.gauge_heights();
            self.sample(world.time - schedule.fit_from, h[0] as f64, h[1] as f64);
            k += 1;
        }
        self.fit()
            .ok_or_else(|| "too few gauge samples to fit".into())
    }
}

/// Fit the first and third modes (frequencies near `w1`, `w3`) to `y(t)`: alternately each to
/// what the other leaves, three rounds. Returns the first mode and the third's values.
pub fn fit_two_modes(t: &[f64], y: &[f64], w1: f64, w3: f64) -> (Damped, Vec<f64>) {
    // One round: the first mode to what the third leaves, then the third to what the first does.
    let round = |third: &[f64]| {
        let rest: Vec<f64> = y.iter().zip(third).map(|(a, b)| a - b).collect();
        let (first, fit1) = fit_mode(t, &rest, w1);
        let rest: Vec<f64> = y.iter().zip(&fit1).map(|(a, b)| a - b).collect();
        (first, fit_mode(t, &rest, w3).1)
    };
    let (mut first, mut third) = round(&vec![0.0; y.len()]);
    for _ in 1..3 {
        (first, third) = round(&third);
    }
    (first, third)
}

/// Least squares of `e^{−γt}(a·cos ωt + b·sin ωt) + c`: `ω` within ±30 % of `w` and `γ` in
/// [0, 3] s⁻¹ by nested golden sections, `a`, `b`, `c` linear. Returns the mode and its values
/// (without `c`).
pub fn fit_mode(t: &[f64], y: &[f64], w: f64) -> (Damped, Vec<f64>) {
    let solve = |omega: f64, gamma: f64| -> (f64, [f64; 3]) {
        // Normal equations of the three linear unknowns.
        let mut m = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        for (&ti, &yi) in t.iter().zip(y) {
            let e = (-gamma * ti).exp();
            let f = [e * (omega * ti).cos(), e * (omega * ti).sin(), 1.0];
            for i in 0..3 {
                r[i] += f[i] * yi;
                for j in 0..3 {
                    m[i][j] += f[i] * f[j];
                }
            }
        }
        let c = solve3(m, r);
        let res = t
            .iter()
            .zip(y)
            .map(|(&ti, &yi)| {
                let e = (-gamma * ti).exp();
                yi - (e * (c[0] * (omega * ti).cos() + c[1] * (omega * ti).sin()) + c[2])
            })
            .map(|d| d * d)
            .sum();
        (res, c)
    };
    let best_gamma = |omega: f64| golden(0.0, 3.0, |g| solve(omega, g).0);
    // A coarse scan first: the residual has a local minimum per period of phase slip.
    let (mut lo, mut best) = (0.7 * w, f64::INFINITY);
    for k in 0..=60 {
        let om = w * (0.7 + 0.01 * k as f64);
        let res = solve(om, best_gamma(om)).0;
        if res < best {
            best = res;
            lo = om;
        }
    }
    let omega = golden(lo - 0.01 * w, lo + 0.01 * w, |om| {
        solve(om, best_gamma(om)).0
    });
    let gamma = best_gamma(omega);
    let c = solve(omega, gamma).1;
    let values = t
        .iter()
        .map(|&ti| (-gamma * ti).exp() * (c[0] * (omega * ti).cos() + c[1] * (omega * ti).sin()))
        .collect();
    let mode = Damped {
        omega,
        gamma,
        amplitude: c[0].hypot(c[1]),
    };
    (mode, values)
}

/// The minimiser of `f` on `[a, b]` by golden section (to 1e-7 of the interval).
fn golden(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    let tol = 1e-7 * (b - a);
    while b - a > tol {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// `m·x = r` by Cramer's rule.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = r[i];
        }
        *xk = det(a) / d;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_known_two_mode_signal() {
        let t: Vec<f64> = (0..400).map(|k| k as f64 * 0.005).collect();
        let (w1, w3) = (8.4, 15.2);
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.01 * (-0.2 * t).exp() * (1.03 * w1 * t + 0.4).cos()
                    + 0.002 * (0.98 * w3 * t).sin()
                    + 0.2
            })
            .collect();
        let (m, _) = fit_two_modes(&t, &y, w1, w3);
        assert!((m.omega / (1.03 * w1) - 1.0).abs() < 1e-3, "{m:?}");
        assert!((m.gamma - 0.2).abs() < 0.02, "{m:?}");
        assert!((m.amplitude - 0.01).abs() < 2e-4, "{m:?}");
    }

    #[test]
    fn mirror_image_gauges_have_no_asymmetry() {
        let mut s = Sloshing::new(0.4, 0.2, 9.81);
        for k in 0..300 {
            let t = k as f64 * 0.005;
            let eta = 0.008 * (8.0 * t).cos();
            s.sample(t, 0.2 + eta, 0.2 - eta);
        }
        let r = s.fit().expect("enough samples");
        assert!(r.asymmetry < 1e-12, "{r:?}");
        assert!((r.amplitude - 0.008).abs() < 1e-5, "{r:?}");
        assert!(
            (r.period - 2.0 * std::f64::consts::PI / 8.0).abs() < 1e-4,
            "{r:?}"
        );
    }

    #[test]
    fn the_linear_period_of_a_deep_tank_tends_to_the_deep_water_one() {
        let (l, g) = (0.4, 9.81);
        let deep = 2.0 * std::f64::consts::PI / (g * std::f64::consts::PI / l).sqrt();
        assert!((linear_period(l, 10.0, g, 1) / deep - 1.0).abs() < 1e-9);
        // The tests' tank, k·d = π/2: 0.747 s.
        assert!((linear_period(l, 0.2, g, 1) - 0.7471).abs() < 1e-3);
    }
}
