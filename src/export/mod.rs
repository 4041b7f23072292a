//! Exporters: one file per format, each a pure, deterministic writer into `impl Write`.
pub mod drawing;
pub mod dxf;
pub mod excellon;
pub mod gltf;
pub mod png;
pub mod step;
pub mod stl;
pub mod svg;
pub mod svg_png;
