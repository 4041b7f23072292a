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
