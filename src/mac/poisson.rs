//! The pressure Poisson system and its solvers: red-black SOR, and conjugate gradients
//! preconditioned by MIC(0) or by a multigrid V-cycle (`super::multigrid`).
//!
//! Unknowns are the fluid cells with at least one non-solid neighbour. Scaled by `h²`, the
//! equation of cell `c` reads `d_c·p_c − Σ_{fluid nb} p_nb = b_c`, `d_c` the number of non-solid
//! neighbours (solid faces are homogeneous Neumann: left out; prescribed neighbours are Dirichlet:
//! their pressure is in `b`). The matrix is symmetric positive semi-definite; a connected group of
//! unknowns that touches no prescribed cell is singular (constant null vector), and the solvers
//! work in the complement of that null space: the right-hand side's mean over the group is
//! removed, CG's preconditioned residual is projected, and the solution has zero mean over the
//! group.
//!
//! All stop when `‖b − A p‖₂ ≤ tol·‖b‖₂` on the true residual (SOR computes it after each of
//! its first 16 sweeps, then every 8th; CG confirms its recurrence residual before stopping);
//! `b = 0` gives `p = 0` at once. Vectors are full-grid sized and zero outside the system, so
//! stencils need no masks; every reduction sums per z-slab and then in slab order, so results
//! do not depend on thread scheduling (the MIC(0) blocks do depend on the thread count).
//!
//! MIC(0) is block-parallel: the z-slabs are split into one block per thread (at least 4 slabs
//! each) and the factor drops the couplings between blocks, so each block's triangular solves
//! run independently.

use super::multigrid::Multigrid;
use super::CellKind;
use rayon::prelude::*;

/// Outcome of one pressure solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveReport {
    /// SOR: red-black sweeps; PCG: CG iterations.
    pub iterations: usize,
    /// Final relative residual `‖b − A p‖₂ / ‖b‖₂` (0 when `b = 0`).
    pub residual: f64,
    pub converged: bool,
    /// `‖b‖₂` of the scaled system (`h²·div/dt` units), after removing closed groups' means.
    pub rhs_norm: f64,
}

/// MIC(0) parameters (Bridson, "Fluid Simulation for Computer Graphics"): modification weight τ
/// and the pivot safety threshold σ (a pivot below `σ·d` falls back to `d`, which keeps the
/// factor of the singular Neumann matrix positive).
const MIC_TAU: f64 = 0.97;
const MIC_SIGMA: f64 = 0.25;

/// `1/d` for `d = 0..=6`, with `1/0` taken as 0 (cells outside the system).
const INV: [f64; 7] = [0.0, 1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0];

/// The system's structure: interior size, strides, diagonal and connected groups.
pub(crate) struct System {
    n: [usize; 3],
    s: [usize; 3],
    /// Number of non-solid neighbours of each unknown, 0 elsewhere.
    pub(crate) diag: Vec<u8>,
    /// Group label of each unknown (u32::MAX elsewhere).
    comp: Vec<u32>,
    comp_count: Vec<usize>,
    comp_singular: Vec<bool>,
    n_singular: usize,
    /// z-slabs per MIC(0) block (the preconditioner drops couplings between blocks so that the
    /// blocks' triangular solves run in parallel).
    block_slabs: usize,
}

/// Preconditioner of the conjugate-gradient solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Precond {
    /// Modified incomplete Cholesky, block-parallel over z-slab groups.
    Mic,
    /// One multigrid V-cycle (falls back to `Mic` on grids too thin to coarsen).
    Multigrid,
}

/// Preconditioner state, built on first use after a topology change.
struct Preconditioners {
    prec: Vec<f64>,
    mic_ready: bool,
    mg: Option<Multigrid>,
    mg_ready: bool,
    use_mg: bool,
}

/// Work vectors of the solvers.
pub(crate) struct Poisson {
    pub(crate) sys: System,
    kind: Vec<CellKind>,
    pub(crate) b: Vec<f64>,
    r: Vec<f64>,
    zq: Vec<f64>,
    dir: Vec<f64>,
    pc: Preconditioners,
    pub(crate) slab_acc: Vec<f64>,
    comp_acc: Vec<f64>,
}

