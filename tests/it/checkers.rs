//! Self-tests of the interop checkers: each validator, run on hand-made files whose answers are known in
//! closed form, must report them, and must report the faults planted in broken variants. Without these a
//! checker that always said "fine" would pass every other test.

use std::f64::consts::PI;
use std::path::Path;

use serde_json::json;

use crate::cli_util::Dir;
use crate::interop::{
    assert_step_clean, fixture, num, run_check_glb, run_check_step, run_check_stl, try_run_python_check,
};

fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    assert!((got - want).abs() <= rel * want.abs(), "{what}: got {got}, want {want} (rel {rel})");
}

fn assert_bbox(report: &serde_json::Value, key: &str, min: [f64; 3], max: [f64; 3], abs: f64) {
    for (corner, want) in [("min", min), ("max", max)] {
        for (i, w) in want.iter().enumerate() {
            let got = report[key][corner][i].as_f64().unwrap_or_else(|| panic!("no {key}.{corner}: {report:#}"));
            assert!((got - w).abs() <= abs, "{key}.{corner}[{i}] = {got}, want {w}");
        }
    }
}

/// The cube fixture with `from` replaced by `to`, written into `dir`.
fn broken_cube(dir: &Dir, name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(fixture("cube10.step")).unwrap();
    assert!(text.contains(from), "fixture no longer contains {from:?}");
    dir.create(name, text.replacen(from, to, 1))
}

#[test]
fn step_checker_measures_the_hand_written_cube() {
    let r = run_check_step(&fixture("cube10.step"));
    assert_step_clean(&r);
    assert_eq!(r["n_faces"], 6);
    assert_eq!(r["face_types"], json!({"plane": 6}));
    assert_eq!(r["entity_types"]["ADVANCED_FACE"], 6);
    assert_eq!(r["length_units"], json!(["millimetre"]));
    assert_close("cube volume", num(&r, "volume"), 1000.0, 1e-12);
    assert_close("cube area", num(&r, "area"), 600.0, 1e-12);
    assert_bbox(&r, "bbox", [0.0; 3], [10.0; 3], 1e-9);
}

#[test]
fn step_checker_measures_a_spherical_cap_with_a_tight_bbox() {
    // Sphere R 5 about the origin above the plane z = 3: cap height h = 2, base circle radius 4.
    let (r_s, h) = (5.0, 2.0);
    let r = run_check_step(&fixture("cap5.step"));
    assert_step_clean(&r);
    assert_eq!(r["face_types"], json!({"plane": 1, "sphere": 1}));
    assert_eq!(r["sphere_radii"], json!({"5.0": 1}));
    // The reader approximates the circle's pcurve on the sphere (25-pole B-spline, ~3e-3 mm off between
    // the 23 points BRepCheck samples), which biases OpenCASCADE's integrals by ~2e-5: hence 1e-4 here.
    assert_close("cap volume", num(&r, "volume"), PI * h * h * (3.0 * r_s - h) / 3.0, 1e-4);
    assert_close("cap area", num(&r, "area"), 2.0 * PI * r_s * h + PI * 16.0, 1e-4);
    assert!(num(&r, "pcurve_max_deviation") < 0.01, "{r:#}");
    // Optimal bbox: tight on the sphere (a plain Add would enclose its control net).
    assert_bbox(&r, "bbox", [-4.0, -4.0, 3.0], [4.0, 4.0, 5.0], 1e-6);
}

#[test]
fn step_checker_reports_a_dangling_reference_with_its_entity() {
    let dir = Dir::new();
    let bad = broken_cube(&dir, "bad.step", "#109=VERTEX_POINT('',#101);", "#109=VERTEX_POINT('',#999);");
    let r = run_check_step(&bad);
    assert_eq!(r["clean"], false);
    assert!(num(&r, "n_fails") >= 1.0, "{r:#}");
    assert!(r["messages"].as_array().unwrap().iter().any(|m| m["entity"] == "#109"), "{r:#}");
    assert!(!r["console"].as_array().unwrap().is_empty(), "the reader's console error was not captured");
}

