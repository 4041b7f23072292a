//! The single integration test binary: every topic is a module.
//! Add a topic as `mod <topic>;` on its own line, kept sorted, so parallel branches merge cleanly.

mod optics;
mod optics_optiland;
