//! Geometric multigrid V-cycle, the preconditioner of `poisson = "mgpcg"` (after McAdams,
//! Sifakis & Teran 2010, "A parallel multigrid Poisson solver for fluids simulation on large
//! grids").
//!
//! - Coarsening by 2 in every axis (`n_c = ⌈n/2⌉`) while every axis keeps at least 2 cells. A
//!   coarse cell is prescribed (Dirichlet) if any of its children is, else an unknown if any child
//!   is, else solid; its operator is the same 7-point stencil rediscretised on the coarse flags.
//! - Prolongation `P`: trilinear between cell centres (1-D weights 3/4, 1/4), the weights of solid
//!   coarse cells handed to the others (Neumann walls; prescribed coarse cells keep theirs with
//!   value 0, Dirichlet); restriction `R = Pᵀ/8`; the coarse right-hand side is `4·R r` (the
//!   stencils are scaled by the square of their own cell size).
//! - Smoother: red-black Gauss–Seidel, `PRE` sweeps red→black before the coarse correction and as
//!   many black→red after it; the coarsest level runs `COARSE` symmetric sweep pairs.
//!
//! Pre- and post-smoothing are adjoint and `R ∝ Pᵀ`, so the V-cycle is a fixed symmetric
//! positive-definite operator, as conjugate gradients needs.

use super::system::System;
use super::CellKind;
use rayon::prelude::*;

/// Red-black Gauss–Seidel sweeps before (and after) the coarse correction.
const PRE: usize = 2;
/// 1-D prolongation weights: parent, other neighbour.
const W_PARENT: f64 = 0.75;
const W_OTHER: f64 = 0.25;
/// 1-D restriction weights over fine cells `2I−2 .. 2I+1` (transpose of the prolongation).
const W_R: [f64; 4] = [0.25, 0.75, 0.75, 0.25];

struct Level {
    sys: System,
    /// Prolongation normalisation of this level's cells from the next coarser level (unused on
    /// the coarsest).
    pnorm: Vec<f64>,
    x: Vec<f64>,
    b: Vec<f64>,
    /// Weighted residual `pnorm ⊙ (b − A x)`, the restriction's input.
    r: Vec<f64>,
    /// Row buffers of the transfers to and from the next coarser level, one per slab.
    lines: Lines,
}

/// Per-slab row buffers: restriction rows (fine length, one per coarse slab) and prolongation
/// rows (coarse length, one per fine slab), so the transfers allocate nothing.
struct Lines {
    restrict: Vec<f64>,
    restrict_len: usize,
    prolong: Vec<f64>,
    prolong_len: usize,
}

impl Lines {
    fn new(fine: &System, coarse: &System) -> Self {
        let (nf, nc) = (fine.dims(), coarse.dims());
        let restrict_len = nf[0] + 2;
        let prolong_len = nc[0] + 2;
        Self {
            restrict: vec![0.0; restrict_len * (nc[2] + 2)],
            restrict_len,
            prolong: vec![0.0; prolong_len * (nf[2] + 2)],
            prolong_len,
        }
    }
}

pub(crate) struct Multigrid {
    /// Coarse levels, finest first (the fine level is the caller's system).
    levels: Vec<Level>,
    /// Weighted residual on the fine level.
    fine_r: Vec<f64>,
    /// Prolongation normalisation of the fine level's cells.
    fine_pnorm: Vec<f64>,
    fine_lines: Lines,
    /// Symmetric sweep pairs on the coarsest level.
    coarse_sweeps: usize,
}

