//! The single integration-test binary: one module per topic.
mod cli;
mod spec;
mod step_truck;
