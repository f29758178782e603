//! macsph-solver — the MAC–SPH mixed fluid model of Suárez & Susín: WCSPH particles, the MAC
//! grid, their coupling, the effects a scene declares, scenes, and the step as an ordered list
//! of stages.
//!
//! The simulation ([`world::World`]) knows nothing of any viewer: it reports to
//! [`observe::Observer`]s, which receive [`observe::Frame`] snapshots and metric rows, and it is
//! directed through [`control`]'s command language. This crate depends on no viewer, network
//! or image crate; the `macsph` application adds those.

pub mod budget;
pub mod build;
pub mod checkpoint;
pub mod control;
pub mod coupling;
pub mod effects;
pub mod gauge;
pub mod geometry;
pub mod instruments;
pub mod kernel;
pub mod mac;
pub mod metrics;
pub mod observe;
pub mod params;
pub mod particles;
pub mod pipeline;
pub mod run;
pub mod scene;
pub mod sets;
pub mod solid;
pub mod sph;
pub mod stage;
pub mod validation;
pub mod world;
