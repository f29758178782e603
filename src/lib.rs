//! macsph — the MAC–SPH mixed fluid model of Suárez & Susín, with a Rerun visual debugger.
//!
//! The simulation is the [`macsph_solver`] crate, which depends on no viewer, network or image
//! crate; this crate is what shows, exports and drives it: the Rerun stream ([`stream`]), the
//! particle and surface files ([`export`]), the animator's web page ([`panel`]) and the accuracy
//! study ([`study`]). They see a run as an [`macsph_solver::observe::Observer`] does.

pub mod export;
pub mod panel;
pub mod progress;
pub mod stream;
pub mod study;