/// A raw pointer shared by the red-black sweeps; see `System::sor_half` for why this is sound.
#[derive(Clone, Copy)]
struct SharedMut(*mut f64);
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}
impl SharedMut {
    #[inline]
    fn get(self) -> *mut f64 {
        self.0
    }
}

impl Poisson {
    pub(crate) fn new(n: [usize; 3], s: [usize; 3], len: usize) -> Self {
        let z = || vec![0.0; len];
        Self {
            sys: System::new(n, s),
            kind: vec![CellKind::Solid; len],
            b: z(),
            r: z(),
            zq: z(),
            dir: z(),
            pc: Preconditioners {
                prec: Vec::new(),
                mic_ready: false,
                mg: None,
                mg_ready: false,
                use_mg: false,
            },
            slab_acc: Vec::with_capacity(n[2] + 2),
            comp_acc: Vec::new(),
        }
    }

    /// Rebuilds the structure from the cell flags; preconditioners are rebuilt on first use.
    pub(crate) fn build(&mut self, kind: &[CellKind]) {
        self.sys.build(kind);
        self.kind.copy_from_slice(kind);
        self.comp_acc = vec![0.0; self.sys.comp_count.len()];
        self.pc.mic_ready = false;
        self.pc.mg_ready = false;
        self.pc.mg = None;
    }

    /// Removes the group means from `b` and returns `‖b‖₂`.
    fn prepare_rhs(&mut self) -> f64 {
        let (sys, b) = (&self.sys, &mut self.b);
        sys.project_null(b, &mut self.comp_acc, &mut self.slab_acc);
        sys.dot(b, b, &mut self.slab_acc).sqrt()
    }

    /// Red-black SOR with relaxation `omega` on `x` (in: initial guess, zero outside the system).
    pub(crate) fn solve_sor(
        &mut self,
        x: &mut [f64],
        omega: f64,
        tol: f64,
        max_it: usize,
    ) -> SolveReport {
        let bn = self.prepare_rhs();
        if bn == 0.0 {
            x.par_iter_mut().for_each(|v| *v = 0.0);
            return SolveReport {
                iterations: 0,
                residual: 0.0,
                converged: true,
                rhs_norm: 0.0,
            };
        }
        let sys = &self.sys;
        let mut rel = sys.residual_norm(&self.b, x, &mut self.slab_acc) / bn;
        let mut it = 0;
        while rel > tol && it < max_it {
            it += 1;
            sys.sor_half(&self.b, x, omega, 0);
            sys.sor_half(&self.b, x, omega, 1);
            if it <= 16 || it % 8 == 0 || it == max_it {
                rel = sys.residual_norm(&self.b, x, &mut self.slab_acc) / bn;
            }
        }
        sys.project_null(x, &mut self.comp_acc, &mut self.slab_acc);
        SolveReport {
            iterations: it,
            residual: rel,
            converged: rel <= tol,
            rhs_norm: bn,
        }
    }

