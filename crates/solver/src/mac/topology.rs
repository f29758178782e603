//! Everything derived from the cell flags: face types, the prescribed-cell list, the ghost lists
//! and the Poisson system. Rebuilt lazily after a flag change.

use super::{
    CellKind, GhostCell, GhostFace, MacGrid, MacParams, PrescribedCell, WallKind, FLUID, GHOST,
    GIVEN, WALL,
};

/// Wall condition met by a face of cell `c` looking along axis `d` towards `side` (±1), for
/// velocity component `a`, on a grid of `n` interior cells: (free slip, tangential wall
/// velocity). Domain faces use their own condition (and the lid on `y_max`), obstacles
/// `params.wall`.
#[inline]
pub(crate) fn wall_condition(
    n: [usize; 3],
    params: &MacParams,
    c: [usize; 3],
    a: usize,
    d: usize,
    side: i32,
) -> (bool, f64) {
    let domain_side = if side > 0 && c[d] == n[d] {
        Some(1)
    } else if side < 0 && c[d] == 1 {
        Some(0)
    } else {
        None
    };
    match domain_side {
        Some(s) => {
            let kind = params.wall_kind(d, s);
            let wall_vel = if d == 1 && s == 1 {
                params.lid_velocity[a]
            } else {
                0.0
            };
            (kind == WallKind::FreeSlip, wall_vel)
        }
        None => (params.solid_wall() == WallKind::FreeSlip, 0.0),
    }
}

impl MacGrid {
    /// Rebuilds what depends on the cell flags if they changed since the last call.
    pub(crate) fn ensure_topology(&mut self) {
        if !self.topology_dirty {
            return;
        }
        self.topology_dirty = false;
        self.build_faces();
        self.build_prescribed();
        self.build_ghost_lists();
        self.build_system();
        self.fill_ghosts();
    }

    /// The pressure equation's structure from the cell flags.
    pub(crate) fn build_system(&mut self) {
        if self.velocity_interface {
            // Prescribed cells impose velocity: the pressure equation sees them as walls.
            let kind: Vec<CellKind> = self
                .kind
                .iter()
                .map(|&k| match k {
                    CellKind::Prescribed => CellKind::Solid,
                    k => k,
                })
                .collect();
            self.poisson.build(&kind);
        } else {
            self.poisson.build(&self.kind);
        }
    }

    fn build_faces(&mut self) {
        let [nx, ny, nz] = self.n;
        for a in 0..3 {
            for k in 0..=nz + 1 {
                for j in 0..=ny + 1 {
                    for i in 0..=nx + 1 {
                        let n = self.index(i, j, k);
                        let c = [i, j, k];
                        let k0 = self.kind[n];
                        let k1 = if c[a] == self.n[a] + 1 {
                            CellKind::Solid
                        } else {
                            self.kind[n + self.s[a]]
                        };
                        let t = match (k0, k1) {
                            (CellKind::Solid, CellKind::Solid) => GHOST,
                            (CellKind::Solid, _) | (_, CellKind::Solid) => WALL,
                            (CellKind::Prescribed, CellKind::Prescribed) => GIVEN,
                            (CellKind::Prescribed, _) | (_, CellKind::Prescribed)
                                if self.velocity_interface =>
                            {
                                GIVEN
                            }
                            _ => FLUID,
                        };
                        self.face[a][n] = t;
                        if t == WALL {
                            self.vel[a][n] = 0.0;
                        }
                    }
                }
            }
        }
    }

    fn build_prescribed(&mut self) {
        let old = std::mem::take(&mut self.prescribed);
        let mut list = Vec::new();
        self.prescribed_slot.clear();
        self.prescribed_slot.resize(self.kind.len(), u32::MAX);
        for (n, &kind) in self.kind.iter().enumerate() {
            if kind == CellKind::Prescribed {
                self.prescribed_slot[n] = list.len() as u32;
                let keep = old
                    .binary_search_by_key(&n, |c| c.n)
                    .map(|at| old[at])
                    .unwrap_or(PrescribedCell {
                        n,
                        value: super::Prescription::uniform(glam::DVec3::ZERO, 0.0),
                    });
                list.push(keep);
            }
        }
        self.prescribed = list;
    }