impl Multigrid {
    /// The hierarchy under `fine`, or `None` when the grid is too thin for even one coarse level
    /// (an axis with fewer than 3 cells).
    pub(crate) fn build(fine: &System, fine_kind: &[CellKind]) -> Option<Self> {
        let mut systems: Vec<System> = Vec::new();
        let mut kinds: Vec<Vec<CellKind>> = Vec::new();
        loop {
            let (prev, prev_kind) = match systems.last() {
                Some(sys) => (sys, kinds.last().unwrap().as_slice()),
                None => (fine, fine_kind),
            };
            let (n, s) = (prev.dims(), prev.strides());
            let nc = [n[0].div_ceil(2), n[1].div_ceil(2), n[2].div_ceil(2)];
            if nc.iter().any(|&c| c < 2) {
                break;
            }
            let sc = [1, nc[0] + 2, (nc[0] + 2) * (nc[1] + 2)];
            let mut ck = vec![CellKind::Solid; sc[2] * (nc[2] + 2)];
            for kc in 1..=nc[2] {
                for jc in 1..=nc[1] {
                    for ic in 1..=nc[0] {
                        let mut any_prescribed = false;
                        let mut any_unknown = false;
                        for k in [2 * kc - 1, 2 * kc].into_iter().filter(|&k| k <= n[2]) {
                            for j in [2 * jc - 1, 2 * jc].into_iter().filter(|&j| j <= n[1]) {
                                for i in [2 * ic - 1, 2 * ic].into_iter().filter(|&i| i <= n[0]) {
                                    let f = i + s[1] * j + s[2] * k;
                                    any_prescribed |= prev_kind[f] == CellKind::Prescribed;
                                    any_unknown |= prev.diag[f] != 0;
                                }
                            }
                        }
                        ck[ic + sc[1] * jc + sc[2] * kc] = if any_prescribed {
                            CellKind::Prescribed
                        } else if any_unknown {
                            CellKind::Fluid
                        } else {
                            CellKind::Solid
                        };
                    }
                }
            }
            let mut sys = System::new(nc, sc);
            sys.build(&ck);
            systems.push(sys);
            kinds.push(ck);
        }
        if systems.is_empty() {
            return None;
        }
        let fine_pnorm = prolongation_norm(fine, &systems[0], &kinds[0]);
        let fine_lines = Lines::new(fine, &systems[0]);
        let transfers: Vec<(Vec<f64>, Lines)> = (0..systems.len())
            .map(|l| match systems.get(l + 1) {
                Some(next) => (
                    prolongation_norm(&systems[l], next, &kinds[l + 1]),
                    Lines::new(&systems[l], next),
                ),
                None => (Vec::new(), Lines::new(&systems[l], &systems[l])),
            })
            .collect();
        let levels: Vec<Level> = systems
            .into_iter()
            .zip(transfers)
            .map(|(sys, (pnorm, lines))| {
                let len = sys.diag.len();
                Level {
                    sys,
                    pnorm,
                    x: vec![0.0; len],
                    b: vec![0.0; len],
                    r: vec![0.0; len],
                    lines,
                }
            })
            .collect();
        let coarsest = levels.last().unwrap().sys.dims();
        Some(Self {
            levels,
            fine_r: vec![0.0; fine.diag.len()],
            fine_pnorm,
            fine_lines,
            coarse_sweeps: 2 * coarsest.iter().copied().max().unwrap_or(1),
        })
    }

    /// `z = B r`: one V-cycle from a zero initial guess.
    pub(crate) fn apply(&mut self, fine: &System, r: &[f64], z: &mut [f64]) {
        z.par_iter_mut().for_each(|v| *v = 0.0);
        for _ in 0..PRE {
            fine.sor_half(r, z, 1.0, 0);
            fine.sor_half(r, z, 1.0, 1);
        }
        fine.residual_weighted(r, z, &self.fine_pnorm, &mut self.fine_r);
        let l0 = &mut self.levels[0];
        restrict(fine, &self.fine_r, &l0.sys, &mut l0.b, &mut self.fine_lines);
        vcycle(&mut self.levels, self.coarse_sweeps);
        let l0 = &self.levels[0];
        prolong_add(
            &l0.sys,
            &l0.x,
            fine,
            &self.fine_pnorm,
            z,
            &mut self.fine_lines,
        );
        for _ in 0..PRE {
            fine.sor_half(r, z, 1.0, 1);
            fine.sor_half(r, z, 1.0, 0);
        }
    }
}

fn vcycle(levels: &mut [Level], coarse_sweeps: usize) {
    let (cur, rest) = levels.split_first_mut().expect("at least one level");
    cur.x.par_iter_mut().for_each(|v| *v = 0.0);
    if rest.is_empty() {
        for _ in 0..coarse_sweeps {
            cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 0);
            cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 1);
        }
        for _ in 0..coarse_sweeps {
            cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 1);
            cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 0);
        }
        return;
    }
    for _ in 0..PRE {
        cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 0);
        cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 1);
    }
    cur.sys
        .residual_weighted(&cur.b, &cur.x, &cur.pnorm, &mut cur.r);
    restrict(
        &cur.sys,
        &cur.r,
        &rest[0].sys,
        &mut rest[0].b,
        &mut cur.lines,
    );
    vcycle(rest, coarse_sweeps);
    prolong_add(
        &rest[0].sys,
        &rest[0].x,
        &cur.sys,
        &cur.pnorm,
        &mut cur.x,
        &mut cur.lines,
    );
    for _ in 0..PRE {
        cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 1);
        cur.sys.sor_half(&cur.b, &mut cur.x, 1.0, 0);
    }
}