#[test]
fn step_checker_reports_an_open_shell() {
    let dir = Dir::new();
    let bad = broken_cube(&dir, "open.step", "(#148,#180,#202,#224,#236,#248)", "(#148,#180,#202,#224,#236)");
    let r = run_check_step(&bad);
    assert_eq!(r["n_solids"], 0, "{r:#}");
    assert_eq!(r["n_shells_closed"], 0, "{r:#}");
}

#[test]
#[should_panic(expected = "not AP214")]
fn step_bar_rejects_a_non_ap214_schema() {
    // OpenCASCADE itself is silent about the schema, so the bar must look at the header.
    let dir = Dir::new();
    let bad = broken_cube(&dir, "ap42.step", "AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }", "ISO-10303-042");
    assert_step_clean(&run_check_step(&bad));
}

#[test]
#[should_panic(expected = "FACE_SURFACE")]
fn step_bar_rejects_face_surface() {
    let dir = Dir::new();
    let bad = broken_cube(&dir, "fs.step", "#148=ADVANCED_FACE(", "#148=FACE_SURFACE(");
    assert_step_clean(&run_check_step(&bad));
}

#[test]
fn step_checker_fails_loudly_on_a_missing_file() {
    let err = try_run_python_check("check_step.py", &[Path::new("/nonexistent/x.step")]).unwrap_err();
    assert_eq!(err.code, Some(1));
    let msg = err.report.as_ref().and_then(|r| r["error"].as_str()).unwrap_or_default().to_owned();
    assert!(msg.contains("FileNotFoundError"), "{err}");
}

/// The tetrahedron of `tetra6.stl` (corners 0, 6x, 6y, 6z), wound outward, as binary STL.
fn binary_tetra() -> Vec<u8> {
    let (o, x, y, z) = ([0.0f32; 3], [6.0, 0.0, 0.0], [0.0, 6.0, 0.0], [0.0, 0.0, 6.0]);
    let facets = [[o, y, x], [o, x, z], [o, z, y], [x, y, z]];
    let mut b = vec![0u8; 80];
    b.extend(4u32.to_le_bytes());
    for f in facets {
        b.extend([0u8; 12]); // zero normal: "compute it from the winding"
        for v in f.iter().flatten() {
            b.extend(v.to_le_bytes());
        }
        b.extend(0u16.to_le_bytes());
    }
    b
}

fn assert_tetra(r: &serde_json::Value) {
    assert_eq!(r["n_triangles"], 4);
    assert_eq!(r["n_vertices"], 4);
    assert_eq!(r["n_edges"], 6);
    assert_eq!(r["euler_number"], 2);
    assert_eq!(r["is_watertight"], true);
    assert_eq!(r["is_winding_consistent"], true);
    assert_eq!(r["outward"], true);
    assert_close("tetra volume", num(r, "volume"), 6f64.powi(3) / 6.0, 1e-12);
    assert_close("tetra signed volume", num(r, "signed_volume"), 36.0, 1e-12);
    // Three right triangles of legs 6 and one equilateral triangle of side 6 sqrt 2.
    assert_close("tetra area", num(r, "area"), 3.0 * 18.0 + 3f64.sqrt() / 4.0 * 72.0, 1e-12);
    assert_eq!(r["n_normals_disagree"], 0);
    assert_bbox(r, "bounds", [0.0; 3], [6.0; 3], 0.0);
}

#[test]
fn stl_checker_measures_the_ascii_tetrahedron() {
    assert_tetra(&run_check_stl(&fixture("tetra6.stl")));
}

#[test]
fn stl_checker_measures_a_binary_tetrahedron() {
    let dir = Dir::new();
    assert_tetra(&run_check_stl(&dir.create("tetra.stl", binary_tetra())));
}

