//! The explicit momentum step: `F, G, H` (GDN98 §3.1.1, written once for the three components).

use super::topology::wall_condition;
use super::{MacGrid, FLUID, GHOST};
use glam::DVec3;
use rayon::prelude::*;

/// The two axes other than `a`.
#[inline]
pub(crate) fn others(a: usize) -> [usize; 2] {
    match a {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    }
}

impl MacGrid {
    /// `F_a = u_a + dt·(ν Δu_a − Σ_d (u_a u_d)_d + g_a)` on the unknown faces, `F_a = u_a`
    /// elsewhere (walls, given faces, ghosts).
    ///
    /// Advection, for component `a` at face `n` with `uc = u_a(n)`, along `a`:
    /// `[(ū⁺)² − (ū⁻)²]/h + γ[|ū⁺|(uc − u⁺)/2 − |ū⁻|(u⁻ − uc)/2]/h`, `ū± = (uc + u±)/2`; along
    /// `d ≠ a`: `[v̄⁺(uc + u⁺)/2 − v̄⁻(u⁻ + uc)/2]/h + γ[|v̄⁺|(uc − u⁺)/2 − |v̄⁻|(u⁻ − uc)/2]/h`,
    /// `v̄±` the `d`-velocity averaged onto the edge between the two faces. A tangential
    /// neighbour `u±` that is a ghost takes `2·u_wall − uc` (no slip) or `uc` (free slip).
    pub(crate) fn compute_fgh(&mut self, dt: f64, gamma: f64, g: DVec3) {
        let (s, n, slab) = (self.s, self.n, self.s[2]);
        let h = self.h;
        let inv_h = 1.0 / h;
        let nu_h2 = self.nu / (h * h);
        for a in 0..3 {
            let [b, c] = others(a);
            let sa = s[a];
            let ga = g[a];
            let (vel, face) = (&self.vel, &self.face[a]);
            let ua = &vel[a];
            let params = &self.params;
            self.fvel[a]
                .par_chunks_mut(slab)
                .enumerate()
                .for_each(|(k, out)| {
                    let base = k * slab;
                    if k == 0 || k > n[2] {
                        out.copy_from_slice(&ua[base..base + slab]);
                        return;
                    }
                    out[..s[1]].copy_from_slice(&ua[base..base + s[1]]);
                    let top = (n[1] + 1) * s[1];
                    out[top..].copy_from_slice(&ua[base + top..base + slab]);
                    for j in 1..=n[1] {
                        for i in 0..s[1] {
                            let l = i + s[1] * j;
                            let m = base + l;
                            let uc = ua[m];
                            if face[m] != FLUID {
                                out[l] = uc;
                                continue;
                            }
                            let cell = [i, j, k];
                            // along a
                            let up = ua[m + sa];
                            let um = ua[m - sa];
                            let ap = 0.5 * (uc + up);
                            let am = 0.5 * (um + uc);
                            let mut adv = ap * ap - am * am
                                + 0.5 * gamma * (ap.abs() * (uc - up) - am.abs() * (um - uc));
                            let mut lap = up + um - 2.0 * uc;
                            // along the two other axes
                            for d in [b, c] {
                                let sd = s[d];
                                let ud = &vel[d];
                                let vp = 0.5 * (ud[m] + ud[m + sa]);
                                let vm = 0.5 * (ud[m - sd] + ud[m + sa - sd]);
                                let mut tp = ua[m + sd];
                                if face[m + sd] == GHOST {
                                    let (free, wv) = wall_condition(n, params, cell, a, d, 1);
                                    tp = if free { uc } else { 2.0 * wv - uc };
                                }
                                let mut tm = ua[m - sd];
                                if face[m - sd] == GHOST {
                                    let (free, wv) = wall_condition(n, params, cell, a, d, -1);
                                    tm = if free { uc } else { 2.0 * wv - uc };
                                }
                                adv += 0.5
                                    * (vp * (uc + tp) - vm * (tm + uc)
                                        + gamma * (vp.abs() * (uc - tp) - vm.abs() * (tm - uc)));
                                lap += tp + tm - 2.0 * uc;
                            }
                            out[l] = uc + dt * (nu_h2 * lap - adv * inv_h + ga);
                        }
                    }
                });
        }
    }
}
