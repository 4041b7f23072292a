//! Fabrication content: what the laser, the drill and the machinist receive besides the solids.
//! The aperture sheet's cut file and the mold's shop drawing as neutral 2-D
//! [`Drawing`](crate::export::drawing::Drawing)s (the DXF and SVG writers render them), the machining
//! aids and design-for-manufacture warnings ([`machining::aids`], plain data that `report` maps to
//! `build.json`'s `fabrication` and renders as `fabrication.md`), the shop's rules ([`rules`]). The
//! mold's G-code toolpaths and their cutting simulation are [`cam`]. Everything takes a [`Job`], the
//! design and the shop's inputs as plain data: no IO, no spec, no report types.
pub mod cam;
pub mod machining;
pub mod rules;
pub mod sheet;
pub mod shop;

use crate::geometry::design::Design;

/// What fabrication makes its files from: the design and the inputs a shop adds to it (plain type;
/// `Spec::job` builds it from a spec, the one place).
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Names the drawings, the programs and the notes.
    pub name: String,
    pub design: Design,
    /// Linear cure shrinkage (fraction): `design.mold.cavity_scale` is `1/(1 − linear_shrinkage)`.
    pub linear_shrinkage: f64,
    /// ± form deviation of the cavity (mm).
    pub tolerance: f64,
    /// Laser kerf (mm): the cut paths are drawn at `hole_diameter − kerf`.
    pub kerf: f64,
    /// The toolpaths' tools and cutting data.
    pub cutting: cam::CuttingData,
}