    fn build_ghost_lists(&mut self) {
        let [nx, ny, nz] = self.n;
        let lim = [nx + 1, ny + 1, nz + 1];
        for a in 0..3 {
            let mut list = Vec::new();
            for k in 0..=nz + 1 {
                for j in 0..=ny + 1 {
                    for i in 0..=nx + 1 {
                        let n = self.index(i, j, k);
                        if self.face[a][n] != GHOST {
                            continue;
                        }
                        let c = [i, j, k];
                        let mut g = GhostFace {
                            n: n as u32,
                            cnt: 0,
                            nb: [(0, false, 0.0); 4],
                        };
                        for d in (0..3).filter(|&d| d != a) {
                            for side in [-1i32, 1] {
                                let cd = c[d] as i64 + side as i64;
                                if cd < 0 || cd > lim[d] as i64 {
                                    continue;
                                }
                                let nb = if side > 0 {
                                    n + self.s[d]
                                } else {
                                    n - self.s[d]
                                };
                                let t = self.face[a][nb];
                                if t == FLUID || t == GIVEN {
                                    let mut cn = c;
                                    cn[d] = cd as usize;
                                    let (free, wv) =
                                        wall_condition(self.n, &self.params, cn, a, d, -side);
                                    g.nb[g.cnt as usize] = (nb as u32, free, wv);
                                    g.cnt += 1;
                                }
                            }
                        }
                        if g.cnt > 0 {
                            list.push(g);
                        }
                    }
                }
            }
            self.ghost_faces[a] = list;
        }
        let mut cells = Vec::new();
        for k in 0..=nz + 1 {
            for j in 0..=ny + 1 {
                for i in 0..=nx + 1 {
                    let n = self.index(i, j, k);
                    if self.kind[n] != CellKind::Solid {
                        continue;
                    }
                    let c = [i, j, k];
                    let mut g = GhostCell {
                        n: n as u32,
                        cnt: 0,
                        nb: [(0, 0, 0); 6],
                    };
                    for d in 0..3 {
                        for side in [-1i32, 1] {
                            let cd = c[d] as i64 + side as i64;
                            if cd < 0 || cd > lim[d] as i64 {
                                continue;
                            }
                            let nb = if side > 0 {
                                n + self.s[d]
                            } else {
                                n - self.s[d]
                            };
                            if self.kind[nb] != CellKind::Solid {
                                // offset solid − neighbour is −side along d
                                g.nb[g.cnt as usize] = (nb as u32, d as u8, -side as i8);
                                g.cnt += 1;
                            }
                        }
                    }
                    if g.cnt > 0 {
                        cells.push(g);
                    }
                }
            }
        }
        self.ghost_cells = cells;
    }

    /// Refreshes ghost face velocities (mirrors of their unknown/given neighbours under the wall
    /// condition, averaged when several) and the pressure of solid cells next to the fluid
    /// (hydrostatic extrapolation with the last body acceleration: a wall at rest has
    /// `∂p/∂n = g·n`). Used by interpolation only; the momentum stencils take their ghost values
    /// per stencil.
    pub(crate) fn fill_ghosts(&mut self) {
        for a in 0..3 {
            let vel = &mut self.vel[a];
            for g in &self.ghost_faces[a] {
                let mut sum = 0.0;
                for &(nb, free, wv) in &g.nb[..g.cnt as usize] {
                    let u = vel[nb as usize];
                    sum += if free { u } else { 2.0 * wv - u };
                }
                vel[g.n as usize] = sum / g.cnt as f64;
            }
        }
        let gh = self.body_accel * self.h;
        for g in &self.ghost_cells {
            let mut sum = 0.0;
            for &(nb, d, sign) in &g.nb[..g.cnt as usize] {
                sum += self.p[nb as usize] + sign as f64 * gh[d as usize];
            }
            self.p[g.n as usize] = sum / g.cnt as f64;
        }
    }
}
