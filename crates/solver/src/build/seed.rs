//! Seeding: the fluid blocks of a scene filled with particles on one global lattice
//! `container.min + (k + ½)·s`, so overlapping blocks share particles (which then belong to both
//! sets) and no two particles coincide. Lattice points inside solids are skipped. A block that
//! stands in gravity starts at the hydrostatic density of its depth (eq. 6 inverted), so that it
//! starts at rest rather than ringing.
//!
//! A block with `fill_from` keeps only the lattice points connected to that point (a flood fill
//! over the six lattice neighbours, as DualSPHysics's `fillbox` fills from a seed). Two
//! neighbours `a`, `b` are joined when `c(a) + c(b) > s`, `c` a lower bound of the distance to
//! the nearest solid: any solid point on the segment `ab` would be within `|ac| + |cb| = s` of
//! them, so a joined pair has no solid between them, however thin the wall.

use std::collections::HashMap;

use glam::{IVec3, Vec3};

use crate::effects::Gravity;
use crate::particles::Particles;
use crate::scene::Scene;
use crate::sph::boundary::Walls;
use crate::sph::Tait;

/// The particles of every fluid block of `scene`, each of mass `mass`; an error names a block
/// whose `fill_from` reaches none of its lattice points.
pub fn particles(
    scene: &Scene,
    walls: &Walls,
    tait: &Tait,
    gravity: Option<&Gravity>,
    mass: f32,
) -> Result<Particles, String> {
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
        let point = |idx: IVec3| origin + (idx.as_vec3() + Vec3::splat(0.5)) * s;
        let liquid = |x: Vec3| {
            crate::scene::block_contains(block, x)
                && walls.is_fluid(x)
                && walls.container.contains_strict(x, 0.0)
        };
        let reached = match block.fill_from {
            Some(from) => {
                let lattice = Lattice { lo, hi };
                let reached = lattice.flood(Vec3::from(from), walls, s, point, &liquid);
                if !reached.iter().any(|&r| r) {
                    return Err(format!(
                        "field `block[{k}].fill_from`: {from:?} reaches no lattice point of \
                         block `{}` (no liquid lattice point next to it)",
                        block.name
                    ));
                }
                Some((lattice, reached))
            }
            None => None,
        };
        for kz in lo.z..=hi.z {
            for ky in lo.y..=hi.y {
                for kx in lo.x..=hi.x {
                    let idx = IVec3::new(kx, ky, kz);
                    let x = point(idx);
                    let kept = match &reached {
                        Some((lattice, reached)) => reached[lattice.index(idx)],
                        None => liquid(x),
                    };
                    if !kept {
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
    Ok(particles)
}

/// The lattice points of a block, `lo..=hi` on each axis.
struct Lattice {
    lo: IVec3,
    hi: IVec3,
}

impl Lattice {
    fn dims(&self) -> IVec3 {
        (self.hi - self.lo + IVec3::ONE).max(IVec3::ZERO)
    }

    fn index(&self, idx: IVec3) -> usize {
        let (d, q) = (self.dims(), idx - self.lo);
        (q.x + d.x * (q.y + d.y * q.z)) as usize
    }

    /// Which points `liquid` accepts and the flood from the one nearest `from` reaches, joined
    /// as the module's doc says.
    fn flood(
        &self,
        from: Vec3,
        walls: &Walls,
        s: f32,
        point: impl Fn(IVec3) -> Vec3,
        liquid: &impl Fn(Vec3) -> bool,
    ) -> Vec<bool> {
        let d = self.dims();
        let n = (d.x as usize) * (d.y as usize) * (d.z as usize);
        let clearance = |x: Vec3| {
            (walls.solids.iter())
                .map(|so| so.clearance(x, s))
                .fold(s, f32::min)
        };
        let mut reached = vec![false; n];
        let mut clear = vec![f32::NAN; n];
        // The nearest liquid point of the eight lattice points round `from`.
        let corner = ((from - walls.container.min) / s - Vec3::splat(0.5))
            .floor()
            .as_ivec3();
        let start = (0..8)
            .map(|c| corner + IVec3::new(c & 1, (c >> 1) & 1, c >> 2))
            .filter(|k| k.cmpge(self.lo).all() && k.cmple(self.hi).all() && liquid(point(*k)))
            .min_by(|a, b| {
                (point(*a) - from)
                    .length()
                    .total_cmp(&(point(*b) - from).length())
            });
        let Some(start) = start else {
            return reached;
        };
        let mut queue = std::collections::VecDeque::from([start]);
        reached[self.index(start)] = true;
        clear[self.index(start)] = clearance(point(start));
        while let Some(a) = queue.pop_front() {
            let ca = clear[self.index(a)];
            for step in crate::geometry::FACE_NEIGHBOURS {
                let b = a + step;
                if b.cmplt(self.lo).any() || b.cmpgt(self.hi).any() {
                    continue;
                }
                let ib = self.index(b);
                if reached[ib] || !liquid(point(b)) {
                    continue;
                }
                if clear[ib].is_nan() {
                    clear[ib] = clearance(point(b));
                }
                if ca + clear[ib] > s {
                    reached[ib] = true;
                    queue.push_back(b);
                }
            }
        }
        reached
    }
}
