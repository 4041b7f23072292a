//! The aperture sheet's cut file as a [`Drawing`] (written as `aperture-sheet.dxf` and `.svg`), in
//! the lens-array frame: origin at the sheet's corner, hole `(i, j)` at `((i+½)w, (j+½)w)`.
//!
//! Layers: `HOLES` (one true circle per hole), `OUTLINE` (one closed polyline), `FIDUCIALS`
//! (engrave-only crosses) and `LABEL` (text, not for cutting: an annotation layer, sized to the sheet
//! by the rule at `LABEL_HEIGHT`). Kerf compensation: the laser removes `kerf/2` on each side of its
//! path, so hole paths are drawn at diameter `d − kerf` and the outline `kerf/2` outside the sheet;
//! the cut part then has the spec's dimensions.
//!
//! Fiducials: a cross on each of the four interior cell corners nearest the sheet's corners, at
//! grid points `(i·w, j·w)`. On the cast part those points are where four lens faces meet (a visible
//! cusp, straight above the point, seen through the clear base); on the mold they are the peaks
//! between four dimples. Aligning the crosses under those cusps registers the sheet without extra
//! features on the mold. Crosses lie on grid lines, at least `w/2` from every hole centre, so they
//! never touch a hole (holes are narrower than the pitch).

use glam::DVec2;

use super::Job;
use crate::export::drawing::{text_width, Align, Drawing, LineType};
use crate::geometry::aperture::sheet_layout;
use crate::geometry::design::{ArrayDesign, SheetDesign};
use crate::num::fmt_dim;

/// Layer names, as the cut-file checks and laser operators know them.
pub const HOLES: &str = "HOLES";
pub const OUTLINE: &str = "OUTLINE";
pub const FIDUCIALS: &str = "FIDUCIALS";
pub const LABEL: &str = "LABEL";

/// The label's lettering: cap height 2.5 mm while its longest line fits the sheet's width, smaller in
/// 0.1 mm steps until it does, down to `LABEL_MIN_HEIGHT`; below that, that height with the lines
/// wrapped to the sheet's width (`wrap`), in a column never narrower than `LABEL_MIN_CHARS`, so on
/// sheets narrower than that (1 or 2 cells of 7 mm) the label is wider than the sheet. Widths are
/// [`text_width`]'s conservative estimate, so the label also stays inside the drawing's extents and
/// the SVG view box.
const LABEL_HEIGHT: f64 = 2.5;
/// ISO 3098-1's smallest lettering height, legible on a 1:1 print.
const LABEL_MIN_HEIGHT: f64 = 1.8;
/// The narrowest label column, in characters: the fixed text's longest word ("compensation"), 20 mm
/// at the minimum height; narrower, the label would be mostly broken words.
const LABEL_MIN_CHARS: usize = 12;
/// Baseline to baseline, in cap heights.
const LABEL_LINE_SPACING: f64 = 1.8;

