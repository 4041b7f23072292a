//! The design as geometry sees it: plain parameter types with no knowledge of the TOML they may have
//! come from. [`crate::spec::Spec::design`] builds them from a validated spec (the one place that
//! does); a caller can also build them directly — a perturbed or as-molded lens, one Monte Carlo sample
//! of the tolerance check — and every geometry function accepts them alike.

use super::cell::LensCell;

/// The cast lens array: a `cols × rows` grid of equal cells (rows along y, columns along x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrayDesign {
    pub rows: u32,
    pub cols: u32,
    /// One cell of the cured part (pitch `w`, sphere radius `R`, thickness `T`).
    pub cell: LensCell,
}

/// The machined aluminium mold around the cavity (mm, mold frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoldDesign {
    /// Linear factor applied to the cavity so the cast part shrinks to the array's size, `1/(1 − s)`.
    pub cavity_scale: f64,
    /// Aluminium around the pocket.
    pub wall: f64,
    /// Aluminium under the deepest dimple.
    pub floor: f64,
    /// Pocket depth above the fill line.
    pub pour_margin: f64,
    /// Radius of the end mill that cuts the dog-bone reliefs in the pocket corners.
    pub corner_radius: f64,
}

/// The aperture sheet glued under the array's base (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SheetDesign {
    pub thickness: f64,
    /// Finished hole diameter (cut files apply the kerf, not this).
    pub hole_diameter: f64,
}

/// Everything geometry builds from: the part, its mold and its aperture sheet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    pub array: ArrayDesign,
    pub mold: MoldDesign,
    pub sheet: SheetDesign,
}
