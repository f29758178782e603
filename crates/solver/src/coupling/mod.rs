//! The mixed MAC–SPH model: section 4 of the paper, figure 3 in code.
//!
//! A MAC grid ([`crate::mac`]) runs the deep bulk, SPH the band under the free surface; two
//! bands of particles `2h` high couple them. Particles are classified by height every step
//! ([`classes`]); the grid's top rows take their values from the SPH particles at fixed nodes
//! (eq. 9, [`nodes`]); the MIXB particles take velocity, half-step velocity, acceleration,
//! pressure and density from the grid and MIXA particles blend the SPH and MAC velocities
//! (eq. 10 and 11, [`from_grid`]); MIXB and MAC particles are markers the grid moves
//! ([`markers`]). [`crate::pipeline::mixed`] runs these in the paper's order.
//!
//! The interface condition. The paper gives the grid's top rows "velocities and pressure" from
//! the SPH nodes. The grid here takes the *velocity* as its boundary condition on the faces
//! between its fluid and the prescribed rows (the normal velocity of the interface, interpolated
//! at each face's centre, with its net flux removed) and the SPH pressure only as the level of
//! its own pressure
//! ([`MacGrid::set_velocity_interface`]); the band then receives the grid's pressure and velocity
//! through the MIXB particles. The other reading, the SPH pressure as a Dirichlet value of the
//! grid's pressure equation, was tried first and is unstable: on a deep tank at rest the grid
//! turned the band's acoustic pressure noise into flow that grew without bound (interface speeds
//! from 0.02 m/s to 0.1–0.5 m/s within 1–2 s; a stiffer filter or density smoothing off made it
//! worse), while with the velocity condition the same tank settles (interface speeds below
//! 3·10⁻³ m/s after 2 s, see `crates/solver/tests/mixed_rest.rs`).
//!
//! Choices where the paper is silent (documented where they are made):
//! - the limit `l` is fixed for the whole run (absolute height or depth below the initial
//!   surface), unless the scene asks the band to follow the surface ([`band`]): then it drops
//!   per column, in whole cells, where the surface comes near the nodes; every particle keeps its
//!   mass, so mass and particle count are conserved exactly;
//! - node interpolation (eq. 9) is Shepard-normalised, `A_q = Σ V_j A_j W_qj / Σ V_j W_qj`
//!   with `V_j = m_j/ρ_j` over SPH-treated particles, exact for constant fields and robust when
//!   a wave brings the surface near a node; a node with no neighbour takes rest and `p = 0`;
//! - the grid carries `p/ρ0` (incompressible): MIXB pressure is `ρ0·p_grid`, density the
//!   inverse of eq. 6;
//! - MIXA density follows the continuity equation like SPH, its pressure eq. 6;
//! - the SPH step is `dt` of the SPH particles (acoustic limit); the grid takes the same `dt`,
//!   in substeps only when its own stability limit is smaller;
//! - the grid's kinematic viscosity is the liquid's own, `fluid.viscosity`. The particles'
//!   artificial viscosity stabilises the SPH scheme; its effective viscosity `α·h·c0/10` on the
//!   grid as well made the grid's top fluid rows diffuse towards the interface's velocity (a cell
//!   in `Δy²/ν` ≈ 0.7 s, a wave period, at 20 particles per depth) and moved a standing wave's
//!   period by up to 1.24 % from pure SPH's; with the liquid's own, at most 0.92 %
//!   (docs/accuracy.md);

pub mod band;
pub mod classes;
pub mod from_grid;
pub mod markers;
pub mod nodes;
pub mod sampler;
pub mod surface;

pub use crate::scene::layout::{initial_surface, mixed_cell_size, Layout, LayoutError};

use glam::{DVec3, Vec3};

use crate::mac::{MacGrid, MacStepStats};

/// The MAC grid of a `mac` or `mixed` run and what its last step did.
#[derive(Debug)]
pub struct MacState {
    pub grid: MacGrid,
    /// Body acceleration on the grid (the scene's gravity), m/s².
    pub body_accel: DVec3,
    /// The last world step's grid statistics, over its substeps: iterations summed, residual
    /// and divergence the worst.
    pub stats: MacStepStats,
    /// Grid substeps in the last world step (1 unless the grid's stability limit is below the
    /// world's `dt`).
    pub substeps: u32,
    /// The moving lid's work on the liquid since the start, per unit density, m⁵/s²
    /// ([`MacGrid::lid_power`] over every substep).
    pub lid_work: f64,
    /// A one-thread pool for grids too small to gain from threads: the solver's parallel loops
    /// then run inline instead of paying a synchronisation per loop.
    pool: Option<rayon::ThreadPool>,
}

