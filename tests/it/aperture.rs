//! The aperture sheet as `lensmold build` writes it, judged by outside readers against closed forms
//! computed here from the spec's numbers: ezdxf (DXF), the XML parser (SVG), OpenCASCADE (STEP),
//! trimesh (STL) and an independent Excellon reader. Three specs: the paper's default, a small-pitch
//! non-square one with kerf, and a coarse one with shrinkage (the sheet ignores shrinkage: it is cut
//! to the cured part).

use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::{assert_step_clean, num, run_check_step_with, run_check_stl, run_python_check};

/// The numbers a test needs, restated from the spec text (not read from the library).
struct Case {
    toml: String,
    rows: usize,
    cols: usize,
    pitch: f64,
    hole: f64,
    sheet: f64,
    kerf: f64,
    max_deviation: f64,
}

fn default_case() -> Case {
    Case { toml: String::new(), rows: 33, cols: 33, pitch: 7.0, hole: 0.5, sheet: 2.0, kerf: 0.0, max_deviation: 0.005 }
}

fn small_pitch_case() -> Case {
    Case {
        toml: "name = \"fine\"\n[array]\nrows = 3\ncols = 5\npitch = 4\nlens_radius = 3.2\nthickness = 6\n[aperture]\nhole_diameter = 0.8\nsheet_thickness = 1.2\nkerf = 0.1\n[mesh]\nmax_deviation = 0.002\n".into(),
        rows: 3,
        cols: 5,
        pitch: 4.0,
        hole: 0.8,
        sheet: 1.2,
        kerf: 0.1,
        max_deviation: 0.002,
    }
}

fn coarse_case() -> Case {
    Case {
        toml: "name = \"coarse\"\n[array]\nrows = 7\ncols = 2\npitch = 10\nlens_radius = 9\nthickness = 15\n[material]\nlinear_shrinkage = 0.02\n[aperture]\nhole_diameter = 2.5\nsheet_thickness = 3\n".into(),
        rows: 7,
        cols: 2,
        pitch: 10.0,
        hole: 2.5,
        sheet: 3.0,
        kerf: 0.0,
        max_deviation: 0.005,
    }
}

/// Build `case` into a fresh temp dir (folder `out`) with the real binary.
fn build(case: &Case) -> Dir {
    let dir = Dir::new();
    dir.create("spec.toml", &case.toml);
    dir.command().args(["build", "spec.toml", "-o", "out", "-q"]).run().assert_success();
    dir
}

