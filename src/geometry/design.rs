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
    /// Rings of sacrificial dimples around the array's cells in the mold's field; the casting is trimmed
    /// to the array's outline, so the walls' fillet ([`crate::fabrication::rules::wall_fillet_band`])
    /// lies in the rings, outside every lens.
    pub trim_rings: u32,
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

impl Design {
    /// Tolerance (mm) for [`super::brep::Solid::check`] on the solids built from this design: how far
    /// a vertex may sit off the curves and surfaces it lies on. The builders place every vertex
    /// exactly, so the residuals are rounding errors, which grow with the coordinates — up to about
    /// the array's longer side, `pitch · max(rows, cols)`. `1e-9` of that (plus `1e-9` mm for tiny
    /// parts) is millions of ulps above rounding and far below any builder bug, which puts a vertex
    /// a visible fraction of a pitch off.
    pub fn check_tolerance(&self) -> f64 {
        let a = &self.array;
        1e-9 * (1.0 + a.cell.pitch() * a.rows.max(a.cols) as f64)
    }
}
