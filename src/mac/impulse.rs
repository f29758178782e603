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
    /// as a body force on that region of the liquid. Returns the number of faces changed.
    pub fn add_cell_impulse(&mut self, cells: &[bool], dv: DVec3) -> usize {
        assert_eq!(
            cells.len(),
            self.kind.len(),
            "one flag per cell, ghosts included"
        );
        let mut changed = 0;
        for a in 0..3 {
            let sa = self.s[a];
            let (vel, face) = (&mut self.vel[a], &self.face[a]);
            let last = vel.len() - sa;
            changed += vel[..last]
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .map(|(n, u)| {
                    // Face `n` of axis `a` lies between cell `n` and cell `n + s[a]`.
                    if face[n] == FLUID && (cells[n] || cells[n + sa]) {
                        *u += dv[a];
                        1
                    } else {
                        0
                    }
                })
                .sum::<usize>();
        }
        changed
    }

    /// The number of cells, ghosts included (the length of every flat field).
    pub fn cell_count(&self) -> usize {
        self.kind.len()
    }
}