/// Hole centres on the lens grid, row-major, sorted for comparison.
fn grid(case: &Case) -> Vec<[f64; 2]> {
    let mut v: Vec<[f64; 2]> = (0..case.rows)
        .flat_map(|j| (0..case.cols).map(move |i| [(i as f64 + 0.5) * case.pitch, (j as f64 + 0.5) * case.pitch]))
        .collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

fn sorted_xy(points: impl Iterator<Item = [f64; 2]>) -> Vec<[f64; 2]> {
    let mut v: Vec<[f64; 2]> = points.collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v
}

fn assert_same_points(got: &[[f64; 2]], want: &[[f64; 2]], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: count");
    for (g, w) in got.iter().zip(want) {
        assert!((g[0] - w[0]).abs() <= tol && (g[1] - w[1]).abs() <= tol, "{what}: {g:?} vs {w:?}");
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn check_dxf(dir: &Dir, case: &Case) {
    let r = run_python_check("check_dxf.py", &[dir.path().join("out/aperture-sheet.dxf")]);
    assert_eq!(r["audit_errors"], serde_json::json!([]), "ezdxf audit errors: {r:#}");
    assert_eq!(r["audit_fixes"], serde_json::json!([]), "ezdxf audit had to fix: {}", r["audit_fixes"]);
    assert!(r["dxfversion"].as_str().unwrap() >= "AC1015", "R2000 or later");
    assert_eq!(r["insunits"], 4, "$INSUNITS = mm");
    let n = case.rows * case.cols;
    assert_eq!(r["counts"]["HOLES"], serde_json::json!({ "CIRCLE": n }), "only true circles on HOLES");
    let r_cut = 0.5 * (case.hole - case.kerf);
    let circles = r["circles"]["HOLES"].as_array().unwrap();
    for c in circles {
        assert!((f(&c[2]) - r_cut).abs() < 1e-12, "radius {} vs (d - kerf)/2 = {r_cut}", c[2]);
    }
    let got = sorted_xy(circles.iter().map(|c| [f(&c[0]), f(&c[1])]));
    assert_same_points(&got, &grid(case), 1e-12, "DXF hole centres");
    // The outline: one closed 4-point polyline, kerf/2 outside the sheet.
    let polys = r["polylines"]["OUTLINE"].as_array().unwrap();
    assert_eq!(polys.len(), 1);
    assert_eq!(polys[0]["closed"], true);
    let o = 0.5 * case.kerf;
    let (w, h) = (case.cols as f64 * case.pitch, case.rows as f64 * case.pitch);
    let pts = sorted_xy(polys[0]["points"].as_array().unwrap().iter().map(|p| [f(&p[0]), f(&p[1])]));
    assert_same_points(
        &pts,
        &sorted_xy([[-o, -o], [w + o, -o], [w + o, h + o], [-o, h + o]].into_iter()),
        1e-12,
        "outline",
    );
    // Fiducials on their own layer, lines only; the kerf is stated in the label when applied.
    let fid = &r["counts"]["FIDUCIALS"];
    assert!(fid["LINE"].as_u64().unwrap() >= 2 && fid.as_object().unwrap().len() == 1, "{fid}");
    // The label's lines, joined: narrow sheets wrap it (at spaces, long words after a `.`).
    let label: Vec<&str> = r["texts"]["LABEL"].as_array().unwrap().iter().map(|t| t.as_str().unwrap()).collect();
    let label = label.join(" ");
    if case.kerf > 0.0 {
        // Stated to 3 decimals, trailing zeros trimmed (0.8 − 0.1 → "0.7").
        let drawn = format!("{:.3}", case.hole - case.kerf);
        let drawn = drawn.trim_end_matches('0').trim_end_matches('.');
        assert!(label.contains("kerf") && label.contains(&format!("diameter {drawn} ")), "{label}");
    }
}

fn check_svg(dir: &Dir, case: &Case) {
    let r = run_python_check("check_svg.py", &[dir.path().join("out/aperture-sheet.svg")]);
    assert_eq!((r["width_unit"].as_str(), r["height_unit"].as_str()), (Some("mm"), Some("mm")));
    let vb: Vec<f64> = r["view_box"].as_array().unwrap().iter().map(f).collect();
    // 1 user unit = 1 mm: the viewBox has the same size as the page.
    assert!((vb[2] - num(&r, "width")).abs() < 1e-12 && (vb[3] - num(&r, "height")).abs() < 1e-12, "{vb:?}");
    let holes = &r["groups"]["HOLES"];
    let n = case.rows * case.cols;
    assert_eq!(holes["counts"], serde_json::json!({ "circle": n }));
    let r_cut = 0.5 * (case.hole - case.kerf);
    for c in holes["circles"].as_array().unwrap() {
        assert!((f(&c[2]) - r_cut).abs() < 1e-12);
    }
    // SVG's y runs down: the writer stores y as −y.
    let got = sorted_xy(holes["circles"].as_array().unwrap().iter().map(|c| [f(&c[0]), -f(&c[1])]));
    assert_same_points(&got, &grid(case), 1e-12, "SVG hole centres");
    let outline = holes_outline(&r["groups"]["OUTLINE"]);
    let o = 0.5 * case.kerf;
    let (w, h) = (case.cols as f64 * case.pitch, case.rows as f64 * case.pitch);
    assert_same_points(
        &sorted_xy(outline.into_iter()),
        &sorted_xy([[-o, -o], [w + o, -o], [w + o, h + o], [-o, h + o]].into_iter()),
        1e-12,
        "SVG outline",
    );
    // Everything drawn lies inside the viewBox.
    for p in grid(case) {
        assert!(p[0] > vb[0] && p[0] < vb[0] + vb[2] && -p[1] > vb[1] && -p[1] < vb[1] + vb[3]);
    }
}

/// The corner points of the OUTLINE group's single `M x y L … Z` path, back in the y-up frame.
fn holes_outline(group: &Value) -> Vec<[f64; 2]> {
    let paths = group["paths"].as_array().unwrap();
    assert_eq!(paths.len(), 1, "one outline path");
    let d = paths[0].as_str().unwrap();
    assert!(d.ends_with('Z'), "closed: {d}");
    let nums: Vec<f64> = d.split(['M', 'L', 'Z', ' ']).filter(|s| !s.is_empty()).map(|s| s.parse().unwrap()).collect();
    let mut pts: Vec<[f64; 2]> = nums.chunks(2).map(|c| [c[0], -c[1]]).collect();
    // The path returns to its start before closing.
    if pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    pts
}

fn check_step(dir: &Dir, case: &Case) {
    // pcurve sampling is for spheres; planes and cylinders have exact pcurves, so skip it (it costs seconds on 1089 holes).
    let r = run_check_step_with(&dir.path().join("out/aperture-sheet.step"), &["--pcurve-samples", "0"]);
    assert_step_clean(&r);
    let n = case.rows * case.cols;
    // The top and bottom split into runs of up to 11 cells along each row (lensmold's
    // CELLS_PER_FACE, so OpenCASCADE reads it fast), four sides.
    let planes = 2 * case.rows * case.cols.div_ceil(11) + 4;
    assert_eq!(r["face_types"], serde_json::json!({ "cylinder": n, "plane": planes }), "{r:#}");
    let key = format!("{}", 0.5 * case.hole);
    assert_eq!(r["cylinder_radii"], serde_json::json!({ key: n }), "finished radius d/2, no kerf");
    let (w, h) = (case.cols as f64 * case.pitch, case.rows as f64 * case.pitch);
    let exact = (w * h - n as f64 * std::f64::consts::PI * (0.5 * case.hole).powi(2)) * case.sheet;
    let v = num(&r, "volume");
    assert!((v - exact).abs() / exact < 1e-9, "OpenCASCADE volume {v} vs (L·W − n·π·r²)·t = {exact}");
    let bb = &r["bbox"];
    for (k, want) in [(0, 0.0), (1, 0.0), (2, -case.sheet)] {
        assert!((f(&bb["min"][k]) - want).abs() < 1e-6, "{bb}");
    }
    for (k, want) in [(0, w), (1, h), (2, 0.0)] {
        assert!((f(&bb["max"][k]) - want).abs() < 1e-6, "{bb}");
    }
}

fn check_stl(dir: &Dir, case: &Case, manifest: &Value) {
    let r = run_check_stl(&dir.path().join("out/aperture-sheet.stl"));
    assert_eq!(r["is_watertight"], true);
    assert_eq!(r["is_winding_consistent"], true);
    assert_eq!(r["outward"], true);
    assert_eq!(r["n_degenerate"], 0);
    let n = case.rows * case.cols;
    // A closed surface of genus n (one handle per through-hole): χ = 2 − 2n.
    assert_eq!(r["euler_number"], 2 - 2 * n as i64);
    let sheet = &manifest["aperture_sheet"];
    let m = sheet["segments_per_hole"].as_u64().unwrap() as f64;
    let rad = 0.5 * case.hole;
    // The chosen polygon meets the bound by its sagitta, and the measured figure is that sagitta.
    let sagitta = rad * (1.0 - (std::f64::consts::PI / m).cos());
    assert!(sagitta <= case.max_deviation, "{m} segments: sagitta {sagitta}");
    let measured = f(&sheet["measured_max_deviation_mm"]);
    assert!(
        measured <= case.max_deviation && (measured - sagitta).abs() < 1e-5,
        "measured {measured} vs sagitta {sagitta}"
    );
    let (w, h) = (case.cols as f64 * case.pitch, case.rows as f64 * case.pitch);
    let polygon = 0.5 * m * rad * rad * (std::f64::consts::TAU / m).sin();
    let expect = (w * h - n as f64 * polygon) * case.sheet;
    let v = num(&r, "volume");
    assert!((v - expect).abs() / expect < 1e-6, "trimesh volume {v} vs inscribed-polygon plate {expect}");
}

fn check_drl(dir: &Dir, case: &Case) {
    let r = run_python_check("check_drl.py", &[dir.path().join("out/aperture-sheet.drl")]);
    assert_eq!(r["units"], "mm");
    assert_eq!(r["absolute"], true);
    assert_eq!(r["tools"], serde_json::json!({ "1": case.hole }), "one tool at the finished diameter");
    let hits = r["hits"].as_array().unwrap();
    let got = sorted_xy(hits.iter().map(|h| [f(&h[0]), f(&h[1])]));
    assert_same_points(&got, &grid(case), 1e-12, "drill hits");
    // Serpentine: consecutive hits are never more than one pitch apart (a diagonal at a row change
    // would be √2 pitch; a return to the row start, the whole width).
    for w in hits.windows(2) {
        let d = (f(&w[1][0]) - f(&w[0][0])).hypot(f(&w[1][1]) - f(&w[0][1]));
        assert!(d <= case.pitch * (1.0 + 1e-12), "jump of {d} mm");
    }
}

fn check_all(case: Case) {
    // The default spec (no spec file) is the shared build of the embedded spec.
    let built;
    let dir = if case.toml.is_empty() {
        &crate::cases::embedded().dir
    } else {
        built = build(&case);
        &built
    };
    let manifest: Value = serde_json::from_slice(&dir.read("out/build.json")).unwrap();
    for name in
        ["aperture-sheet.dxf", "aperture-sheet.svg", "aperture-sheet.step", "aperture-sheet.stl", "aperture-sheet.drl"]
    {
        assert!(manifest["files"].as_array().unwrap().iter().any(|f| f["name"] == name), "{name} not in build.json");
    }
    let sheet = &manifest["aperture_sheet"];
    assert_eq!(sheet["holes"], case.rows * case.cols);
    assert_eq!(sheet["cylindrical_faces"], case.rows * case.cols);
    assert!((f(&sheet["drawn_hole_diameter_mm"]) - (case.hole - case.kerf)).abs() < 1e-15);
    // OpenCASCADE takes the longest (its STEP translator fixes up a face with n hole loops in
    // roughly quadratic time: ~15 s for the default 1089); the other readers run meanwhile.
    std::thread::scope(|s| {
        let step = s.spawn(|| check_step(dir, &case));
        check_dxf(dir, &case);
        check_svg(dir, &case);
        check_drl(dir, &case);
        check_stl(dir, &case, &manifest);
        step.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
    });
}

#[test]
fn default_sheet_outputs_match_closed_forms() {
    check_all(default_case());
}

#[test]
fn small_pitch_sheet_with_kerf_matches_closed_forms() {
    check_all(small_pitch_case());
}

#[test]
fn coarse_sheet_with_shrinkage_is_cut_to_the_cured_pitch() {
    check_all(coarse_case());
}