/// Grid points carrying fiducial crosses (empty when the array has no interior cell corner).
pub fn fiducial_points(a: &ArrayDesign) -> Vec<DVec2> {
    if a.rows < 2 || a.cols < 2 {
        return Vec::new();
    }
    let w = a.cell.pitch();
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
pub fn fiducial_arm(a: &ArrayDesign) -> f64 {
    (0.2 * a.cell.pitch()).min(1.5)
}

/// Diameter of the hole paths in the cut file for a laser of `kerf`: `hole_diameter − kerf`.
pub fn drawn_hole_diameter(sheet: &SheetDesign, kerf: f64) -> f64 {
    sheet.hole_diameter - kerf
}

pub fn aperture_sheet_drawing(job: &Job) -> Drawing {
    let l = sheet_layout(&job.design);
    let (a, p) = (&job.design.array, &job.design.sheet);
    let (k, pitch) = (job.kerf, a.cell.pitch());
    let mut d = Drawing::new(format!("lensmold {}: {} aperture sheet", env!("CARGO_PKG_VERSION"), job.name));
    let kerf_note = if k > 0.0 {
        format!(
            "kerf compensated for aperture.kerf = {} mm: HOLES drawn at diameter {} = {} - {} mm, OUTLINE offset {} mm outward",
            fmt_dim(k),
            fmt_dim(drawn_hole_diameter(p, k)),
            fmt_dim(p.hole_diameter),
            fmt_dim(k),
            fmt_dim(0.5 * k)
        )
    } else {
        "no kerf compensation (aperture.kerf = 0): paths are the finished edges".to_string()
    };
    d.notes = vec![
        format!("{} x {} holes, finished diameter {} mm, pitch {} mm, sheet thickness {} mm; units mm", a.cols, a.rows, p.hole_diameter, pitch, p.thickness),
        "frame: lens-array frame (lens-array.step), origin at the sheet corner, hole axes under the cured lens axes".to_string(),
        kerf_note.clone(),
        "layers: HOLES and OUTLINE cut through (holes first); FIDUCIALS engrave only, on the cell corners; LABEL not cut".to_string(),
    ];
    let holes = d.layer(HOLES, 1, LineType::Continuous, 0);
    let outline = d.layer(OUTLINE, 6, LineType::Continuous, 0);
    let fid = d.layer(FIDUCIALS, 5, LineType::Continuous, 0);
    let label = d.annotation_layer(LABEL, 8, 18);

    let r_cut = 0.5 * drawn_hole_diameter(p, k);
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
    let arm = fiducial_arm(a);
    for f in fiducial_points(a) {
        d.line(fid, f - DVec2::X * arm, f + DVec2::X * arm);
        d.line(fid, f - DVec2::Y * arm, f + DVec2::Y * arm);
    }
    // Label below the sheet, outside the cut, sized to the sheet's width.
    let lines = [
        format!(
            "{} aperture sheet - {} x {} holes Ø{} on {} mm pitch - sheet {} mm",
            job.name, a.cols, a.rows, p.hole_diameter, pitch, p.thickness
        ),
        kerf_note,
        "cut HOLES then OUTLINE; FIDUCIALS engrave only (crosses on lens-cell corners); units mm".to_string(),
    ];
    let (h, lines) = fit_label(&lines, l.size.x);
    for (n, text) in lines.into_iter().enumerate() {
        d.text(label, DVec2::new(0.0, -o - (n as f64 + 1.0) * LABEL_LINE_SPACING * h), h, text, Align::Left);
    }
    d
}

/// The label's cap height (mm) and lines for a sheet `width` mm wide, by the rule at `LABEL_HEIGHT`.
fn fit_label(lines: &[String], width: f64) -> (f64, Vec<String>) {
    let widest = lines.iter().map(|l| text_width(l, 1.0)).fold(0.0, f64::max);
    // The largest height in 0.1 mm steps at which the widest line fits.
    let h = (LABEL_HEIGHT.min(width / widest) * 10.0).floor() / 10.0;
    if h >= LABEL_MIN_HEIGHT {
        return (h, lines.to_vec());
    }
    let h = LABEL_MIN_HEIGHT;
    let column = width.max(text_width(&"x".repeat(LABEL_MIN_CHARS), h));
    (h, lines.iter().flat_map(|l| wrap(l, h, column)).collect())
}

/// `line` in lines no wider than `width` at cap height `h`: broken at spaces, and inside a word only
/// where the word alone is wider, after its last `.`, `-`, `/` or `=` that fits, else at the edge.
fn wrap(line: &str, h: f64, width: f64) -> Vec<String> {
    let fits = |s: &[char]| text_width(&s.iter().collect::<String>(), h) <= width;
    let (mut lines, mut current) = (Vec::new(), Vec::<char>::new());
    for word in line.split(' ') {
        let mut joined = current.clone();
        if !joined.is_empty() {
            joined.push(' ');
        }
        joined.extend(word.chars());
        if fits(&joined) {
            current = joined;
            continue;
        }
        if !current.is_empty() {
            lines.push(current.drain(..).collect());
        }
        current = word.chars().collect();
        while !fits(&current) {
            // The longest prefix that fits (at least one character), cut after its last break mark.
            let n = (1..current.len()).rev().find(|&k| fits(&current[..k])).unwrap_or(1);
            let cut = current[..n].iter().rposition(|c| ".-/=".contains(*c)).map_or(n, |i| i + 1);
            lines.push(current.drain(..cut).collect());
        }
    }
    lines.push(current.into_iter().collect());
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::drawing::Shape;
    use crate::spec::Spec;

    #[test]
    fn label_shrinks_to_the_sheet_then_wraps_at_the_minimum_height() {
        let lines = vec!["a".repeat(40), "bb cc".to_string()];
        let w40 = text_width(&lines[0], 1.0);
        // Wide enough: the nominal height, lines as given.
        assert_eq!(fit_label(&lines, 3.0 * w40), (LABEL_HEIGHT, lines.clone()));
        // Narrower: the largest 0.1 mm step that fits, still one line each.
        let (h, got) = fit_label(&lines, 2.05 * w40);
        assert_eq!((h, &got), (2.0, &lines));
        // Too narrow for the minimum height: wrapped at spaces, every line inside the width.
        let words = vec!["x".repeat(13) + " y yy " + &"z".repeat(6)];
        let width = text_width(&"x".repeat(15), LABEL_MIN_HEIGHT);
        let (h, got) = fit_label(&words, width);
        assert_eq!(h, LABEL_MIN_HEIGHT);
        assert_eq!(got, ["x".repeat(13) + " y", "yy ".to_string() + &"z".repeat(6)]);
        assert!(got.iter().all(|l| text_width(l, h) <= width));
        // A word wider than the column breaks after its last break mark that fits, else at the edge.
        let long = vec!["(aperture.kerf = 0.05) abcdefghijklmnopq".to_string()];
        let (_, got) = fit_label(&long, text_width(&"x".repeat(LABEL_MIN_CHARS), LABEL_MIN_HEIGHT));
        assert_eq!(got, ["(aperture.", "kerf = 0.05)", "abcdefghijkl", "mnopq"]);
        // The column never gets narrower than LABEL_MIN_CHARS characters, however small the sheet.
        let (_, tiny) = fit_label(&long, 1.0);
        assert_eq!(tiny, got);
    }

    #[test]
    fn fiducials_sit_on_interior_corners_clear_of_every_hole() {
        for (rows, cols) in [(3, 4), (2, 2), (1, 5)] {
            let sp = Spec::from_toml(&format!(
                "[array]\nrows = {rows}\ncols = {cols}\npitch = 7\nlens_radius = 7.5\nthickness = 23\n"
            ))
            .unwrap();
            let f = fiducial_points(&sp.design().array);
            let expect = if rows < 2 || cols < 2 { 0 } else { 4.min(((cols - 1).min(2) * (rows - 1).min(2)) as usize) };
            assert_eq!(f.len(), expect, "{rows}x{cols}");
            let d = aperture_sheet_drawing(&sp.job());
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
