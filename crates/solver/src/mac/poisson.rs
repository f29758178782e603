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
use super::system::System;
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
