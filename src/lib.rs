//! lensmold: lens-array spec (TOML) -> exact lens array and aluminum mold (B-rep) -> STEP, STL, glB,
//! aperture sheet, shop drawings and optics predictions.
//!
//! Pipeline: `spec -> geometry -> export` (`lensmold build`) and `spec -> geometry -> mechanics -> optics
//! -> report` (`lensmold trace`); `pipeline` runs each command as a library function that returns its
//! files, and `cli` is the one module that reads and writes them.

pub mod cli;
pub mod export;
pub mod fabrication;
pub mod geometry;
pub mod imaging;
pub mod mechanics;
pub mod num;
pub mod optics;
pub mod pipeline;
pub mod report;
pub mod run;
pub mod spec;
pub mod tolerance;
