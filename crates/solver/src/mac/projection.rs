//! The pressure projection of a MAC step (steps 3 and 4 of [`MacGrid::step`]): the Poisson
//! equation's right-hand side from the intermediate velocities' divergence, its solution, the
//! interface velocities and pressure level of the mixed model, the velocity correction, and the
//! divergence left after it.

use super::*;

impl MacGrid {
    /// Right-hand side `b = −(h²/dt)·div F + Σ p(prescribed neighbours)` into the Poisson
    /// system; returns `‖div F‖₂` over the fluid cells.
    pub(super) fn build_rhs(&mut self, dt: f64) -> f64 {
        let (s, n, slab) = (self.s, self.n, self.s[2]);
        let scale = -self.h / dt;
        let inv_h = 1.0 / self.h;
        let [f0, f1, f2] = &self.fvel;
        let diag = &self.poisson.sys.diag;
        let b = &mut self.poisson.b;
        b.par_chunks_mut(slab)
            .enumerate()
            .map(|(k, bs)| {
                let mut acc = 0.0;
                if k == 0 || k > n[2] {
                    return acc;
                }
                for j in 1..=n[1] {
                    for i in 1..=n[0] {
                        let l = i + s[1] * j;
                        let c = l + k * slab;
                        if diag[c] == 0 {
                            bs[l] = 0.0;
                            continue;
                        }
                        let d = (f0[c] - f0[c - s[0]])
                            + (f1[c] - f1[c - s[1]])
                            + (f2[c] - f2[c - s[2]]);
                        acc += d * d;
                        bs[l] = scale * d;
                    }
                }
                acc * inv_h * inv_h
            })
            .collect_into_vec(&mut self.poisson.slab_acc);
        let div_l2 = self.poisson.slab_acc.iter().sum::<f64>().sqrt();
        if self.velocity_interface {
            return div_l2;
        }
        for c in &self.prescribed {
            for sa in s {
                for nb in [c.n - sa, c.n + sa] {
                    if self.poisson.sys.diag[nb] != 0 {
                        self.poisson.b[nb] += c.value.p;
                    }
                }
            }
        }
        div_l2
    }

    pub(super) fn solve_pressure(&mut self) -> poisson::SolveReport {
        // The unknowns live in `p`: zero outside the system for the solvers' stencils.
        let diag = &self.poisson.sys.diag;
        self.p
            .par_iter_mut()
            .zip(diag.par_iter())
            .for_each(|(p, &d)| {
                if d == 0 {
                    *p = 0.0
                }
            });
        let prm = &self.params;
        let report = match prm.poisson {
            PoissonSolver::Sor => self.poisson.solve_sor(
                &mut self.p,
                prm.sor_omega,
                prm.tolerance,
                prm.max_iterations,
            ),
            PoissonSolver::Pcg => self.poisson.solve_pcg(
                &mut self.p,
                prm.tolerance,
                prm.max_iterations,
                poisson::Precond::Mic,
            ),
            PoissonSolver::Mgpcg => self.poisson.solve_pcg(
                &mut self.p,
                prm.tolerance,
                prm.max_iterations,
                poisson::Precond::Multigrid,
            ),
        };
        for c in &self.prescribed {
            self.p[c.n] = c.value.p;
        }
        if self.velocity_interface {
            self.level_pressure();
        }
        report
    }

