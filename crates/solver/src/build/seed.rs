//! Seeding: the fluid blocks of a scene filled with particles on one global lattice
//! `container.min + (k + ½)·s`, so overlapping blocks share particles (which then belong to both
//! sets) and no two particles coincide. Lattice points inside solids are skipped. A block that
//! stands in gravity starts at the hydrostatic density of its depth (eq. 6 inverted), so that it
//! starts at rest rather than ringing.

use std::collections::HashMap;

use glam::{IVec3, Vec3};

use crate::effects::Gravity;
use crate::particles::Particles;
use crate::scene::Scene;
use crate::sph::boundary::Walls;
use crate::sph::Tait;

/// The particles of every fluid block of `scene`, each of mass `mass`.
pub fn particles(
    scene: &Scene,
    walls: &Walls,
    tait: &Tait,
    gravity: Option<&Gravity>,
    mass: f32,
) -> Particles {
    let spec = &scene.spec;
    let s = spec.particles.spacing;
    let origin = walls.container.min;
    let mut taken: HashMap<IVec3, usize> = HashMap::new();
    let mut particles = Particles::default();
    let g = gravity.map_or(0.0, |g| g.g.length());
    for (k, block) in spec.blocks.iter().enumerate() {
        let bit = 1u64 << k;
        let bounds = crate::scene::block_bounds(block).expect("validated block");
        let lo = ((bounds.min - origin) / s - Vec3::splat(0.5))
            .ceil()
            .as_ivec3();
        let hi = ((bounds.max - origin) / s - Vec3::splat(0.5))
            .floor()
            .as_ivec3();
        let hydrostatic = block.hydrostatic.unwrap_or(block.box_.is_some()) && g > 0.0;
        let top = bounds.max.y;
        for kz in lo.z..=hi.z {
            for ky in lo.y..=hi.y {
                for kx in lo.x..=hi.x {
                    let idx = IVec3::new(kx, ky, kz);
                    let x = origin + (idx.as_vec3() + Vec3::splat(0.5)) * s;
                    let inside = match (&block.box_, &block.sphere) {
                        (Some(_), _) => bounds.contains(x),
                        (None, Some(sp)) => (x - Vec3::from(sp.center)).length() <= sp.radius,
                        _ => false,
                    };
                    if !inside || !walls.is_fluid(x) || !walls.container.contains_strict(x, 0.0) {
                        continue;
                    }
                    if let Some(&i) = taken.get(&idx) {
                        particles.sets[i] |= bit;
                        continue;
                    }
                    let rho = if hydrostatic {
                        tait.density(tait.rho0 * g * (top - x.y).max(0.0))
                    } else {
                        tait.rho0
                    };
                    taken.insert(idx, particles.len());
                    particles.push(x, rho, mass, bit);
                    let v = Vec3::from(block.velocity);
                    *particles.v_half.last_mut().expect("pushed") = v;
                    *particles.v.last_mut().expect("pushed") = v;
                }
            }
        }
    }
    particles
}
