//! Solid walls as boundary particles.
//!
//! Model: dummy boundary particles on the fluid's own lattice, filling every solid (the
//! container's six walls, each static box, and every other solid on a lattice of its own frame,
//! placed with it: [`crate::solid::Solid::shell`]) to the depth the kernel reaches from the
//! fluid side, `⌈(2h − s/2)/s⌉` layers, so a fluid particle at a wall sees a full
//! neighbourhood. Each carries the mass-equivalent `ψ = ρ0·s³` and acts as the fluid
//! particle's mirror image. In the pressure force it takes the particle's density and the
//! particle's pressure extrapolated to the wall particle, `p_b = p_i + ρ_i·e_i·(x_b − x_i)`
//! (Akinci et al. 2012's pressure mirroring; `e_i` is the liquid's own gradient along the wall
//! and gravity across it, see [`super::WallPressure`], or with `particles.wall_pressure =
//! "hydrostatic"` gravity alone, the hydrostatic term of Adami et al. 2012), so `a_i −= Σ_b ψ (p_i + p_b)/ρ_i² ∇W_ib`. In the continuity
//! equation it mirrors the normal velocity, `dρ_i/dt += Σ_b ψ (2 v_i)·∇W_ib` (tangential parts
//! cancel over a flat wall), which keeps the wall's work and its stored compression in balance.
//!
//! Measured alternatives: with a factor 1 in place of the mirror's 2 in the continuity term the
//! dam break gained 16 % energy; with plain mirroring (`p_b = p_i`) particles along vertical
//! walls sink and circulate (0.1–0.2 m/s in the tank at rest); Adami et al.'s full condition
//! (one kernel-averaged pressure per wall particle) left the tank's pressure 2.6 % off
//! ρ·g·depth. The walls' continuity term is integrated with the drifting velocity (see
//! `World::integrate`): with the whole-step estimate it lagged the motion, and a splash
//! particle bouncing between two close walls gained speed at every bounce.
//!
//! Viscosity does not act across walls unless the scene declares `effects.wall_friction` (on
//! every wall, or on the walls it names: [`Boundary::rough`]), so liquid slides along them and
//! does not stick.
//!
//! A geometric guard backs this up: after every drift a fluid particle found outside the
//! container or inside a solid is put back a small margin inside the fluid region and its
//! velocity into the wall removed. It is counted (`wall_corrections` metric): in a healthy
//! run it stays at or near zero.

use glam::{Vec3, Vec4};
use rayon::prelude::*;

use super::grid::{CellLayout, NeighbourGrid};
use crate::geometry::Aabb;
use crate::solid::Solid;

/// Static boundary particles, packed for the SPH pass.
#[derive(Clone, Debug)]
pub struct Boundary {
    /// `(x, y, z, ψ)` in grid order.
    pub packed: Vec<Vec4>,
    /// Whether wall friction acts at each wall particle, in grid order (all, unless the scene
    /// names the walls: [`Boundary::set_rough`]).
    pub rough: Vec<bool>,
    /// What each wall particle belongs to, in grid order: 0 the container, `k + 1` the solid
    /// `k` of [`Walls::solids`] (where solids overlap, the one whose particle stands).
    pub owner: Vec<u16>,
    pub grid: NeighbourGrid,
}

/// The fluid region's geometry: the container's inside minus the solids.
#[derive(Clone, Debug)]
pub struct Walls {
    pub container: Aabb,
    pub solids: Vec<Solid>,
    /// Distance kept from every wall by the guard, metres.
    pub margin: f32,
}

impl Walls {
    /// True when `p` is in the fluid region (inside the container, outside every solid).
    pub fn is_fluid(&self, p: Vec3) -> bool {
        self.container.contains(p) && !self.solids.iter().any(|s| s.contains(p))
    }

