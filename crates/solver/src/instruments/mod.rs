//! Instruments that read a run as a laboratory reads an experiment: pressure probes
//! ([`probe`]) and the liquid's load on the solids that ask for it ([`load`]). The wave gauges are
//! [`crate::gauge`]. Each is read by the step's [`crate::stage::Stage::Instruments`], present
//! only when the scene declares one.

pub mod load;
pub mod probe;
