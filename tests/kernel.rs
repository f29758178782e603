//! The spiky kernel of eq. 7: unit integral, antisymmetric gradient, gradient = dW/dr.

use glam::Vec3;
use macsph::sph::kernel::Kernel;

#[test]
fn kernel_integrates_to_one() {
    for h in [0.01f32, 0.5, 2.0] {
        let k = Kernel::new(h);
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
            "h = {h}: integral {integral}"
        );
    }
}

#[test]
fn kernel_vanishes_outside_its_support() {
    let k = Kernel::new(0.1);
    assert_eq!(k.w(0.2), 0.0);
    assert_eq!(k.w(0.25), 0.0);
    assert!(k.w(0.199) > 0.0);
}

#[test]
fn gradient_is_antisymmetric_and_matches_the_derivative() {
    let k = Kernel::new(0.1);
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
            "gradient {g:?} vs {expect:?} at r = {r}"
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