    /// Put `x` back into the fluid region if it left it; remove the velocity component
    /// into the wall it crossed. Returns true when a correction was made.
    #[inline]
    pub fn guard(&self, x: &mut Vec3, v: &mut Vec3) -> bool {
        let mut fixed = false;
        let lo = self.container.min + Vec3::splat(self.margin);
        let hi = self.container.max - Vec3::splat(self.margin);
        for k in 0..3 {
            if x[k] < lo[k] {
                x[k] = lo[k];
                v[k] = v[k].max(0.0);
                fixed = true;
            } else if x[k] > hi[k] {
                x[k] = hi[k];
                v[k] = v[k].min(0.0);
                fixed = true;
            }
        }
        for s in &self.solids {
            fixed |= s.guard(x, v, self.margin);
        }
        fixed
    }
}

impl Boundary {
    /// Sample the walls. `spacing` is the fluid lattice spacing, `support` = 2h,
    /// `psi` the mass-equivalent of one boundary particle.
    pub fn sample(walls: &Walls, spacing: f32, support: f32, psi: f32, layout: CellLayout) -> Self {
        let layers = ((support - 0.5 * spacing) / spacing).ceil().max(1.0) as i32;
        let c = walls.container;
        let reach = layers as f32 * spacing;
        let (mut pts, mut owners) = (Vec::new(), Vec::new());
        let exact: Vec<(u16, Aabb)> = (walls.solids.iter().enumerate())
            .filter_map(|(k, s)| s.exact_box().map(|b| (k as u16 + 1, b)))
            .collect();
        // The fluid lattice is `c.min + s/2 + k·s`; extend it `layers` beyond each wall.
        let n = ((c.size() / spacing).round().as_ivec3()).max(glam::IVec3::ONE);
        for kz in -layers..n.z + layers {
            for ky in -layers..n.y + layers {
                for kx in -layers..n.x + layers {
                    let p = c.min
                        + (Vec3::new(kx as f32, ky as f32, kz as f32) + Vec3::splat(0.5)) * spacing;
                    let in_wall = !c.contains_strict(p, 0.0);
                    // A box's outer shell within the kernel's reach.
                    let in_box = exact.iter().find(|(_, b)| {
                        b.contains_strict(p, 0.0)
                            && (p - b.min).min(b.max - p).min_element() <= reach
                    });
                    if in_wall || in_box.is_some() {
                        pts.push(p);
                        owners.push(if in_wall {
                            0
                        } else {
                            in_box.map_or(0, |b| b.0)
                        });
                    }
                }
            }
        }
        // Every other solid's shell, on the lattice of its own frame; where solids overlap, the
        // boxes' particles and then the earlier solid's stand.
        for (k, solid) in walls.solids.iter().enumerate() {
            if solid.exact_box().is_some() {
                continue;
            }
            let earlier = &walls.solids[..k];
            let before = pts.len();
            pts.extend(solid.shell(c.min, spacing, reach, |p| {
                c.contains_strict(p, 0.0)
                    && !exact.iter().any(|(_, b)| b.contains_strict(p, 0.0))
                    && !earlier.iter().any(|e| e.contains(p))
            }));
            owners.resize(owners.len() + pts.len() - before, k as u16 + 1);
        }
        let mut grid = NeighbourGrid::new(layout);
        grid.build(&pts, None);
        let packed = grid
            .sorted
            .par_iter()
            .map(|&i| pts[i as usize].extend(psi))
            .collect();
        let owner = grid.sorted.iter().map(|&i| owners[i as usize]).collect();
        let rough = vec![true; pts.len()];
        Self {
            packed,
            rough,
            owner,
            grid,
        }
    }

    /// Mark where wall friction acts: at the wall particles at which `acts(position, owner)`
    /// holds (`owner` as in [`Boundary::owner`]).
    pub fn set_rough(&mut self, acts: impl Fn(Vec3, u16) -> bool + Sync) {
        self.rough
            .par_iter_mut()
            .zip(self.packed.par_iter().zip(self.owner.par_iter()))
            .for_each(|(r, (p, &owner))| *r = acts(p.truncate(), owner));
    }

    pub fn len(&self) -> usize {
        self.packed.len()
    }
    pub fn is_empty(&self) -> bool {
        self.packed.is_empty()
    }
}