    /// Preconditioned conjugate gradients on `x` (in: initial guess).
    pub(crate) fn solve_pcg(
        &mut self,
        x: &mut [f64],
        tol: f64,
        max_it: usize,
        precond: Precond,
    ) -> SolveReport {
        let bn = self.prepare_rhs();
        if bn == 0.0 {
            x.par_iter_mut().for_each(|v| *v = 0.0);
            return SolveReport {
                iterations: 0,
                residual: 0.0,
                converged: true,
                rhs_norm: 0.0,
            };
        }
        self.pc.prepare(&self.sys, &self.kind, precond);
        let Poisson {
            sys,
            b,
            r,
            zq,
            dir,
            pc,
            slab_acc,
            comp_acc,
            ..
        } = self;
        let goal = tol * bn;
        let mut rn = sys.residual(b, x, r, slab_acc).sqrt();
        let mut it = 0;
        let mut converged = rn <= goal;
        // (Re)start: direction = preconditioned residual.
        let restart = |pc: &mut Preconditioners,
                       r: &mut Vec<f64>,
                       zq: &mut Vec<f64>,
                       dir: &mut Vec<f64>,
                       slab_acc: &mut Vec<f64>,
                       comp_acc: &mut Vec<f64>| {
            sys.project_null(r, comp_acc, slab_acc);
            pc.apply(sys, r, zq);
            sys.project_null(zq, comp_acc, slab_acc);
            dir.par_iter_mut()
                .zip(zq.par_iter())
                .for_each(|(d, &z)| *d = z);
            sys.dot(zq, r, slab_acc)
        };
        let mut rho = if converged {
            0.0
        } else {
            restart(pc, r, zq, dir, slab_acc, comp_acc)
        };
        while !converged && it < max_it {
            it += 1;
            let dq = sys.apply(dir, zq, slab_acc);
            if !(dq > 0.0 && rho > 0.0) {
                // Breakdown: the residual is at rounding level.
                rn = sys.residual(b, x, r, slab_acc).sqrt();
                converged = rn <= goal;
                break;
            }
            let alpha = rho / dq;
            let rr = sys.update_xr(x, r, dir, zq, alpha, slab_acc);
            if rr.sqrt() <= goal {
                // Confirm on the true residual; restart CG if recurrence drift fooled us.
                rn = sys.residual(b, x, r, slab_acc).sqrt();
                if rn <= goal {
                    converged = true;
                    break;
                }
                rho = restart(pc, r, zq, dir, slab_acc, comp_acc);
                continue;
            }
            pc.apply(sys, r, zq);
            sys.project_null(zq, comp_acc, slab_acc);
            let rho_new = sys.dot(zq, r, slab_acc);
            let beta = rho_new / rho;
            rho = rho_new;
            dir.par_iter_mut()
                .zip(zq.par_iter())
                .for_each(|(d, &z)| *d = z + beta * *d);
        }
        if !converged {
            rn = sys.residual(b, x, r, slab_acc).sqrt();
            converged = rn <= goal;
        }
        sys.project_null(x, comp_acc, slab_acc);
        SolveReport {
            iterations: it,
            residual: rn / bn,
            converged,
            rhs_norm: bn,
        }
    }
}

impl Preconditioners {
    /// Builds what `precond` needs if the topology changed since.
    fn prepare(&mut self, sys: &System, kind: &[CellKind], precond: Precond) {
        if precond == Precond::Multigrid && !self.mg_ready {
            self.mg = Multigrid::build(sys, kind);
            self.mg_ready = true;
        }
        let need_mic = precond == Precond::Mic || self.mg.is_none();
        if need_mic && !self.mic_ready {
            self.prec.resize(sys.diag.len(), 0.0);
            sys.mic_build(&mut self.prec);
            self.mic_ready = true;
        }
        self.use_mg = precond == Precond::Multigrid && self.mg.is_some();
    }

    fn apply(&mut self, sys: &System, r: &[f64], z: &mut [f64]) {
        match (&mut self.mg, self.use_mg) {
            (Some(mg), true) => mg.apply(sys, r, z),
            _ => sys.mic_apply(&self.prec, r, z),
        }
    }
}

impl System {
    pub(crate) fn new(n: [usize; 3], s: [usize; 3]) -> Self {
        let len = s[2] * (n[2] + 2);
        Self {
            n,
            s,
            diag: vec![0; len],
            comp: vec![u32::MAX; len],
            comp_count: Vec::new(),
            comp_singular: Vec::new(),
            n_singular: 0,
            block_slabs: n[2].max(1),
        }
    }

    pub(crate) fn dims(&self) -> [usize; 3] {
        self.n
    }

    pub(crate) fn strides(&self) -> [usize; 3] {
        self.s
    }

