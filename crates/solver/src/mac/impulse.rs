//! A body force on part of the liquid: a velocity impulse on the faces of chosen cells. The
//! animator's forces reach MAC-class particles (massless markers the grid moves) this way.

use glam::DVec3;
use rayon::prelude::*;

use super::{MacGrid, FLUID};

impl MacGrid {
    /// Adds `dv` (m/s, the acceleration times the step) to every unknown face of the cells
    /// flagged in `cells` (flat, [`MacGrid::index`] order, ghosts included): component `a` of
    /// `dv` to the `a`-faces. A face between two flagged cells gets it once; wall and given faces
    /// keep their values. The next step's projection removes the divergent part, so the push acts
    /// as a body force on that region of the liquid. Returns the kinetic energy per unit density
    /// the impulse added before the projection, `Σ h³·(u·dv_a + dv_a²/2)` over the faces changed
    /// (m⁵/s², times `ρ` a work in J): the force's work on the faces' liquid, an upper bound of
    /// what the projection leaves of it.
    pub fn add_cell_impulse(&mut self, cells: &[bool], dv: DVec3) -> f64 {
        assert_eq!(
            cells.len(),
            self.kind.len(),
            "one flag per cell, ghosts included"
        );
        let mut energy = 0.0;
        for a in 0..3 {
            let sa = self.s[a];
            let (vel, face) = (&mut self.vel[a], &self.face[a]);
            let last = vel.len() - sa;
            let d = dv[a];
            // Face `n` of axis `a` lies between cell `n` and cell `n + s[a]`.
            let pushed = |n: usize| face[n] == FLUID && (cells[n] || cells[n + sa]);
            // Summed in fixed blocks before the change: the same for any thread count.
            let before = &*vel;
            energy += crate::particles::fixed_sum(last, |n| {
                if pushed(n) {
                    before[n] * d + 0.5 * d * d
                } else {
                    0.0
                }
            });
            vel[..last]
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(n, u)| {
                    if pushed(n) {
                        *u += d;
                    }
                });
        }
        energy * self.h.powi(3)
    }

    /// The number of cells, ghosts included (the length of every flat field).
    pub fn cell_count(&self) -> usize {
        self.kind.len()
    }
}
