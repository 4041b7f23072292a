//! Text in the drawings against real font metrics: the aperture sheet's label sized to the sheet and
//! marked as not for cutting (issue 14, item 9), and every text of both drawings inside the SVG view
//! box. The SVG boxes are measured in DejaVu Sans (`check_svg.py`), the DXF ones by ezdxf's
//! `text_size` in the font it resolves for the `txt` style (`check_dxf.py`).
//!
//! The rule restated from `fabrication/sheet.rs`: cap height 2.5 mm while the longest line fits the
//! sheet's width, smaller until it does, down to 1.8 mm; below that, 1.8 mm with the lines wrapped to
//! the sheet's width, in a column never narrower than 12 characters of the 0.65-em estimate (20.06 mm).

use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

const NOMINAL: f64 = 2.5;
const MINIMUM: f64 = 1.8;
/// The narrowest label column (mm): 12 characters at 1.8 mm, 0.65 em each, cap height 0.7 em.
const MIN_COLUMN: f64 = 12.0 * MINIMUM * 0.65 / 0.7;

/// How the label must come out on a sheet.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fit {
    /// 2.5 mm, the three lines as written.
    Nominal,
    /// Between 1.8 and 2.5 mm, the three lines as written.
    Scaled,
    /// 1.8 mm, wrapped inside the sheet's width.
    Wrapped,
    /// 1.8 mm, wrapped in the minimum column, which is wider than the sheet.
    MinColumn,
}

struct Sheet {
    /// Spec text; empty for the embedded spec.
    toml: &'static str,
    name: &'static str,
    rows: u32,
    cols: u32,
    pitch: f64,
    kerf: f64,
    fit: Fit,
}

const SHEETS: [Sheet; 4] = [
    Sheet { toml: "", name: "sims2016", rows: 33, cols: 33, pitch: 7.0, kerf: 0.0, fit: Fit::Nominal },
    Sheet {
        toml: "name = \"strip\"\n[array]\nrows = 1\ncols = 33\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[aperture]\nkerf = 0.05\n",
        name: "strip",
        rows: 1,
        cols: 33,
        pitch: 7.0,
        kerf: 0.05,
        fit: Fit::Scaled,
    },
    Sheet {
        toml: "name = \"three\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n",
        name: "three",
        rows: 3,
        cols: 3,
        pitch: 7.0,
        kerf: 0.0,
        fit: Fit::Wrapped,
    },
    Sheet {
        toml: "name = \"one\"\n[array]\nrows = 1\ncols = 1\npitch = 7\nlens_radius = 7.5\nthickness = 23\n",
        name: "one",
        rows: 1,
        cols: 1,
        pitch: 7.0,
        kerf: 0.0,
        fit: Fit::MinColumn,
    },
];

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn boxes(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list: {v}"))
        .iter()
        .map(|b| b.as_array().unwrap().iter().map(f).collect())
        .collect()
}

/// A sheet's build: its own folder, or for the embedded spec (no spec file) the shared build of it.
enum SheetBuild {
    Own(Dir),
    Embedded,
}

impl std::ops::Deref for SheetBuild {
    type Target = Dir;
    fn deref(&self) -> &Dir {
        match self {
            SheetBuild::Own(dir) => dir,
            SheetBuild::Embedded => &crate::cases::embedded().dir,
        }
    }
}

fn build(sheet: &Sheet) -> SheetBuild {
    if sheet.toml.is_empty() {
        return SheetBuild::Embedded;
    }
    let dir = Dir::new();
    dir.create("spec.toml", sheet.toml);
    dir.command().args(["build", "spec.toml", "-o", "out", "-q"]).run().assert_success();
    SheetBuild::Own(dir)
}

/// Text without any whitespace, to compare wrapped lines with the sentence they came from.
fn squeeze(s: &str) -> String {
    s.chars().filter(|c| !c.is_whitespace()).collect()
}

