//! The grid's state that one step hands the next, as a checkpoint ([`crate::checkpoint`]) keeps
//! it: every field the step changes. The dimensions, the cell and the parameters come from the
//! scene again; the Poisson system is rebuilt from the cell flags (a pure function of them, so
//! its matrix and preconditioners come back to the bit), because its work vectors hold nothing a
//! step reads before writing.

use glam::DVec3;

use super::{CellKind, GhostCell, GhostFace, MacGrid, PrescribedCell};

/// The grid's fields carried between steps.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct GridState {
    n: [usize; 3],
    nu: f64,
    kind: Vec<CellKind>,
    obstacle: Vec<bool>,
    face: [Vec<u8>; 3],
    vel: [Vec<f64>; 3],
    fvel: [Vec<f64>; 3],
    p: Vec<f64>,
    prescribed: Vec<PrescribedCell>,
    prescribed_slot: Vec<u32>,
    ghost_faces: [Vec<GhostFace>; 3],
    ghost_cells: Vec<GhostCell>,
    topology_dirty: bool,
    velocity_interface: bool,
    body_accel: DVec3,
    region_acc: Vec<[f64; 2]>,
    time: f64,
    steps: u64,
}

impl MacGrid {
    /// The state a checkpoint keeps.
    pub fn saved(&self) -> GridState {
        GridState {
            n: self.n,
            nu: self.nu,
            kind: self.kind.clone(),
            obstacle: self.obstacle.clone(),
            face: self.face.clone(),
            vel: self.vel.clone(),
            fvel: self.fvel.clone(),
            p: self.p.clone(),
            prescribed: self.prescribed.clone(),
            prescribed_slot: self.prescribed_slot.clone(),
            ghost_faces: self.ghost_faces.clone(),
            ghost_cells: self.ghost_cells.clone(),
            topology_dirty: self.topology_dirty,
            velocity_interface: self.velocity_interface,
            body_accel: self.body_accel,
            region_acc: self.region_acc.clone(),
            time: self.time,
            steps: self.steps,
        }
    }

    /// Put back a state [`MacGrid::saved`] took of a grid of the same dimensions; the error
    /// says what differs.
    pub fn restore(&mut self, s: GridState) -> Result<(), String> {
        if s.n != self.n {
            return Err(format!(
                "the checkpoint's grid has {:?} cells, the scene's {:?}",
                s.n, self.n
            ));
        }
        let len = self.kind.len();
        let lengths_match = s.kind.len() == len
            && s.obstacle.len() == self.obstacle.len()
            && s.p.len() == self.p.len()
            && (0..3).all(|a| {
                s.face[a].len() == self.face[a].len()
                    && s.vel[a].len() == self.vel[a].len()
                    && s.fvel[a].len() == self.fvel[a].len()
            });
        if !lengths_match {
            return Err("the checkpoint's grid arrays do not fit the grid".into());
        }
        self.nu = s.nu;
        self.kind = s.kind;
        self.obstacle = s.obstacle;
        self.face = s.face;
        self.vel = s.vel;
        self.fvel = s.fvel;
        self.p = s.p;
        self.prescribed = s.prescribed;
        self.prescribed_slot = s.prescribed_slot;
        self.ghost_faces = s.ghost_faces;
        self.ghost_cells = s.ghost_cells;
        self.velocity_interface = s.velocity_interface;
        self.body_accel = s.body_accel;
        self.region_acc = s.region_acc;
        self.time = s.time;
        self.steps = s.steps;
        self.topology_dirty = s.topology_dirty;
        if !self.topology_dirty {
            // The system as the last topology change built it.
            self.build_system();
        }
        Ok(())
    }
}