#[test]
fn stl_checker_reports_a_flipped_face() {
    let r = run_check_stl(&fixture("tetra6-flipped.stl"));
    assert_eq!(r["is_watertight"], true, "{r:#}");
    assert_eq!(r["is_winding_consistent"], false, "{r:#}");
    // The flipped face is the only one off the origin, so the signed volume is exactly negated.
    assert_close("flipped signed volume", num(&r, "signed_volume"), -36.0, 1e-12);
    assert_eq!(r["outward"], false);
    assert_eq!(r["n_normals_disagree"], 1);
}

#[test]
fn stl_checker_reports_a_hole() {
    let dir = Dir::new();
    let mut b = binary_tetra();
    b.truncate(80 + 4 + 3 * 50);
    b[80..84].copy_from_slice(&3u32.to_le_bytes());
    let r = run_check_stl(&dir.create("open.stl", b));
    assert_eq!(r["n_triangles"], 3);
    assert_eq!(r["is_watertight"], false, "{r:#}");
}

/// A GLB container around `json` (padded with spaces to 4 bytes, as the spec requires).
fn glb(json: &str, declared_len: Option<u32>) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    j.resize(j.len().div_ceil(4) * 4, b' ');
    let total = 12 + 8 + j.len() as u32;
    let mut b = b"glTF".to_vec();
    b.extend(2u32.to_le_bytes());
    b.extend(declared_len.unwrap_or(total).to_le_bytes());
    b.extend((j.len() as u32).to_le_bytes());
    b.extend(b"JSON");
    b.extend(j);
    b
}

