//! Marker particles follow the flow and never leave the fluid cells.

use glam::{DVec3, Vec3};
use macsph_solver::geometry::Aabb;
use macsph_solver::mac::{CellKind, MacGrid, MacParams};

struct Lcg(u64);
impl Lcg {
    fn unit(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn in_fluid(g: &MacGrid, x: Vec3) -> bool {
    match g.cell_of(x.as_dvec3()) {
        Some([i, j, k]) => g.cell_kind(i, j, k) == CellKind::Fluid,
        None => false,
    }
}

/// A vigorous flow: fast lid, a swirling initial field, two obstacles (one a single cell thick)
/// and gravity. 20 000 random markers, 300 steps at the stable step, then 50 at five times it
/// (moves of several cells per step): every marker is in a fluid cell after every step.
#[test]
fn markers_stay_in_fluid_cells() {
    let n = 20;
    let params = MacParams {
        cell_size: Some(1.0 / n as f64),
        lid_velocity: [3.0, 0.0, -2.0],
        ..Default::default()
    };
    let mut g = MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 1e-3).unwrap();
    g.mark_solid(&Aabb::new(
        Vec3::new(0.3, 0.3, 0.3),
        Vec3::new(0.55, 0.6, 0.5),
    ));
    // one cell thick plate (cell centres at 0.775)
    g.mark_solid(&Aabb::new(
        Vec3::new(0.1, 0.76, 0.1),
        Vec3::new(0.7, 0.79, 0.9),
    ));
    g.set_velocity_field(|x| {
        let r = x - DVec3::splat(0.5);
        DVec3::new(-r.y, r.x, 0.5 * r.y) * 8.0
    });
    let mut rng = Lcg(3);
    let mut markers: Vec<Vec3> = Vec::new();
    while markers.len() < 20_000 {
        let x = Vec3::new(rng.unit(), rng.unit(), rng.unit());
        if in_fluid(&g, x) {
            markers.push(x);
        }
    }
    // plus the regular seeding, one per cell
    let seeded = g.seed_markers(1);
    assert!(seeded.iter().all(|&x| in_fluid(&g, x)));
    markers.extend(seeded);
    let start = markers.clone();
    let grav = DVec3::new(0.0, -9.81, 0.0);
    for step in 0..350 {
        let dt = g.stable_dt();
        let st = g.step(dt, grav);
        assert!(st.poisson_converged, "step {step}: {st:?}");
        let mdt = if step < 300 { dt } else { 5.0 * dt };
        g.advect_markers(&mut markers, mdt);
        let bad = markers.iter().filter(|&&x| !in_fluid(&g, x)).count();
        assert_eq!(bad, 0, "step {step}: {bad} markers outside the fluid cells");
    }
    let moved = markers
        .iter()
        .zip(&start)
        .filter(|(a, b)| (**a - **b).length() > 0.05)
        .count();
    println!(
        "{moved} of {} markers moved by more than one cell",
        markers.len()
    );
    assert!(
        moved > markers.len() / 2,
        "the markers hardly moved: {moved}"
    );
}

/// In a uniform flow the RK2 markers are exact; against a wall they slide along it.
#[test]
fn markers_follow_uniform_flow_and_slide_on_walls() {
    let params = MacParams {
        cell_size: Some(0.1),
        wall: Some(macsph_solver::mac::WallKind::FreeSlip),
        ..Default::default()
    };
    let mut g = MacGrid::new(Aabb::new(Vec3::ZERO, Vec3::ONE), &params, 0.0).unwrap();
    // uniform u = 1 in the interior faces; walls in x stop it at the boundary faces only
    g.set_velocity_field(|_| DVec3::new(1.0, 0.0, 0.0));
    let x0 = DVec3::new(0.3, 0.5, 0.5);
    let v = g.velocity_at(x0);
    assert!((v - DVec3::X).length() < 1e-12, "velocity_at = {v}");
    let mut m = vec![x0.as_vec3()];
    g.advect_markers(&mut m, 0.2);
    assert!((m[0].x - 0.5).abs() < 1e-6, "moved to {}", m[0]);
    // a long push towards the x_max wall: it stops inside the last cell
    g.advect_markers(&mut m, 10.0);
    assert!(m[0].x < 1.0 && m[0].x > 0.85, "x = {}", m[0].x);
    assert!(in_fluid(&g, m[0]));
}
