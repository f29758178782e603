//! The pressure Poisson equation's linear system: its structure on the grid (strides, each
//! unknown's diagonal, the connected groups and which are singular) and the kernels the solvers
//! share (matrix-vector product, red-black SOR half-sweeps, MIC(0) factor and solves, reductions).
//! The solvers ([`super::poisson`]) and the multigrid preconditioner ([`super::multigrid`]) both
//! build on it, so it sits below them.

use super::CellKind;
use rayon::prelude::*;

/// MIC(0) parameters (Bridson, "Fluid Simulation for Computer Graphics"): modification weight τ
/// and the pivot safety threshold σ (a pivot below `σ·d` falls back to `d`, which keeps the
/// factor of the singular Neumann matrix positive).
const MIC_TAU: f64 = 0.97;
const MIC_SIGMA: f64 = 0.25;

/// `1/d` for `d = 0..=6`, with `1/0` taken as 0 (cells outside the system).
const INV: [f64; 7] = [0.0, 1.0, 0.5, 1.0 / 3.0, 0.25, 0.2, 1.0 / 6.0];

/// The system's structure: interior size, strides, diagonal and connected groups.
pub(crate) struct System {
    pub(super) n: [usize; 3],
    pub(super) s: [usize; 3],
    /// Number of non-solid neighbours of each unknown, 0 elsewhere.
    pub(crate) diag: Vec<u8>,
    /// Group label of each unknown (u32::MAX elsewhere).
    pub(super) comp: Vec<u32>,
    pub(super) comp_count: Vec<usize>,
    pub(super) comp_singular: Vec<bool>,
    pub(super) n_singular: usize,
    /// z-slabs per MIC(0) block (the preconditioner drops couplings between blocks so that the
    /// blocks' triangular solves run in parallel).
    pub(super) block_slabs: usize,
}

/// A raw pointer shared by the red-black sweeps; see `System::sor_half` for why this is sound.
#[derive(Clone, Copy)]
struct SharedMut(*mut f64);
unsafe impl Send for SharedMut {}
unsafe impl Sync for SharedMut {}
impl SharedMut {
    #[inline]
    pub(super) fn get(self) -> *mut f64 {
        self.0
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
    pub(super) fn dot(&self, a: &[f64], b: &[f64], acc: &mut Vec<f64>) -> f64 {
        let slab = self.slab();
        a.par_chunks(slab)
            .zip(b.par_chunks(slab))
            .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
            .collect_into_vec(acc);
        acc.iter().sum()
    }

    /// `y = A x`; returns `x·y`.
    pub(super) fn apply(&self, x: &[f64], y: &mut [f64], acc: &mut Vec<f64>) -> f64 {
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
    pub(super) fn residual_norm(&self, b: &[f64], x: &[f64], acc: &mut Vec<f64>) -> f64 {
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
    pub(super) fn update_xr(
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
    pub(super) fn project_null(&self, v: &mut [f64], comp_acc: &mut [f64], acc: &mut Vec<f64>) {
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
    pub(super) fn block(&self, blk: usize) -> (usize, usize) {
        let start = blk * self.block_slabs;
        (start, (start + self.block_slabs).min(self.n[2] + 2))
    }

    /// MIC(0) factor: `prec = 1/sqrt(pivot)` per unknown, 0 elsewhere.
    pub(super) fn mic_build(&self, prec: &mut [f64]) {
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
    pub(super) fn mic_apply(&self, prec: &[f64], r: &[f64], z: &mut [f64]) {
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
