//! lensmold: lens-array spec (TOML) -> exact lens array and aluminum mold (B-rep) -> STEP, STL, glB,
//! aperture sheet and tolerance reports.
//!
//! Pipeline: `spec -> geometry -> export` and `spec -> geometry -> mechanics -> optics -> tolerance -> report`.

pub mod cli;
pub mod export;
pub mod fabrication;
pub mod geometry;
pub mod mechanics;
pub mod optics;
pub mod pipeline;
pub mod report;
pub mod spec;
