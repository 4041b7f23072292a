//! What a designer reads and hands on from `lensmold check`: `check.md`, the self-contained
//! `check.html` and the plots (`check-fov`, `check-pairs`, `check-tornado`, `check-margins`, `check-psf`, each as SVG
//! with its JSON data), all rendered from one [`CheckReport`].
//!
//! The content is written once, as the Markdown of `check.md`; `check.html` is that Markdown rendered by
//! pulldown-cmark with every plot image replaced by the plot's SVG inline, inside one inline style
//! sheet: no script, no font, no URL of any kind, so it opens offline and prints. Everything here is
//! deterministic (no timings: `timings_ms` is the one run-dependent part of the report and stays in
//! `check.json`), so the same report gives the same bytes.
//!
//! Layout: [`sections`] writes `check.md`, one function per section in the order of
//! [`sections::SECTIONS`]; [`html`] renders it as `check.html`; [`plots`] draws the figures, each a
//! named [`plots::Plot`]; [`text`] formats the numbers; [`example`] is the one example report the
//! tests render (this module's and `tests/it/check_doc.rs`'s Chromium screenshot).

pub mod example;
mod html;
pub mod plots;
pub mod sections;
mod text;

pub use html::html;
pub use plots::{plots, PLOTS};
pub use sections::markdown;

/// The fixed colours of the check plots (`#rrggbb`). Each plot has one colour no other plot on the
/// page uses (the centre lens's band, the tornado bars, the histogram bars, the nominal PSF's fill), so
/// the screenshot test can tell from the pixels that every plot was drawn.
pub mod colour {
    pub const CENTRE: &str = "#1f77b4";
    pub const EDGE: &str = "#d62728";
    /// Lenses other than the centre and the edge, in order.
    pub const OTHER_LENSES: [&str; 3] = ["#9467bd", "#17becf", "#e377c2"];
    pub const CORRIDOR: &str = "#7f7f7f";
    pub const DESIGN: &str = "#222222";
    pub const RIGID: &str = "#8c564b";
    pub const TORNADO_LOW: &str = "#4a78b5";
    pub const TORNADO_HIGH: &str = "#e3a33b";
    pub const HISTOGRAM: &str = "#7a68a6";
    pub const PSF_NOMINAL: &str = "#2ca02c";
    pub const PSF_WORST: &str = "#ff7f0e";
    /// The pass band of the boundaries along the bend.
    pub const PASS_BAND: &str = "#bcbd22";
}

/// The render's sheet beside `check.json` (embedded in `check.html` as a data URI) and its caption.
pub const RENDER_PNG: &str = "render.png";
pub(crate) const RENDER_CAPTION: &str =
    "What the sheet captures: the scene, then the nominal design and the worst sample, adaptive left, rigid right";

#[cfg(test)]
mod tests;
