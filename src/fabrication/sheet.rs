//! The aperture sheet's cut file as a [`Drawing`] (written as `aperture-sheet.dxf` and `.svg`), in
//! the lens-array frame: origin at the sheet's corner, hole `(i, j)` at `((i+½)w, (j+½)w)`.
//!
//! Layers: `HOLES` (one true circle per hole), `OUTLINE` (one closed polyline), `FIDUCIALS`
//! (engrave-only crosses) and `LABEL` (text, not for cutting). Kerf compensation: the laser removes
//! `kerf/2` on each side of its path, so hole paths are drawn at diameter `d − kerf` and the outline
//! `kerf/2` outside the sheet; the cut part then has the spec's dimensions.
//!
//! Fiducials: a cross on each of the four interior cell corners nearest the sheet's corners, at
//! grid points `(i·w, j·w)`. On the cast part those points are where four lens faces meet (a visible
//! cusp, straight above the point, seen through the clear base); on the mold they are the peaks
//! between four dimples. Aligning the crosses under those cusps registers the sheet without extra
//! features on the mold. Crosses lie on grid lines, at least `w/2` from every hole centre, so they
//! never touch a hole (holes are narrower than the pitch).

use glam::DVec2;

use super::drawing::{Align, Drawing, LineType};
use super::shop::fmt_dim;
use crate::geometry::aperture::sheet_layout;
use crate::spec::Spec;

/// Layer names, as the cut-file checks and laser operators know them.
pub const HOLES: &str = "HOLES";
pub const OUTLINE: &str = "OUTLINE";
pub const FIDUCIALS: &str = "FIDUCIALS";
pub const LABEL: &str = "LABEL";

/// Grid points carrying fiducial crosses (empty when the array has no interior cell corner).
pub fn fiducial_points(spec: &Spec) -> Vec<DVec2> {
    let a = spec.array();
    if a.rows < 2 || a.cols < 2 {
        return Vec::new();
    }
    let w = a.pitch;
    let mut pts: Vec<DVec2> = Vec::new();
    for (i, j) in [(1, 1), (a.cols - 1, 1), (a.cols - 1, a.rows - 1), (1, a.rows - 1)] {
        let p = DVec2::new(i as f64 * w, j as f64 * w);
        if !pts.contains(&p) {
            pts.push(p);
        }
    }
    pts
}

/// Half the length of a fiducial cross's arm: a fifth of the pitch, at most 1.5 mm.
pub fn fiducial_arm(spec: &Spec) -> f64 {
    (0.2 * spec.array().pitch).min(1.5)
}

/// Diameter of the hole paths in the cut file: `hole_diameter − kerf`.
pub fn drawn_hole_diameter(spec: &Spec) -> f64 {
    spec.aperture().hole_diameter - spec.aperture().kerf
}

pub fn aperture_sheet_drawing(spec: &Spec) -> Drawing {
    let l = sheet_layout(&spec.design());
    let (a, p) = (spec.array(), spec.aperture());
    let k = p.kerf;
    let mut d = Drawing::new(format!("lensmold {}: {} aperture sheet", env!("CARGO_PKG_VERSION"), spec.name()));
    let kerf_note = if k > 0.0 {
        format!(
            "kerf compensated for aperture.kerf = {} mm: HOLES drawn at diameter {} = {} - {} mm, OUTLINE offset {} mm outward",
            fmt_dim(k),
            fmt_dim(drawn_hole_diameter(spec)),
            fmt_dim(p.hole_diameter),
            fmt_dim(k),
            fmt_dim(0.5 * k)
        )
    } else {
        "no kerf compensation (aperture.kerf = 0): paths are the finished edges".to_string()
    };
    d.notes = vec![
        format!("{} x {} holes, finished diameter {} mm, pitch {} mm, sheet thickness {} mm; units mm", a.cols, a.rows, p.hole_diameter, a.pitch, p.sheet_thickness),
        "frame: lens-array frame (lens-array.step), origin at the sheet corner, hole axes under the cured lens axes".to_string(),
        kerf_note.clone(),
        "layers: HOLES and OUTLINE cut through (holes first); FIDUCIALS engrave only, on the cell corners; LABEL not cut".to_string(),
    ];
    let holes = d.layer(HOLES, 1, LineType::Continuous, 0);
    let outline = d.layer(OUTLINE, 6, LineType::Continuous, 0);
    let fid = d.layer(FIDUCIALS, 5, LineType::Continuous, 0);
    let label = d.layer(LABEL, 8, LineType::Continuous, 18);

    let r_cut = 0.5 * drawn_hole_diameter(spec);
    for c in &l.centres {
        d.circle(holes, *c, r_cut);
    }
    let o = 0.5 * k;
    d.polygon(
        outline,
        &[
            DVec2::new(-o, -o),
            DVec2::new(l.size.x + o, -o),
            DVec2::new(l.size.x + o, l.size.y + o),
            DVec2::new(-o, l.size.y + o),
        ],
    );
    let arm = fiducial_arm(spec);
    for f in fiducial_points(spec) {
        d.line(fid, f - DVec2::X * arm, f + DVec2::X * arm);
        d.line(fid, f - DVec2::Y * arm, f + DVec2::Y * arm);
    }
    // Label below the sheet, outside the cut.
    let h = 2.5;
    let lines = [
        format!(
            "{} aperture sheet - {} x {} holes Ø{} on {} mm pitch - sheet {} mm",
            spec.name(),
            a.cols,
            a.rows,
            p.hole_diameter,
            a.pitch,
            p.sheet_thickness
        ),
        kerf_note,
        "cut HOLES then OUTLINE; FIDUCIALS engrave only (crosses on lens-cell corners); units mm".to_string(),
    ];
    for (n, text) in lines.into_iter().enumerate() {
        d.text(label, DVec2::new(0.0, -o - (n as f64 + 1.0) * 1.8 * h), h, text, Align::Left);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fabrication::drawing::Shape;

    #[test]
    fn fiducials_sit_on_interior_corners_clear_of_every_hole() {
        for (rows, cols) in [(3, 4), (2, 2), (1, 5)] {
            let sp = Spec::from_toml(&format!(
                "[array]\nrows = {rows}\ncols = {cols}\npitch = 7\nlens_radius = 7.5\nthickness = 23\n"
            ))
            .unwrap();
            let f = fiducial_points(&sp);
            let expect = if rows < 2 || cols < 2 { 0 } else { 4.min(((cols - 1).min(2) * (rows - 1).min(2)) as usize) };
            assert_eq!(f.len(), expect, "{rows}x{cols}");
            let d = aperture_sheet_drawing(&sp);
            let l = sheet_layout(&sp.design());
            for e in d.entities.iter().filter(|e| d.layers[e.layer].name == FIDUCIALS) {
                let Shape::Line { a, b } = e.shape else { panic!("fiducials are lines") };
                for c in &l.centres {
                    // Distance from the hole centre to the segment.
                    let ab = b - a;
                    let t = ((*c - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                    assert!((a + t * ab - *c).length() >= 0.5 * 7.0 - 1e-12);
                }
            }
        }
    }
}
