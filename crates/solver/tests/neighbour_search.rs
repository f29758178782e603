//! The counting-sort neighbour grid finds exactly the brute-force neighbours, with cells of a
//! whole support or a fraction of it, including particles lying exactly on cell borders.

use std::collections::BTreeSet;

use glam::Vec3;
use macsph_solver::geometry::Aabb;
use macsph_solver::sph::grid::{CellLayout, NeighbourGrid};

fn lcg(seed: &mut u64) -> f32 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 40) as f32 / (1u64 << 24) as f32
}

/// Every particle's neighbours within `support`, found through a grid of cells `support/reach`
/// wide, are exactly the brute-force ones.
fn check(points: &[Vec3], support: f32, reach: i32, domain: Aabb) {
    let layout = CellLayout::covering_support(domain, support, reach);
    assert_eq!(layout.reach, reach);
    let cell = support;
    let mut grid = NeighbourGrid::new(layout);
    grid.build(points, None);
    // A permutation of all indices.
    let mut seen: Vec<u32> = grid.sorted.clone();
    seen.sort_unstable();
    assert_eq!(seen, (0..points.len() as u32).collect::<Vec<_>>());
    let r2 = cell * cell;
    for (i, p) in points.iter().enumerate() {
        let brute: BTreeSet<u32> = points
            .iter()
            .enumerate()
            .filter(|(_, q)| (**q - *p).length_squared() < r2)
            .map(|(j, _)| j as u32)
            .collect();
        let mut found = BTreeSet::new();
        grid.for_each_candidate(*p, |j| {
            if (points[j as usize] - *p).length_squared() < r2 {
                assert!(found.insert(j), "particle {j} reported twice for {i}");
            }
        });
        assert_eq!(found, brute, "neighbours of particle {i} at {p:?}");
    }
}

#[test]
fn grid_neighbours_equal_brute_force_on_random_particles() {
    let mut seed = 7;
    let domain = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 0.7, 0.5));
    let pts: Vec<Vec3> = (0..3000)
        .map(|_| Vec3::new(lcg(&mut seed), lcg(&mut seed) * 0.7, lcg(&mut seed) * 0.5))
        .collect();
    for reach in 1..=3 {
        check(&pts, 0.08, reach, domain);
    }
}

#[test]
fn grid_neighbours_equal_brute_force_on_cell_borders() {
    // Every particle on a cell face, edge or corner (of cells a support or half a support
    // wide), plus the domain's boundary planes.
    let cell = 0.1;
    let domain = Aabb::new(Vec3::ZERO, Vec3::splat(0.6));
    let mut pts = Vec::new();
    for z in 0..=12 {
        for y in 0..=12 {
            for x in 0..=12 {
                if (x + 2 * y + 3 * z) % 4 == 0 {
                    pts.push(Vec3::new(x as f32, y as f32, z as f32) * 0.05);
                }
            }
        }
    }
    for reach in 1..=2 {
        check(&pts, cell, reach, domain);
    }
}

#[test]
fn excluded_particles_are_not_gridded() {
    let domain = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let mut seed = 3;
    let pts: Vec<Vec3> = (0..500)
        .map(|_| Vec3::new(lcg(&mut seed), lcg(&mut seed), lcg(&mut seed)))
        .collect();
    let include: Vec<bool> = (0..pts.len()).map(|i| i % 3 != 0).collect();
    let mut grid = NeighbourGrid::new(CellLayout::covering(domain, 0.2));
    grid.build(&pts, Some(&include));
    assert_eq!(grid.len(), include.iter().filter(|&&b| b).count());
    assert!(grid.sorted.iter().all(|&i| include[i as usize]));
}