/// `bc = 4·R r = ½·Pᵀ r` on the coarse unknowns, `rw = pnorm ⊙ r` the weighted fine residual.
/// Per coarse row: the 4 × 4 fine rows of its window summed into one line, then the x-stencil.
fn restrict(fine: &System, rw: &[f64], coarse: &System, bc: &mut [f64], lines: &mut Lines) {
    let (nf, sf) = (fine.dims(), fine.strides());
    let (nc, sc) = (coarse.dims(), coarse.strides());
    let cdiag = &coarse.diag;
    let ll = lines.restrict_len;
    bc.par_chunks_mut(sc[2])
        .zip(lines.restrict.par_chunks_mut(ll))
        .enumerate()
        .for_each(|(kc, (bs, line))| {
            if kc == 0 || kc > nc[2] {
                return;
            }
            for jc in 1..=nc[1] {
                line.fill(0.0);
                for (dk, wk) in W_R.iter().enumerate() {
                    let k = 2 * kc + dk - 2;
                    if k > nf[2] + 1 {
                        continue;
                    }
                    for (dj, wj) in W_R.iter().enumerate() {
                        let j = 2 * jc + dj - 2;
                        if j > nf[1] + 1 {
                            continue;
                        }
                        let w = wk * wj;
                        let row = &rw[sf[1] * j + sf[2] * k..][..ll];
                        for (a, &v) in line.iter_mut().zip(row) {
                            *a += w * v;
                        }
                    }
                }
                for ic in 1..=nc[0] {
                    let l = ic + sc[1] * jc;
                    if cdiag[l + sc[2] * kc] == 0 {
                        bs[l] = 0.0;
                        continue;
                    }
                    let i0 = 2 * ic - 2;
                    let mut sum = W_R[0] * line[i0] + W_R[1] * line[i0 + 1] + W_R[2] * line[i0 + 2];
                    if i0 + 3 < ll {
                        sum += W_R[3] * line[i0 + 3];
                    }
                    bs[l] = 0.5 * sum;
                }
            }
        });
}

/// Parent and other coarse neighbour of fine index `i` (1-based interior).
#[inline]
fn parents(i: usize) -> (usize, usize) {
    let p = i.div_ceil(2);
    (p, if i % 2 == 1 { p - 1 } else { p + 1 })
}

/// Per fine unknown, `1 / Σ w` over its eight coarse interpolation cells that are not solid
/// (0 if all are): the weights of solid coarse cells go to the others, so that the correction
/// is not pulled towards 0 at Neumann walls, while prescribed (Dirichlet) coarse cells keep
/// their weight with value 0.
fn prolongation_norm(fine: &System, coarse: &System, ckind: &[CellKind]) -> Vec<f64> {
    let (nf, sf) = (fine.dims(), fine.strides());
    let sc = coarse.strides();
    let mut out = vec![0.0; fine.diag.len()];
    for k in 1..=nf[2] {
        let (kp, ko) = parents(k);
        for j in 1..=nf[1] {
            let (jp, jo) = parents(j);
            for i in 1..=nf[0] {
                let f = i + sf[1] * j + sf[2] * k;
                if fine.diag[f] == 0 {
                    continue;
                }
                let (ip, io) = parents(i);
                let mut sum = 0.0;
                for (kc, wk) in [(kp, W_PARENT), (ko, W_OTHER)] {
                    for (jc, wj) in [(jp, W_PARENT), (jo, W_OTHER)] {
                        for (ic, wi) in [(ip, W_PARENT), (io, W_OTHER)] {
                            if ckind[ic + sc[1] * jc + sc[2] * kc] != CellKind::Solid {
                                sum += wk * wj * wi;
                            }
                        }
                    }
                }
                out[f] = if sum > 0.0 { 1.0 / sum } else { 0.0 };
            }
        }
    }
    out
}

/// `xf += pnorm ⊙ P xc` on the fine unknowns. Per fine row: the 2 × 2 coarse rows it draws on
/// combined into one line, then the x-stencil.
fn prolong_add(
    coarse: &System,
    xc: &[f64],
    fine: &System,
    pnorm: &[f64],
    xf: &mut [f64],
    lines: &mut Lines,
) {
    let (nf, sf) = (fine.dims(), fine.strides());
    let sc = coarse.strides();
    let ll = lines.prolong_len;
    xf.par_chunks_mut(sf[2])
        .zip(lines.prolong.par_chunks_mut(ll))
        .enumerate()
        .for_each(|(k, (xs, line))| {
            if k == 0 || k > nf[2] {
                return;
            }
            let (kp, ko) = parents(k);
            for j in 1..=nf[1] {
                let (jp, jo) = parents(j);
                let r = |jc: usize, kc: usize| &xc[sc[1] * jc + sc[2] * kc..][..ll];
                let (a, b, c, d) = (r(jp, kp), r(jo, kp), r(jp, ko), r(jo, ko));
                const PP: f64 = W_PARENT * W_PARENT;
                const PO: f64 = W_PARENT * W_OTHER;
                const OO: f64 = W_OTHER * W_OTHER;
                for (i, l) in line.iter_mut().enumerate() {
                    *l = PP * a[i] + PO * (b[i] + c[i]) + OO * d[i];
                }
                let row = sf[1] * j;
                let pn = &pnorm[row + sf[2] * k..];
                for i in 1..=nf[0] {
                    let w = pn[i];
                    if w == 0.0 {
                        continue;
                    }
                    let (ip, io) = parents(i);
                    xs[row + i] += w * (W_PARENT * line[ip] + W_OTHER * line[io]);
                }
            }
        });
}