    /// Rebuilds the diagonal and the connected groups from the cell flags.
    pub(crate) fn build(&mut self, kind: &[CellKind]) {
        use CellKind::*;
        let sys = self;
        let (n, s) = (sys.n, sys.s);
        let offs = [s[0], s[1], s[2]];
        sys.diag.fill(0);
        for k in 1..=n[2] {
            for j in 1..=n[1] {
                for i in 1..=n[0] {
                    let c = i + s[1] * j + s[2] * k;
                    if kind[c] != Fluid {
                        continue;
                    }
                    let mut d = 0u8;
                    for o in offs {
                        d += (kind[c - o] != Solid) as u8 + (kind[c + o] != Solid) as u8;
                    }
                    sys.diag[c] = d;
                }
            }
        }
        // Connected groups of unknowns, and whether each touches a prescribed cell.
        sys.comp.fill(u32::MAX);
        sys.comp_count.clear();
        sys.comp_singular.clear();
        let mut stack = Vec::new();
        for start in 0..sys.diag.len() {
            if sys.diag[start] == 0 || sys.comp[start] != u32::MAX {
                continue;
            }
            let label = sys.comp_count.len() as u32;
            let mut count = 0;
            let mut dirichlet = false;
            sys.comp[start] = label;
            stack.push(start);
            while let Some(c) = stack.pop() {
                count += 1;
                for o in offs {
                    for nb in [c - o, c + o] {
                        if kind[nb] == Prescribed {
                            dirichlet = true;
                        }
                        if sys.diag[nb] != 0 && sys.comp[nb] == u32::MAX {
                            sys.comp[nb] = label;
                            stack.push(nb);
                        }
                    }
                }
            }
            sys.comp_count.push(count);
            sys.comp_singular.push(!dirichlet);
        }
        sys.n_singular = sys.comp_singular.iter().filter(|&&x| x).count();
        let blocks = rayon::current_num_threads().min((n[2] / 4).max(1)).max(1);
        sys.block_slabs = (n[2] + 2).div_ceil(blocks);
    }

    #[inline]
    pub(crate) fn slab(&self) -> usize {
        self.s[2]
    }

    /// `Σ a·b`, per slab then in slab order.
    fn dot(&self, a: &[f64], b: &[f64], acc: &mut Vec<f64>) -> f64 {
        let slab = self.slab();
        a.par_chunks(slab)
            .zip(b.par_chunks(slab))
            .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
            .collect_into_vec(acc);
        acc.iter().sum()
    }

    /// `y = A x`; returns `x·y`.
    fn apply(&self, x: &[f64], y: &mut [f64], acc: &mut Vec<f64>) -> f64 {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        y.par_chunks_mut(slab)
            .enumerate()
            .map(|(k, ys)| {
                if k == 0 || k > n[2] {
                    return 0.0;
                }
                let mut dot = 0.0;
                for j in 1..=n[1] {
                    let row = k * slab + j * s[1];
                    for i in 1..=n[0] {
                        let c = row + i;
                        let d = diag[c];
                        let m = (d != 0) as u8 as f64;
                        let v = m
                            * (d as f64 * x[c]
                                - (x[c - 1] + x[c + 1])
                                - (x[c - s[1]] + x[c + s[1]])
                                - (x[c - s[2]] + x[c + s[2]]));
                        ys[c - k * slab] = v;
                        dot += v * x[c];
                    }
                }
                dot
            })
            .collect_into_vec(acc);
        acc.iter().sum()
    }

    /// `r = b − A x`; returns `‖r‖²`.
    pub(crate) fn residual(&self, b: &[f64], x: &[f64], r: &mut [f64], acc: &mut Vec<f64>) -> f64 {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        r.par_chunks_mut(slab)
            .enumerate()
            .map(|(k, rs)| {
                if k == 0 || k > n[2] {
                    return 0.0;
                }
                let mut sum = 0.0;
                for j in 1..=n[1] {
                    let row = k * slab + j * s[1];
                    for i in 1..=n[0] {
                        let c = row + i;
                        let d = diag[c];
                        let m = (d != 0) as u8 as f64;
                        let v = m
                            * (b[c] - d as f64 * x[c]
                                + (x[c - 1] + x[c + 1])
                                + (x[c - s[1]] + x[c + s[1]])
                                + (x[c - s[2]] + x[c + s[2]]));
                        rs[c - k * slab] = v;
                        sum += v * v;
                    }
                }
                sum
            })
            .collect_into_vec(acc);
        acc.iter().sum()
    }

    /// `r = w ⊙ (b − A x)` (element-wise weights `w`), no norm.
    pub(crate) fn residual_weighted(&self, b: &[f64], x: &[f64], w: &[f64], r: &mut [f64]) {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        r.par_chunks_mut(slab).enumerate().for_each(|(k, rs)| {
            if k == 0 || k > n[2] {
                return;
            }
            for j in 1..=n[1] {
                let row = k * slab + j * s[1];
                for i in 1..=n[0] {
                    let c = row + i;
                    let d = diag[c];
                    rs[c - k * slab] = w[c]
                        * (b[c] - d as f64 * x[c]
                            + (x[c - 1] + x[c + 1])
                            + (x[c - s[1]] + x[c + s[1]])
                            + (x[c - s[2]] + x[c + s[2]]));
                }
            }
        });
    }

