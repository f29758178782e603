//! The stages a step is assembled from: the vocabulary [`crate::pipeline`] writes each mode's
//! step in, and the world records its assembled step in (which stages; how long each took).
//! [`StageInfo`] is a stage as the plan reports it ([`crate::pipeline::explain`]).

/// The stages a step can be assembled from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Reorder particles by neighbour cell (every `reorder_every` steps).
    Reorder,
    /// Counting sort of particles into the `2h` grid.
    Neighbours,
    /// Shepard re-initialisation of density (every `shepard_every` steps).
    Shepard,
    /// Tait equation of state (eq. 6).
    Pressure,
    /// Surface normals for surface tension (an extra neighbour pass).
    Normals,
    /// The neighbour pass: pressure force, continuity, pair effects.
    SphForces,
    /// Gravity on SPH-treated particles.
    Gravity,
    /// Adaptive time step.
    TimeStep,
    /// XSPH velocity smoothing added to the half-step velocities, before the kick.
    Xsph,
    /// Leap-frog kick and drift (eq. 8).
    Integrate,
    /// Wall guard: nothing leaves the fluid region.
    Walls,
    /// Finite, inside, bounded; within the energy budget.
    Checks,
    /// The band follows the surface: columns drop, rise, are released to SPH or taken back
    /// (mixed mode).
    Band,
    /// Re-classify particles by height (mixed mode, figure 3).
    Classify,
    /// Grid ← particles: SPH interpolation at the fixed nodes into the prescribed rows (eq. 9).
    Nodes,
    /// The MAC grid step: momentum, pressure Poisson equation, projection.
    MacStep,
    /// The MAC grid step run beside the neighbour pass of the particles that no MIXB particle
    /// can reach (mixed mode): their forces do not read the grid, so the grid's one thread
    /// takes a share of the machine while the others compute them. The rest of the pass
    /// follows in [`Stage::SphForces`], after the MIXB data; the results are the same bit for
    /// bit as [`Stage::MacStep`] then the whole pass.
    MacStepBesideForces,
    /// Particles ← grid: MIXB data (eq. 10) and the MAC part of the MIXA blend (eq. 11).
    MixbFromGrid,
    /// Timed forces on particle sets (`[[force]]`).
    Forces,
    /// The SPH part of the MIXA blend (eq. 11).
    MixaBlend,
    /// MIXB and MAC particles moved by the grid (markers).
    Markers,
    /// MIXB pressure from the grid, density from eq. 6 inverted (after the SPH step).
    MixPressureDensity,
    /// The instruments read the step's state: pressure probes (`[[probe]]`) and the loads on
    /// solids declared with `load = true`.
    Instruments,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Reorder => "reorder",
            Stage::Neighbours => "neighbours",
            Stage::Shepard => "shepard",
            Stage::Pressure => "pressure",
            Stage::Normals => "normals",
            Stage::SphForces => "sph_forces",
            Stage::Gravity => "gravity",
            Stage::TimeStep => "timestep",
            Stage::Xsph => "xsph",
            Stage::Integrate => "integrate",
            Stage::Walls => "walls",
            Stage::Checks => "checks",
            Stage::Band => "band",
            Stage::Classify => "classify",
            Stage::Nodes => "nodes",
            Stage::MacStep => "mac_momentum_poisson",
            Stage::MacStepBesideForces => "mac_step_beside_far_forces",
            Stage::MixbFromGrid => "mixb_from_grid",
            Stage::Forces => "forces",
            Stage::MixaBlend => "mixa_blend",
            Stage::Markers => "markers",
            Stage::MixPressureDensity => "mix_pressure_density",
            Stage::Instruments => "instruments",
        }
    }
}

impl Stage {
    /// The per-particle fields the stage writes, by the names a stage-by-stage step records
    /// them under (positions are recorded after every stage).
    pub fn changes(self) -> &'static [&'static str] {
        use Stage::*;
        match self {
            Reorder | Neighbours | Normals | TimeStep | Nodes | Checks | Instruments => &[],
            Shepard => &["density"],
            Pressure => &["pressure"],
            SphForces | MacStepBesideForces | Gravity | Forces => &["acceleration"],
            Xsph | MixaBlend | Walls => &["velocity"],
            Integrate => &["velocity", "density"],
            Band | Classify => &["class"],
            MacStep => &[],
            MixbFromGrid => &["velocity", "density", "pressure"],
            Markers => &["velocity"],
            MixPressureDensity => &["density", "pressure"],
        }
    }
}

/// One stage of the assembled step as `macsph explain` prints it.
#[derive(Clone, Debug)]
pub struct StageInfo {
    pub stage: Stage,
    /// What put the stage there (an effect of the scene, or the solver itself).
    pub origin: String,
    /// Extra memory per particle this stage needs, bytes.
    pub bytes_per_particle: usize,
}
