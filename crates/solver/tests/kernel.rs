//! The kernels (the paper's spiky one of eq. 7, Wendland C2, the cubic spline): unit integral,
//! compact support, antisymmetric gradient, gradient = dW/dr, and the discrete gradient on a
//! lattice that sets how far each biases the pressure force.

use glam::Vec3;
use macsph_solver::kernel::{Kernel, Shape};

const SHAPES: [Shape; 3] = [Shape::Spiky, Shape::Wendland, Shape::CubicSpline];

#[test]
fn every_kernel_integrates_to_one() {
    for (shape, h) in SHAPES
        .iter()
        .flat_map(|&s| [0.01f32, 0.5, 2.0].map(|h| (s, h)))
    {
        let k = Kernel::with_shape(shape, h);
        // Midpoint rule on a lattice of spacing support/60 covering the support.
        let n = 60i32;
        let d = k.support / n as f32;
        let mut sum = 0.0f64;
        for z in -n..n {
            for y in -n..n {
                for x in -n..n {
                    let p = (Vec3::new(x as f32, y as f32, z as f32) + Vec3::splat(0.5)) * d;
                    sum += k.w(p.length()) as f64;
                }
            }
        }
        let integral = sum * (d as f64).powi(3);
        assert!(
            (integral - 1.0).abs() < 2e-3,
            "{shape:?}, h = {h}: integral {integral}"
        );
    }
}

#[test]
fn every_kernel_vanishes_outside_its_support() {
    for shape in SHAPES {
        let k = Kernel::with_shape(shape, 0.1);
        assert_eq!(k.w(0.2), 0.0);
        assert_eq!(k.w(0.25), 0.0);
        assert!(k.w(0.199) > 0.0, "{shape:?}");
    }
}

#[test]
fn every_gradient_is_antisymmetric_and_matches_the_derivative() {
    for shape in SHAPES {
        gradient_matches(Kernel::with_shape(shape, 0.1));
    }
}

fn gradient_matches(k: Kernel) {
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
    };
    for _ in 0..1000 {
        let d = Vec3::new(rnd(), rnd(), rnd()) * 0.12;
        let r = d.length();
        if r < 1e-3 || r >= k.support - 1e-3 {
            continue;
        }
        let g = k.grad(d, r);
        let g_back = k.grad(-d, r);
        assert!(
            (g + g_back).length() <= 1e-6 * g.length().max(1.0),
            "not antisymmetric at {d:?}"
        );
        // Central difference of W along d.
        let e = 1e-4f32;
        let dw = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
        let expect = d / r * dw;
        assert!(
            (g - expect).length() <= 2e-3 * expect.length().max(1.0),
            "{:?}: gradient {g:?} vs {expect:?} at r = {r}",
            k.shape
        );
        // Points from i towards j (repulsive force direction reversed): dW/dr < 0.
        assert!(g.dot(d) < 0.0);
    }
}

#[test]
fn gradient_does_not_vanish_near_zero() {
    // The spiky shape keeps close particles apart: |∇W| grows as r → 0.
    let k = Kernel::new(0.1);
    let near = k.grad(Vec3::X * 1e-3, 1e-3).length();
    let mid = k.grad(Vec3::X * 0.1, 0.1).length();
    assert!(near > mid && near > 0.0);
}

/// `−Σ_j s³ (x_ij)_x ∂W/∂x_i` over a cubic lattice of spacing `s`: 1 for an exact gradient.
fn lattice_gradient(shape: Shape, h_over_s: f32) -> f64 {
    let k = Kernel::with_shape(shape, h_over_s);
    let n = (2.0 * h_over_s).ceil() as i32;
    let mut sum = 0.0f64;
    for z in -n..=n {
        for y in -n..=n {
            for x in -n..=n {
                let d = Vec3::new(x as f32, y as f32, z as f32);
                let r = d.length();
                if r > 0.0 && r < k.support {
                    sum -= (d.x * k.grad(d, r).x) as f64;
                }
            }
        }
    }
    sum
}

#[test]
fn the_spiky_lattice_gradient_is_short_and_the_bell_shaped_ones_are_not() {
    // The spiky kernel's gradient is 0.944 of the true one at h = 1.2 s, 0.990 at 1.5 s.
    assert!((lattice_gradient(Shape::Spiky, 1.2) - 0.944).abs() < 1e-3);
    assert!((lattice_gradient(Shape::Spiky, 1.5) - 0.990).abs() < 1e-3);
    for shape in [Shape::Wendland, Shape::CubicSpline] {
        for h in [1.2, 1.5, 2.0] {
            let g = lattice_gradient(shape, h);
            assert!((g - 1.0).abs() < 0.025, "{shape:?} at h = {h} s: {g}");
        }
    }
}