    /// `‖b − A x‖₂` without storing the residual.
    fn residual_norm(&self, b: &[f64], x: &[f64], acc: &mut Vec<f64>) -> f64 {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        (0..n[2] + 2)
            .into_par_iter()
            .map(|k| {
                if k == 0 || k > n[2] {
                    return 0.0;
                }
                let mut sum = 0.0;
                for j in 1..=n[1] {
                    let row = k * slab + j * s[1];
                    for i in 1..=n[0] {
                        let c = row + i;
                        let d = diag[c];
                        let m = (d != 0) as u8 as f64;
                        let v = m
                            * (b[c] - d as f64 * x[c]
                                + (x[c - 1] + x[c + 1])
                                + (x[c - s[1]] + x[c + s[1]])
                                + (x[c - s[2]] + x[c + s[2]]));
                        sum += v * v;
                    }
                }
                sum
            })
            .collect_into_vec(acc);
        acc.iter().sum::<f64>().sqrt()
    }

    /// `x += α·dir`, `r −= α·q`; returns `‖r‖²`.
    fn update_xr(
        &self,
        x: &mut [f64],
        r: &mut [f64],
        dir: &[f64],
        q: &[f64],
        alpha: f64,
        acc: &mut Vec<f64>,
    ) -> f64 {
        let slab = self.slab();
        x.par_chunks_mut(slab)
            .zip(r.par_chunks_mut(slab))
            .zip(dir.par_chunks(slab).zip(q.par_chunks(slab)))
            .map(|((xs, rs), (ds, qs))| {
                let mut sum = 0.0;
                for i in 0..xs.len() {
                    xs[i] += alpha * ds[i];
                    let v = rs[i] - alpha * qs[i];
                    rs[i] = v;
                    sum += v * v;
                }
                sum
            })
            .collect_into_vec(acc);
        acc.iter().sum()
    }

    /// Removes, in every singular group, the group mean of `v` from its unknowns.
    fn project_null(&self, v: &mut [f64], comp_acc: &mut [f64], acc: &mut Vec<f64>) {
        if self.n_singular == 0 {
            return;
        }
        let diag = &self.diag;
        if self.comp_count.len() == 1 {
            // One singular group: parallel mean over the unknowns (v is zero elsewhere).
            let slab = self.slab();
            v.par_chunks(slab)
                .map(|x| x.iter().sum::<f64>())
                .collect_into_vec(acc);
            let mean = acc.iter().sum::<f64>() / self.comp_count[0] as f64;
            v.par_iter_mut().zip(diag.par_iter()).for_each(|(x, &d)| {
                if d != 0 {
                    *x -= mean
                }
            });
            return;
        }
        comp_acc.fill(0.0);
        for (x, &c) in v.iter().zip(&self.comp) {
            if c != u32::MAX {
                comp_acc[c as usize] += x;
            }
        }
        for (g, m) in comp_acc.iter_mut().enumerate() {
            *m = if self.comp_singular[g] {
                *m / self.comp_count[g] as f64
            } else {
                0.0
            };
        }
        for (x, &c) in v.iter_mut().zip(&self.comp) {
            if c != u32::MAX {
                *x -= comp_acc[c as usize];
            }
        }
    }

    /// One colour of a red-black SOR sweep: cells with `(i + j + k) mod 2 = color`.
    pub(crate) fn sor_half(&self, b: &[f64], x: &mut [f64], omega: f64, color: usize) {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        assert_eq!(x.len(), diag.len());
        let ptr = SharedMut(x.as_mut_ptr());
        (1..=n[2]).into_par_iter().for_each(|k| {
            let x = ptr.get();
            for j in 1..=n[1] {
                let row = k * slab + j * s[1];
                let mut i = 1 + ((1 + j + k + color) & 1);
                while i <= n[0] {
                    let c = row + i;
                    let d = diag[c];
                    // SAFETY: `c` and its six neighbours are inside the array (interior cell,
                    // one ghost layer). This task writes only cells of colour `color` in slab k;
                    // it reads `c` itself and neighbours of the other colour. No task writes a
                    // cell of the other colour during this half-sweep, and no two tasks write the
                    // same cell (slabs are disjoint), so no access races with a write.
                    unsafe {
                        let nb = *x.add(c - 1)
                            + *x.add(c + 1)
                            + *x.add(c - s[1])
                            + *x.add(c + s[1])
                            + *x.add(c - s[2])
                            + *x.add(c + s[2]);
                        let xc = x.add(c);
                        *xc += omega * (b[c] + nb - d as f64 * *xc) * INV[d as usize];
                    }
                    i += 2;
                }
            }
        });
    }

