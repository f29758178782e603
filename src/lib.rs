//! macsph — the MAC–SPH mixed fluid model of Suárez & Susín, with a Rerun visual debugger.
//!
//! The simulation ([`world::World`]) knows nothing of Rerun: it reports to
//! [`observe::Observer`]s, which receive [`observe::Frame`] snapshots and metric rows.

pub mod control;
pub mod coupling;
pub mod effects;
pub mod export;
pub mod geometry;
pub mod mac;
pub mod metrics;
pub mod observe;
pub mod panel;
pub mod particles;
pub mod plan;
pub mod run;
pub mod scene;
pub mod sph;
pub mod stream;
pub mod study;
pub mod world;