/// Grids of fewer cells (ghosts included) than this step on one thread.
pub const SMALL_GRID_CELLS: usize = 32_768;

impl MacState {
    pub fn new(grid: MacGrid, body_accel: Vec3) -> Self {
        let cells: usize = grid.dims().iter().map(|&n| n + 2).product();
        let pool = (cells < SMALL_GRID_CELLS)
            .then(|| rayon::ThreadPoolBuilder::new().num_threads(1).build().ok())
            .flatten();
        Self {
            grid,
            body_accel: body_accel.as_dvec3(),
            stats: MacStepStats::default(),
            substeps: 0,
            lid_work: 0.0,
            pool,
        }
    }

    /// Advance the grid by `dt` seconds, in as many equal substeps as its stability limit needs.
    pub fn step(&mut self, dt: f64) {
        match self.pool.take() {
            Some(pool) => {
                pool.install(|| self.step_here(dt));
                self.pool = Some(pool);
            }
            None => self.step_here(dt),
        }
    }

    fn step_here(&mut self, dt: f64) {
        let stable = self.grid.stable_dt();
        let n = if stable.is_finite() && stable > 0.0 && dt > stable {
            (dt / stable).ceil().min(1e6) as u32
        } else {
            1
        };
        let sdt = dt / n as f64;
        let mut total = self.grid.step(sdt, self.body_accel);
        self.lid_work += sdt * self.grid.lid_power();
        for _ in 1..n {
            let st = self.grid.step(sdt, self.body_accel);
            self.lid_work += sdt * self.grid.lid_power();
            total.poisson_iterations += st.poisson_iterations;
            total.poisson_residual = total.poisson_residual.max(st.poisson_residual);
            total.poisson_converged &= st.poisson_converged;
            total.max_divergence = total.max_divergence.max(st.max_divergence);
            total.divergence_before_l2 = total.divergence_before_l2.max(st.divergence_before_l2);
            total.rhs_l2 = total.rhs_l2.max(st.rhs_l2);
            total.max_velocity = st.max_velocity;
            total.gamma = total.gamma.max(st.gamma);
            total.time_momentum += st.time_momentum;
            total.time_poisson += st.time_poisson;
            total.time_projection += st.time_projection;
        }
        total.dt = dt;
        self.stats = total;
        self.substeps = n;
    }
}

/// State of the coupling in a mixed run: the layout, the nodes, the class lists of this step and
/// their scratch, reused so a step allocates nothing once warm.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Coupling {
    /// The band's limit per column (flat at `l`, or following the surface).
    pub band: band::Band,
    pub nodes: nodes::Nodes,
    /// The per-column surface heights the band's rules read.
    pub surface: surface::SurfaceHeights,
    /// Per particle: takes part in SPH sums (every class but MAC); the neighbour grid's mask.
    pub in_sums: Vec<bool>,
    /// MIXA and MIXB particles of this step (indices).
    pub(crate) mix: Vec<u32>,
    /// MIXB and MAC particles of this step (indices): the markers the grid moves.
    pub(crate) markers: Vec<u32>,
    /// Grid velocity `u^n` at the `mix` particles, before the grid step.
    pub(crate) grid_before: Vec<Vec3>,
    /// Grid velocity `u^{n+1}` at the `mix` particles, after the grid step.
    pub(crate) grid_after: Vec<Vec3>,
    /// `β` of the `mix` particles at the start of the step (0 for MIXB).
    pub(crate) beta: Vec<f32>,
    /// Per chunk of the list build, where its entries start in `mix` and `markers`.
    list_starts: Vec<[usize; 2]>,
    /// Particles that changed class in the last classification.
    pub transitions: usize,
}

impl Coupling {
    pub fn new(band: band::Band, nodes: nodes::Nodes, surface: surface::SurfaceHeights) -> Self {
        Self {
            band,
            nodes,
            surface,
            in_sums: Vec::new(),
            mix: Vec::new(),
            markers: Vec::new(),
            grid_before: Vec::new(),
            grid_after: Vec::new(),
            beta: Vec::new(),
            list_starts: Vec::new(),
            transitions: 0,
        }
    }

    /// The layout of the run (the band's, flat at `l`).
    pub fn layout(&self) -> &Layout {
        self.band.layout()
    }

    /// MIXA and MIXB particles of the current step.
    pub fn mix_particles(&self) -> &[u32] {
        &self.mix
    }
    /// MIXB and MAC particles of the current step (the markers).
    pub fn marker_particles(&self) -> &[u32] {
        &self.markers
    }
}