#[test]
fn sheet_label_fits_the_sheet_and_is_marked_not_for_cutting() {
    for sheet in &SHEETS {
        let what = format!("{} {}x{}", sheet.name, sheet.cols, sheet.rows);
        let dir = build(sheet);
        let o = 0.5 * sheet.kerf;
        let width = sheet.cols as f64 * sheet.pitch;
        // The label's column: the sheet (inside its outline), or the minimum column from the sheet's edge.
        let (x_lo, x_hi) = if sheet.fit == Fit::MinColumn {
            assert!(width < MIN_COLUMN, "{what}: the case must be narrower than the minimum column");
            (0.0, MIN_COLUMN)
        } else {
            (-o, width + o)
        };

        let svg = run_python_check("check_svg.py", &[dir.path().join("out/aperture-sheet.svg")]);
        assert!(svg["font"].as_str().unwrap().ends_with("DejaVuSans.ttf"), "measured in {}", svg["font"]);
        let label = &svg["groups"]["LABEL"];
        // Marked three ways as not a cut; the other layers are not marked.
        assert!(label["comment"].as_str().unwrap_or("").contains("not a cut"), "{what}: {}", label["comment"]);
        assert_eq!(label["attributes"]["data-purpose"], "annotation", "{what}");
        assert!(label["attributes"]["inkscape:label"].as_str().unwrap().contains("not cut"), "{what}");
        for layer in ["HOLES", "OUTLINE", "FIDUCIALS"] {
            let g = &svg["groups"][layer];
            assert!(g["comment"].is_null() && g["attributes"].get("data-purpose").is_none(), "{what}: {layer} {g}");
        }
        let texts: Vec<&str> = label["texts"].as_array().unwrap().iter().map(|t| t.as_str().unwrap()).collect();
        assert_eq!(label["counts"], serde_json::json!({ "text": texts.len() }), "{what}: the label holds only text");

        // Sized by the rule; nothing lost in the wrapping.
        let lines = match sheet.fit {
            Fit::Nominal | Fit::Scaled => texts.len() == 3,
            Fit::Wrapped | Fit::MinColumn => texts.len() > 3,
        };
        assert!(lines, "{what}: {} lines for {:?}", texts.len(), sheet.fit);
        let joined = squeeze(&texts.concat());
        let first = format!(
            "{} aperture sheet - {} x {} holes Ø0.5 on 7 mm pitch - sheet 2 mm",
            sheet.name, sheet.cols, sheet.rows
        );
        assert!(joined.starts_with(&squeeze(&first)) && joined.ends_with("unitsmm"), "{what}: {texts:?}");

        let vb: Vec<f64> = svg["view_box"].as_array().unwrap().iter().map(f).collect();
        let svg_boxes = boxes(&label["text_boxes"]);
        assert_eq!(svg_boxes.len(), texts.len());
        let font_sizes: Vec<f64> = svg_boxes.iter().map(|b| b[4]).collect();
        let cap = 0.7 * font_sizes[0];
        assert!(font_sizes.iter().all(|&s| s == font_sizes[0]), "{what}: one height");
        match sheet.fit {
            Fit::Nominal => assert!((cap - NOMINAL).abs() < 1e-12, "{what}: {cap}"),
            Fit::Scaled => assert!(cap > MINIMUM && cap < NOMINAL, "{what}: {cap}"),
            Fit::Wrapped | Fit::MinColumn => assert!((cap - MINIMUM).abs() < 1e-12, "{what}: {cap}"),
        }
        for (b, t) in svg_boxes.iter().zip(&texts) {
            // Inside the view box, horizontally and from ascender to descender.
            assert!(
                b[0] >= vb[0] && b[1] <= vb[0] + vb[2] && b[2] >= vb[1] && b[3] <= vb[1] + vb[3],
                "{what}: {t:?} {b:?} vs view box {vb:?}"
            );
            // Inside the label's column, and below the sheet (SVG y runs down; the outline's bottom is at y = o).
            assert!(b[0] >= x_lo - 1e-9 && b[1] <= x_hi + 1e-9, "{what}: {t:?} spans {b:?}, column [{x_lo}, {x_hi}]");
            assert!(b[2] > o, "{what}: {t:?} reaches into the sheet: {b:?}");
        }

        // The DXF: the same heights, every text on LABEL, each inside the column by ezdxf's measure.
        let dxf = run_python_check("check_dxf.py", &[dir.path().join("out/aperture-sheet.dxf")]);
        assert_eq!(dxf["audit_errors"], serde_json::json!([]), "{what}: {dxf:#}");
        assert_eq!(dxf["audit_fixes"], serde_json::json!([]), "{what}");
        assert_eq!(
            dxf["texts"].as_object().unwrap().keys().collect::<Vec<_>>(),
            ["LABEL"],
            "{what}: text only on LABEL"
        );
        let dxf_boxes = boxes(&dxf["text_boxes"]["LABEL"]);
        assert_eq!(dxf_boxes.len(), texts.len(), "{what}");
        for (b, t) in dxf_boxes.iter().zip(&texts) {
            assert!((b[2] - cap).abs() < 1e-9, "{what}: DXF height {} vs SVG cap height {cap}", b[2]);
            assert!(b[0] >= x_lo - 1e-9 && b[1] <= x_hi + 1e-9, "{what}: {t:?} spans {b:?} in {}", dxf["text_font"]);
        }
    }
}

#[test]
fn every_drawing_text_lies_inside_the_svg_view_box() {
    // The shop drawing's dimension notes sit at its left and right extents; with the extents estimated
    // at 0.7 × the cap height per character, "4x R3 CORNER RELIEF, DEPTH 24.135" ran 7 mm past the left.
    let dir = build(&SHEETS[2]);
    for file in ["mold-drawing.svg", "aperture-sheet.svg"] {
        let svg = run_python_check("check_svg.py", &[dir.path().join("out").join(file)]);
        let vb: Vec<f64> = svg["view_box"].as_array().unwrap().iter().map(f).collect();
        let mut measured = 0;
        for (layer, g) in svg["groups"].as_object().unwrap() {
            for b in boxes(&g["text_boxes"]) {
                measured += 1;
                assert!(b[0] >= vb[0] && b[1] <= vb[0] + vb[2], "{file} {layer}: text spans {b:?}, view box {vb:?}");
                assert!(b[2] >= vb[1] && b[3] <= vb[1] + vb[3], "{file} {layer}: text spans {b:?}, view box {vb:?}");
            }
        }
        assert!(measured >= 3, "{file}: only {measured} texts measured");
    }
}
