//! The single integration test binary (one link step instead of one per file): every topic is a module.
//!
//! `tests/run` is the way to run these: it installs the interop validators (OpenCASCADE, trimesh,
//! the Khronos glTF validator) that `interop` drives, then runs `cargo test --release`.
//! Add a topic as `mod <topic>;` on its own line, kept sorted, so parallel branches merge cleanly.

mod aperture;
mod bench;
mod cam;
mod cases;
mod check;
mod check_doc;
mod checkers;
mod cli;
mod cli_util;
mod cli_ux;
mod drawing;
mod drawing_text;
mod folders;
mod geometry_props;
mod gltf;
mod golden;
mod help_text;
mod interop;
mod ladder;
mod layers;
mod mechanics;
mod mesh_deviation;
mod optics;
mod optics_cli;
mod optics_fov;
mod optics_optiland;
mod outputs;
mod render;
mod spec;
mod stability;
mod step_truck;
