//! macsph — the MAC–SPH mixed fluid model of Suárez & Susín, with a Rerun visual debugger.
//!
//! The simulation ([`world::World`]) knows nothing of Rerun: it reports to
//! [`observe::Observer`]s, which receive [`observe::Frame`] snapshots and metric rows.

pub mod budget;
pub mod build;
pub mod control;
pub mod coupling;
pub mod effects;
pub mod export;
pub mod gauge;
pub mod geometry;
pub mod kernel;
pub mod mac;
pub mod metrics;
pub mod observe;
pub mod panel;
pub mod params;
pub mod particles;
pub mod pipeline;
pub mod run;
pub mod scene;
pub mod sets;
pub mod sph;
pub mod stage;
pub mod stream;
pub mod study;
pub mod world;
