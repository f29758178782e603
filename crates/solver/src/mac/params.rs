//! Parameters of the MAC grid solver: the scene file's `[mac]` table.

use serde::Deserialize;
use std::fmt;

/// Which linear solver handles the pressure Poisson equation.
#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PoissonSolver {
    /// Red-black successive over-relaxation (the paper's solver), parallel over z-slabs.
    Sor,
    /// Conjugate gradients preconditioned by modified incomplete Cholesky, MIC(0).
    Pcg,
    /// Conjugate gradients preconditioned by one geometric multigrid V-cycle (MIC(0) on grids
    /// with an axis of fewer than 3 cells, which cannot be coarsened).
    Mgpcg,
}

/// Boundary condition of a solid wall for the tangential velocity.
#[derive(Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum WallKind {
    /// Tangential velocity equals the wall's (zero, or the lid's) at the wall.
    NoSlip,
    /// Zero tangential shear at the wall: the ghost takes the fluid's tangential velocity.
    FreeSlip,
}

/// Per-face overrides of [`MacParams::wall`] for the six faces of the domain box.
///
/// `y_max` is the top (the lid's face). A missing entry takes `wall`.
#[derive(Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[serde(deny_unknown_fields, default)]
pub struct WallOverrides {
    pub x_min: Option<WallKind>,
    pub x_max: Option<WallKind>,
    pub y_min: Option<WallKind>,
    pub y_max: Option<WallKind>,
    pub z_min: Option<WallKind>,
    pub z_max: Option<WallKind>,
}

impl WallOverrides {
    /// The override of face `2·axis + side` (side 0 = min, 1 = max).
    pub fn get(&self, axis: usize, side: usize) -> Option<WallKind> {
        match (axis, side) {
            (0, 0) => self.x_min,
            (0, _) => self.x_max,
            (1, 0) => self.y_min,
            (1, _) => self.y_max,
            (2, 0) => self.z_min,
            _ => self.z_max,
        }
    }
}

/// Parameters of the MAC staggered-grid solver (Griebel, Dornseifer & Neunhoeffer 1998, "GDN98").
///
/// Embedded in a scene as a `[mac]` table; every field is optional. The kinematic viscosity ν is
/// not here: it belongs to the fluid and is passed to [`super::MacGrid::new`].
#[derive(Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MacParams {
    /// Edge of the cubic cells, m. `None` (default): the scene decides; [`super::MacGrid::new`]
    /// then uses the domain's shortest side / 32. Must be > 0.
    pub cell_size: Option<f64>,
    /// Weight `γ ∈ [0, 1]` of the donor-cell (upwind) part of the advection terms, 0 = central
    /// differences, 1 = pure donor-cell. `None` (default): chosen every step as the smallest value
    /// GDN98's stability condition allows, `γ = min(1, max(|u|·dt/dx, |v|·dt/dx, |w|·dt/dx))`
    /// (GDN98 §3.1.1). A number fixes it (GDN98's examples use 0.9, which is very diffusive on
    /// coarse grids).
    pub gamma: Option<f64>,
    /// Pressure solver: `"sor"` (the paper's), `"pcg"` (MIC(0)-preconditioned CG) or `"mgpcg"`
    /// (multigrid-preconditioned CG, default: the fastest by far on large grids).
    pub poisson: PoissonSolver,
    /// Stopping criterion of both solvers: relative residual `‖r‖₂ / ‖b‖₂ ≤ tolerance`
    /// (dimensionless, default 1e-6, in (0, 1)).
    pub tolerance: f64,
    /// SOR relaxation factor ω (dimensionless, default 1.7 as in GDN98, in (0, 2)).
    pub sor_omega: f64,
    /// Iteration cap of the pressure solver per step (default 10 000, ≥ 1). Reaching it is not an
    /// error: the step reports `poisson_converged = false`.
    pub max_iterations: usize,
    /// Wall condition of every solid face (domain walls and obstacles): `"no_slip"` or
    /// `"free_slip"`. Left out: no-slip in mode `mac`; in mode `mixed` free-slip, the condition
    /// of the SPH particles' walls, so the grid and the particles feel the same walls (a
    /// no-slip grid under free-slip particles slowed a sloshing wave by 8 %).
    pub wall: Option<WallKind>,
    /// Per-face overrides of `wall` for the domain box: `[mac.walls]` with `x_min`, `x_max`,
    /// `y_min`, `y_max` (top), `z_min`, `z_max`.
    pub walls: WallOverrides,
    /// Velocity of the top wall (`y_max`), m/s, default `[0, 0, 0]`: a moving lid. Tangential only
    /// (the y component must be 0); needs a no-slip top.
    pub lid_velocity: [f64; 3],
    /// Safety factor τ of the adaptive time step (GDN98 §3.3): `dt = τ·min(dx/|u|max, ...,
    /// dx²/(6ν))`, dimensionless, default 0.5, in (0, 1].
    pub cfl: f64,
}

