//! Fabrication content: what the laser, the drill and the machinist receive besides the solids.
//! The aperture sheet's cut file and the mold's shop drawing as neutral 2-D
//! [`Drawing`](crate::export::drawing::Drawing)s (the DXF and SVG writers render them), the machining aids and design-for-manufacture warnings
//! ([`machining::fabrication`], computing the `build.json` section
//! [`crate::report::fabrication::Fabrication`]) and their Markdown rendering (`fabrication.md`).
//! The mold's G-code toolpaths and their cutting simulation are [`cam`] (`setup.md`).
//! No IO: everything here is computed from the spec.
pub mod cam;
pub mod machining;
pub mod notes;
pub mod rules;
pub mod sheet;
pub mod shop;