    /// The faces between a fluid cell and a prescribed cell: (axis, face index, fluid cell,
    /// prescribed cell, +1 when the prescribed cell lies on the face's +axis side, else −1).
    fn interface_faces(&self) -> impl Iterator<Item = (usize, usize, usize, usize, f64)> + '_ {
        self.prescribed.iter().flat_map(move |c| {
            (0..3).flat_map(move |a| {
                let sa = self.s[a];
                let below = (c.n >= sa && self.kind[c.n - sa] == CellKind::Fluid).then_some((
                    a,
                    c.n - sa,
                    c.n - sa,
                    c.n,
                    1.0,
                ));
                let above = (c.n + sa < self.kind.len() && self.kind[c.n + sa] == CellKind::Fluid)
                    .then_some((a, c.n, c.n + sa, c.n, -1.0));
                below.into_iter().chain(above)
            })
        })
    }

    /// Velocity interface: the given normal velocities on the fluid–prescribed faces, less the
    /// mean outward flux of each connected fluid region over its own interface faces, so that
    /// every region stays divergence-free (a mixed grid whose band hands columns to SPH may be
    /// several pools, each with its own interface).
    pub(super) fn apply_interface_velocities(&mut self) {
        let (s, kind, pres) = (self.s, &self.kind, &self.prescribed);
        let comp = &self.poisson.sys.comp;
        let len = kind.len();
        let acc = &mut self.region_acc;
        acc.clear();
        acc.resize(self.poisson.sys.comp_count.len(), [0.0; 2]);
        let mut add = |fluid: usize, flux: f64| {
            let r = comp[fluid];
            if r != u32::MAX {
                let a = &mut acc[r as usize];
                a[0] += flux;
                a[1] += 1.0;
            }
        };
        for c in pres {
            for (a, &sa) in s.iter().enumerate() {
                if c.n >= sa && kind[c.n - sa] == CellKind::Fluid {
                    add(c.n - sa, c.value.lower[a]);
                }
                if c.n + sa < len && kind[c.n + sa] == CellKind::Fluid {
                    add(c.n + sa, -c.value.upper[a]);
                }
            }
        }
        for a in acc.iter_mut() {
            a[0] = if a[1] > 0.0 { a[0] / a[1] } else { 0.0 };
        }
        let mean = |fluid: usize| match comp[fluid] {
            u32::MAX => 0.0,
            r => acc[r as usize][0],
        };
        let vel = &mut self.vel;
        for c in pres {
            for (a, &sa) in s.iter().enumerate() {
                if c.n >= sa && kind[c.n - sa] == CellKind::Fluid {
                    vel[a][c.n - sa] = c.value.lower[a] - mean(c.n - sa);
                }
                if c.n + sa < len && kind[c.n + sa] == CellKind::Fluid {
                    vel[a][c.n] = c.value.upper[a] + mean(c.n + sa);
                }
            }
        }
    }

    /// Velocity interface: shift each connected fluid region's pressure to the level of the
    /// prescribed pressures on its own interface faces.
    fn level_pressure(&mut self) {
        let g = self.body_accel;
        let regions = self.poisson.sys.comp_count.len();
        let mut acc = std::mem::take(&mut self.region_acc);
        acc.clear();
        acc.resize(regions, [0.0; 2]);
        let comp = &self.poisson.sys.comp;
        for (a, _, fc, q, sign) in self.interface_faces() {
            let r = comp[fc];
            if r != u32::MAX {
                let e = &mut acc[r as usize];
                e[0] += self.p[q] - (self.p[fc] + sign * g[a] * self.h);
                e[1] += 1.0;
            }
        }
        if acc.iter().any(|e| e[1] > 0.0) {
            for e in acc.iter_mut() {
                e[0] = if e[1] > 0.0 { e[0] / e[1] } else { 0.0 };
            }
            let shifts = &acc;
            self.p
                .par_iter_mut()
                .zip(comp.par_iter())
                .for_each(|(p, &r)| {
                    if r != u32::MAX {
                        *p += shifts[r as usize][0];
                    }
                });
        }
        self.region_acc = acc;
    }

    /// `u = F − dt/h·(p(i+1) − p(i))` on the unknown faces; other faces keep their values.
    pub(super) fn project(&mut self, dt: f64) {
        let (s, n, slab) = (self.s, self.n, self.s[2]);
        let c = dt / self.h;
        let p = &self.p;
        for a in 0..3 {
            let sa = s[a];
            let (f, face) = (&self.fvel[a], &self.face[a]);
            self.vel[a]
                .par_chunks_mut(slab)
                .enumerate()
                .for_each(|(k, us)| {
                    if k == 0 || k > n[2] {
                        return;
                    }
                    for j in 1..=n[1] {
                        for i in 1..=n[0] {
                            let l = i + s[1] * j;
                            let m = l + k * slab;
                            if face[m] == FLUID {
                                us[l] = f[m] - c * (p[m + sa] - p[m]);
                            }
                        }
                    }
                });
        }
    }

    /// Discrete divergence of cell `(i, j, k)`, 1/s.
    pub fn divergence(&self, i: usize, j: usize, k: usize) -> f64 {
        let c = self.index(i, j, k);
        let s = self.s;
        let [u, v, w] = &self.vel;
        ((u[c] - u[c - s[0]]) + (v[c] - v[c - s[1]]) + (w[c] - w[c - s[2]])) / self.h
    }

    /// `max |div u|` over the fluid cells, 1/s.
    pub fn max_divergence(&self) -> f64 {
        self.max_divergence_cell().map_or(0.0, |(_, d)| d.abs())
    }

    /// The fluid cell with the largest `|div u|` (the first in index order on a tie) and its
    /// divergence, signed, 1/s; `None` without fluid cells.
    pub fn max_divergence_cell(&self) -> Option<([usize; 3], f64)> {
        let (s, n, slab) = (self.s, self.n, self.s[2]);
        let [u, v, w] = &self.vel;
        let kind = &self.kind;
        // (|d|, flat index, d), d unscaled; a NaN never wins a comparison.
        let better = |a: (f64, usize, f64), b: (f64, usize, f64)| {
            if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                b
            } else {
                a
            }
        };
        let none = (-1.0, usize::MAX, 0.0);
        let (m, c, d) = (1..=n[2])
            .into_par_iter()
            .map(|k| {
                let mut best = none;
                for j in 1..=n[1] {
                    for i in 1..=n[0] {
                        let c = i + s[1] * j + k * slab;
                        if kind[c] == CellKind::Fluid {
                            let d =
                                (u[c] - u[c - s[0]]) + (v[c] - v[c - s[1]]) + (w[c] - w[c - s[2]]);
                            best = better(best, (d.abs(), c, d));
                        }
                    }
                }
                best
            })
            .reduce(|| none, better);
        (m >= 0.0).then(|| ([c % s[1], (c % slab) / s[1], c / slab], d * (1.0 / self.h)))
    }

    /// Kinetic energy per unit density, `½ Σ u² h³` over the unknown faces, m⁵/s².
    pub fn kinetic_energy(&self) -> f64 {
        let h3 = self.h.powi(3);
        (0..3)
            .map(|a| {
                let (vel, face) = (&self.vel[a], &self.face[a]);
                crate::particles::fixed_sum(vel.len(), |i| {
                    if face[i] == FLUID {
                        vel[i] * vel[i]
                    } else {
                        0.0
                    }
                })
            })
            .sum::<f64>()
            * 0.5
            * h3
    }

    /// The power the moving lid puts into the liquid, per unit density, m⁵/s³: the wall's shear
    /// stress `ν (U − u)/(h/2)` on the top row's tangential faces (`u` their velocity, `h/2`
    /// under the lid) times the lid's velocity `U` and the face's area `h²`, summed. The scheme's
    /// own wall term, `ν (u_ghost − u)/h` with `u_ghost = 2U − u`, gives the liquid
    /// `2νh·u·(U − u)` a face, which falls short of this by `2νh·(U − u)² ≥ 0`, the part the wall's
    /// layer dissipates: an energy budget that adds this power bounds the grid's energy from
    /// above. 0 without a moving lid.
    pub fn lid_power(&self) -> f64 {
        let lid = self.params.lid_velocity;
        if lid.iter().all(|&c| c == 0.0) {
            return 0.0;
        }
        let [nx, ny, nz] = self.n;
        let mut sum = 0.0;
        for a in [0, 2] {
            if lid[a] == 0.0 {
                continue;
            }
            for k in 1..=nz {
                for i in 1..=nx {
                    let n = self.index(i, ny, k);
                    if self.face[a][n] == FLUID {
                        sum += lid[a] * (lid[a] - self.vel[a][n]);
                    }
                }
            }
        }
        2.0 * self.nu * self.h * sum
    }
}