    /// Block range of slabs `[start, end)` of block `blk`.
    fn block(&self, blk: usize) -> (usize, usize) {
        let start = blk * self.block_slabs;
        (start, (start + self.block_slabs).min(self.n[2] + 2))
    }

    /// MIC(0) factor: `prec = 1/sqrt(pivot)` per unknown, 0 elsewhere.
    fn mic_build(&self, prec: &mut [f64]) {
        let (n, s, slab) = (self.n, self.s, self.slab());
        let diag = &self.diag;
        let m = |c: usize| (diag[c] != 0) as u8 as f64;
        prec.fill(0.0);
        prec.par_chunks_mut(self.block_slabs * slab)
            .enumerate()
            .for_each(|(blk, pc)| {
                let (k0, k1) = self.block(blk);
                let base = k0 * slab;
                for k in k0.max(1)..k1.min(n[2] + 1) {
                    let zlo = k > k0;
                    let zhi = (k + 1 < k1) as u8 as f64;
                    for j in 1..=n[1] {
                        for i in 1..=n[0] {
                            let c = k * slab + j * s[1] + i;
                            let d = diag[c];
                            if d == 0 {
                                continue;
                            }
                            let l = c - base;
                            let mut e = d as f64;
                            let px = pc[l - 1];
                            e -= px
                                * px
                                * (1.0 + MIC_TAU * (m(c - 1 + s[1]) + zhi * m(c - 1 + s[2])));
                            let py = pc[l - s[1]];
                            e -= py
                                * py
                                * (1.0 + MIC_TAU * (m(c - s[1] + 1) + zhi * m(c - s[1] + s[2])));
                            if zlo {
                                let pz = pc[l - s[2]];
                                e -= pz
                                    * pz
                                    * (1.0 + MIC_TAU * (m(c - s[2] + 1) + m(c - s[2] + s[1])));
                            }
                            if e < MIC_SIGMA * d as f64 {
                                e = d as f64;
                            }
                            pc[l] = 1.0 / e.sqrt();
                        }
                    }
                }
            });
    }

    /// `z = (L Lᵀ)⁻¹ r` with the MIC(0) factor, per block in parallel.
    fn mic_apply(&self, prec: &[f64], r: &[f64], z: &mut [f64]) {
        let (n, s, slab) = (self.n, self.s, self.slab());
        z.par_chunks_mut(self.block_slabs * slab)
            .enumerate()
            .for_each(|(blk, zc)| {
                let (k0, k1) = self.block(blk);
                let base = k0 * slab;
                let kl = k0.max(1);
                let kh = k1.min(n[2] + 1);
                // forward: L q = r
                for k in kl..kh {
                    let zlo = k > k0;
                    for j in 1..=n[1] {
                        for i in 1..=n[0] {
                            let c = k * slab + j * s[1] + i;
                            let l = c - base;
                            let mut t =
                                r[c] + prec[c - 1] * zc[l - 1] + prec[c - s[1]] * zc[l - s[1]];
                            if zlo {
                                t += prec[c - s[2]] * zc[l - s[2]];
                            }
                            zc[l] = t * prec[c];
                        }
                    }
                }
                // backward: Lᵀ z = q
                for k in (kl..kh).rev() {
                    let zhi = k + 1 < k1;
                    for j in (1..=n[1]).rev() {
                        for i in (1..=n[0]).rev() {
                            let c = k * slab + j * s[1] + i;
                            let l = c - base;
                            let pc = prec[c];
                            let mut t = zc[l + 1] + zc[l + s[1]];
                            if zhi {
                                t += zc[l + s[2]];
                            }
                            zc[l] = (zc[l] + pc * t) * pc;
                        }
                    }
                }
            });
    }
}
