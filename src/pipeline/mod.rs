//! The pipeline as a library: each command's work as a function from plain inputs to plain results
//! (parts, figures and the encoded files), so the CLI, the benches, the tests and later stages (the
//! tolerance check runs a build and a trace per Monte Carlo sample) all call the same code.
//!
//! No IO here: a run returns its files as bytes ([`OutputFile`](crate::run::OutputFile)) and the CLI
//! writes them; progress goes to a [`Progress`](crate::run::Progress) the caller supplies.

pub mod bench;
pub mod build;
pub mod check;
pub mod render;
pub mod trace;