#[test]
fn glb_checker_passes_a_minimal_valid_asset() {
    let dir = Dir::new();
    let r = run_check_glb(&dir.create("min.glb", glb(r#"{"asset":{"version":"2.0"}}"#, None)));
    assert_eq!(r["numErrors"], 0, "{r:#}");
    assert_eq!(r["numWarnings"], 0, "{r:#}");
}

#[test]
fn glb_checker_reports_a_truncated_file() {
    let dir = Dir::new();
    let mut bytes = glb(r#"{"asset":{"version":"2.0"}}"#, None);
    bytes.truncate(16);
    let r = run_check_glb(&dir.create("cut.glb", bytes));
    assert!(num(&r, "numErrors") >= 1.0, "{r:#}");
}

#[test]
fn glb_checker_reports_a_wrong_length_and_a_bad_asset() {
    let dir = Dir::new();
    let r = run_check_glb(&dir.create("bad.glb", glb(r#"{"asset":{"version":"1.0"}}"#, Some(4096))));
    let codes: Vec<&str> = r["messages"].as_array().unwrap().iter().filter_map(|m| m["code"].as_str()).collect();
    assert!(codes.contains(&"GLB_LENGTH_MISMATCH"), "{r:#}");
    assert!(num(&r, "numErrors") >= 2.0, "{r:#}");
}

/// The box `[x0, x1, y_top, y_bottom, font_size]` of the `k`-th text of group `g` in a `check_svg.py` report.
fn svg_box(r: &serde_json::Value, g: &str, k: usize) -> Vec<f64> {
    let b = &r["groups"][g]["text_boxes"][k];
    b.as_array().unwrap_or_else(|| panic!("no box {g}[{k}]: {r:#}")).iter().map(|v| v.as_f64().unwrap()).collect()
}

#[test]
fn svg_checker_measures_text_by_anchor_and_size_and_reports_group_marks() {
    let dir = Dir::new();
    let svg = r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" version="1.1" width="100mm" height="50mm" viewBox="0 0 100 50">
<!-- A: a note -->
<g id="A" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" inkscape:label="A (note)" data-purpose="annotation" stroke="none">
<text x="10" y="20" font-size="10" text-anchor="start">MM</text>
<text x="50" y="20" font-size="10" text-anchor="middle">M</text>
<text x="90" y="20" font-size="5" text-anchor="end">MMMM</text>
<text x="10" y="40" font-size="10" transform="rotate(90 10 40)">rotated</text>
</g>
<g id="B"><text x="0" y="40" font-size="10">ii</text></g>
</svg>
"#;
    let r = try_run_python_check("check_svg.py", &[dir.create("t.svg", svg)]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r["groups"]["A"]["comment"], " A: a note ");
    assert_eq!(r["groups"]["A"]["attributes"]["inkscape:label"], "A (note)");
    assert_eq!(r["groups"]["A"]["attributes"]["data-purpose"], "annotation");
    assert!(r["groups"]["B"]["comment"].is_null() && r["groups"]["B"]["attributes"] == json!({}), "{r:#}");
    assert_eq!(r["groups"]["A"]["counts"], json!({"text": 4}), "the comment is not an element of the group");
    assert_eq!(r["groups"]["A"]["text_boxes"].as_array().unwrap().len(), 3, "rotated text is not measured");
    let (mm, m, mmmm, ii) = (svg_box(&r, "A", 0), svg_box(&r, "A", 1), svg_box(&r, "A", 2), svg_box(&r, "B", 0));
    let w = |b: &[f64]| b[1] - b[0];
    // An M of any sans-serif is 0.75–1 em wide; widths add and scale with the font size.
    assert!(w(&m) > 7.5 && w(&m) < 10.0, "{m:?}");
    assert_close("MM = 2 M", w(&mm), 2.0 * w(&m), 1e-12);
    assert_close("MMMM at half size = MM", w(&mmmm), w(&mm), 1e-12);
    assert!(w(&ii) < 0.5 * w(&mm), "i is narrower than M: {ii:?}");
    // Anchors: start at x, middle centred on x, end at x.
    assert_close("start", mm[0], 10.0, 1e-12);
    assert_close("middle", 0.5 * (m[0] + m[1]), 50.0, 1e-12);
    assert_close("end", mmmm[1], 90.0, 1e-12);
    // Ascent above the baseline, descent below, in proportion to the size; the size is reported.
    assert!(mm[2] < 20.0 - 7.0 && mm[3] > 20.0 + 1.0 && mm[4] == 10.0, "{mm:?}");
    assert_close("half-size ascent", 20.0 - mmmm[2], 0.5 * (20.0 - mm[2]), 1e-12);
}

#[test]
fn dxf_checker_measures_text_with_ezdxf() {
    // A minimal DXF (an ENTITIES section only: ezdxf supplies the Standard style): "MM" at height 2
    // and "M" at height 4 from x = 5, and one centred text that is not measured.
    let text = |x: f64, h: f64, s: &str, extra: &str| {
        format!("0\nTEXT\n8\nL\n10\n{x}\n20\n0.0\n30\n0.0\n40\n{h}\n1\n{s}\n{extra}")
    };
    let dxf = format!(
        "0\nSECTION\n2\nENTITIES\n{}{}{}0\nENDSEC\n0\nEOF\n",
        text(5.0, 2.0, "MM", ""),
        text(5.0, 4.0, "M", ""),
        text(50.0, 2.0, "centred", "72\n1\n11\n50.0\n21\n0.0\n31\n0.0\n")
    );
    let dir = Dir::new();
    let r = try_run_python_check("check_dxf.py", &[dir.create("t.dxf", dxf)]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r["texts"]["L"].as_array().unwrap().len(), 3, "{r:#}");
    let b = r["text_boxes"]["L"].as_array().unwrap();
    assert_eq!(b.len(), 2, "only unrotated left-aligned text is measured: {r:#}");
    let (mm, m): (Vec<f64>, Vec<f64>) = (
        b[0].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect(),
        b[1].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect(),
    );
    assert_eq!((mm[0], mm[2], m[0], m[2]), (5.0, 2.0, 5.0, 4.0), "{r:#}");
    // Twice the height, half the characters: the same width; an M is about its cap height wide.
    assert_close("M at 4 = MM at 2", m[1] - m[0], mm[1] - mm[0], 1e-9);
    assert!(m[1] - m[0] > 0.6 * 4.0 && m[1] - m[0] < 1.4 * 4.0, "{m:?}");
    assert!(r["text_font"].as_str().is_some_and(|f| !f.is_empty()), "{r:#}");
}
