//! Exporters: one file per format, each a pure, deterministic writer into `impl Write`.
pub mod gltf;
pub mod step;
pub mod stl;