impl Default for MacParams {
    fn default() -> Self {
        Self {
            cell_size: None,
            gamma: None,
            poisson: PoissonSolver::Mgpcg,
            tolerance: 1e-6,
            sor_omega: 1.7,
            max_iterations: 10_000,
            wall: None,
            walls: WallOverrides::default(),
            lid_velocity: [0.0; 3],
            cfl: 0.5,
        }
    }
}

/// A `[mac]` parameter out of range: the field (as spelled in the scene file) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct MacParamError {
    /// Field name, e.g. `"tolerance"` or `"walls.y_max"`.
    pub field: &'static str,
    pub message: String,
}

impl fmt::Display for MacParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "mac.{}: {}", self.field, self.message)
    }
}

impl std::error::Error for MacParamError {}

fn err(field: &'static str, message: impl Into<String>) -> Result<(), MacParamError> {
    Err(MacParamError {
        field,
        message: message.into(),
    })
}

impl MacParams {
    /// Checks every field's range; the error names the first offending field.
    pub fn validate(&self) -> Result<(), MacParamError> {
        if let Some(h) = self.cell_size {
            if !(h.is_finite() && h > 0.0) {
                return err(
                    "cell_size",
                    format!("must be a positive length in m, got {h}"),
                );
            }
        }
        if let Some(g) = self.gamma {
            if !(0.0..=1.0).contains(&g) {
                return err("gamma", format!("must lie in [0, 1], got {g}"));
            }
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return err(
                "tolerance",
                format!(
                    "relative residual must lie in (0, 1), got {}",
                    self.tolerance
                ),
            );
        }
        if !(self.sor_omega > 0.0 && self.sor_omega < 2.0) {
            return err(
                "sor_omega",
                format!(
                    "must lie in (0, 2) for SOR to converge, got {}",
                    self.sor_omega
                ),
            );
        }
        if self.max_iterations == 0 {
            return err("max_iterations", "must be at least 1");
        }
        if self.lid_velocity.iter().any(|c| !c.is_finite()) {
            return err("lid_velocity", "components must be finite");
        }
        if self.lid_velocity[1] != 0.0 {
            return err(
                "lid_velocity",
                format!(
                    "the lid moves in its own plane: the y component must be 0, got {}",
                    self.lid_velocity[1]
                ),
            );
        }
        let lid_moves = self.lid_velocity.iter().any(|&c| c != 0.0);
        if lid_moves && self.wall_kind(1, 1) != WallKind::NoSlip {
            return err(
                "walls.y_max",
                "a moving lid (lid_velocity ≠ 0) needs a no_slip top wall",
            );
        }
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return err("cfl", format!("must lie in (0, 1], got {}", self.cfl));
        }
        Ok(())
    }

    /// The wall condition of every face without an override (no-slip when not given).
    pub fn solid_wall(&self) -> WallKind {
        self.wall.unwrap_or(WallKind::NoSlip)
    }

    /// The wall condition of domain face `axis` (0 x, 1 y, 2 z), `side` (0 min, 1 max).
    pub fn wall_kind(&self, axis: usize, side: usize) -> WallKind {
        self.walls.get(axis, side).unwrap_or(self.solid_wall())
    }
}
