//! The one place a validated [`Spec`] becomes the plain parameter types geometry, mechanics and optics
//! take ([`Design`], ...). Downstream code never sees a `Spec`.

use super::Spec;
use crate::geometry::design::{ArrayDesign, Design, MoldDesign, SheetDesign};

impl Spec {
    /// The part, mold and aperture sheet as geometry takes them.
    pub fn design(&self) -> Design {
        let (a, m, p) = (self.array(), self.mold(), self.aperture());
        Design {
            array: ArrayDesign { rows: a.rows, cols: a.cols, cell: self.cell() },
            mold: MoldDesign {
                cavity_scale: self.cavity_scale(),
                wall: m.wall,
                floor: m.floor,
                pour_margin: m.pour_margin,
                corner_radius: m.corner_radius,
            },
            sheet: SheetDesign { thickness: p.sheet_thickness, hole_diameter: p.hole_diameter },
        }
    }
}
