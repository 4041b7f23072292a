//! The mold shop drawing (DXF judged by ezdxf, SVG by the XML parser) and the machining aids in
//! `build.json` / `fabrication.md`, against closed forms computed here from the spec's numbers.

use serde_json::Value;

use crate::cases::{build, embedded, Case, DEFAULT};
use crate::cli_util::Dir;
use crate::interop::run_python_check;

const SHRINK: Case = Case {
    name: "shrink",
    rows: 4,
    cols: 6,
    pitch: 5.0,
    radius: 4.0,
    thickness: 12.0,
    shrinkage: 0.025,
    tolerance: 0.02,
    wall: 8.0,
    floor: 6.0,
    pour: 2.0,
    corner_radius: 1.5,
    max_dev: 0.002,
    ..DEFAULT
};

const SINGLE_ROW: Case = Case {
    name: "row",
    rows: 1,
    cols: 3,
    pitch: 12.0,
    radius: 20.0,
    thickness: 9.0,
    wall: 4.8,
    hole_diameter: 0.1,
    ..DEFAULT
};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Dimension text as a drawing shows it: 3 decimals, trailing zeros trimmed.
fn dim(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn check_drawing_dxf(dir: &Dir, c: &Case) {
    let r = run_python_check("check_dxf.py", &[dir.path().join("out/mold-drawing.dxf")]);
    assert_eq!(r["audit_errors"], serde_json::json!([]), "{r:#}");
    assert_eq!(r["audit_fixes"], serde_json::json!([]), "{}", r["audit_fixes"]);
    assert_eq!(r["insunits"], 4);
    let s = c.scale();
    let (sr, sw) = (s * c.radius, s * c.pitch);
    let ([px, py], top) = (c.pocket(), c.top());

    // Section A–A: one closed profile with one exact arc per dimple of the row.
    let sec = r["polylines"]["SECTION_A"].as_array().unwrap();
    assert_eq!(sec.len(), 1);
    assert_eq!(sec[0]["closed"], true);
    let pts: Vec<[f64; 2]> = sec[0]["points"].as_array().unwrap().iter().map(|p| [f(&p[0]), f(&p[1])]).collect();
    let (min_x, max_x) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[0]), b.max(p[0])));
    let (min_y, max_y) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p[1]), b.max(p[1])));
    assert!((min_x + c.wall).abs() < 1e-9 && (max_x - (px + c.wall)).abs() < 1e-9, "section x extent {min_x}..{max_x}");
    assert!((max_y - min_y - top).abs() < 1e-9, "section height {} vs {top}", max_y - min_y);
    let arcs = sec[0]["arcs"].as_array().unwrap();
    assert_eq!(arcs.len(), c.mold_cols() as usize, "one arc per dimple (trim rings included)");
    // Half the arc's angle: the section meets the cell edges half a pitch from the centre.
    let phi = (0.5 * sw / sr).asin().to_degrees();
    let mut xs: Vec<f64> = Vec::new();
    for a in arcs {
        assert!((f(&a[2]) - sr).abs() < 1e-9, "arc radius {} vs s·R = {sr}", a[2]);
        // Sphere centres sit s·R above the dimple bottoms, which are `floor` above the block bottom.
        assert!((f(&a[1]) - min_y - (c.floor + sr)).abs() < 1e-9, "arc centre height");
        let span = (f(&a[4]) - f(&a[3])).rem_euclid(360.0);
        assert!((span - 2.0 * phi).abs() < 1e-7, "arc span {span} vs 2·{phi}");
        xs.push(f(&a[0]));
    }
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for (i, x) in xs.iter().enumerate() {
        assert!((x - (i as f64 + 0.5) * sw).abs() < 1e-9, "arc centre x {x}");
    }
    // Detail B: the same arcs enlarged by a standard scale.
    let det = &r["polylines"]["DETAIL_B"].as_array().unwrap()[0];
    let det_arcs = det["arcs"].as_array().unwrap();
    assert_eq!(det_arcs.len(), c.mold_cols().min(2) as usize);
    let k = f(&det_arcs[0][2]) / sr;
    assert!([1.0, 2.0, 5.0, 10.0, 20.0, 50.0].iter().any(|s| (k - s).abs() < 1e-9), "detail scale {k}");
    // Top view: block and pocket outlines; one centre mark (two lines) per dimple plus the detail's.
    let tv = r["polylines"]["TOP_VIEW"].as_array().unwrap();
    assert_eq!(tv.len(), 2);
    let extents: Vec<[f64; 4]> = tv
        .iter()
        .map(|p| {
            let xs: Vec<f64> = p["points"].as_array().unwrap().iter().map(|q| f(&q[0])).collect();
            let ys: Vec<f64> = p["points"].as_array().unwrap().iter().map(|q| f(&q[1])).collect();
            [
                xs.iter().cloned().fold(f64::MAX, f64::min),
                ys.iter().cloned().fold(f64::MAX, f64::min),
                xs.iter().cloned().fold(f64::MIN, f64::max),
                ys.iter().cloned().fold(f64::MIN, f64::max),
            ]
        })
        .collect();
    let want = [[-c.wall, -c.wall, px + c.wall, py + c.wall], [0.0, 0.0, px, py]];
    for (e, w) in extents.iter().zip(want) {
        for k in 0..4 {
            assert!((e[k] - w[k]).abs() < 1e-9, "top view outline {e:?} vs {w:?}");
        }
    }
    // The pocket's four corner reliefs: arcs of mold.corner_radius (default 3) centred on the outward
    // diagonals, cutting both walls a quarter radius from the corner (`Case::relief_offset`).
    let rc = c.corner_radius;
    let relief_arcs = tv[1]["arcs"].as_array().unwrap();
    assert_eq!(relief_arcs.len(), 4, "{relief_arcs:?}");
    let mut centres: Vec<[f64; 2]> = relief_arcs.iter().map(|a| [f(&a[0]), f(&a[1])]).collect();
    centres.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut want_c = c.relief_centres().to_vec();
    want_c.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for (a, (g, w)) in relief_arcs.iter().zip(centres.iter().zip(&want_c)) {
        assert!((f(&a[2]) - rc).abs() < 1e-9, "relief radius {}", a[2]);
        assert!((g[0] - w[0]).abs() < 1e-9 && (g[1] - w[1]).abs() < 1e-9, "relief centre {g:?} vs {w:?}");
        // The long way round: more than a half turn outside the pocket.
        assert!((f(&a[4]) - f(&a[3])).rem_euclid(360.0) > 180.0);
    }
    // The trim line: the lenses' outline inside the trim rings, on its own phantom layer.
    if c.trim_rings > 0 {
        let trim = r["polylines"]["TRIM_LINE"].as_array().unwrap();
        assert_eq!(trim.len(), 1, "{trim:?}");
        let pts: Vec<[f64; 2]> = trim[0]["points"].as_array().unwrap().iter().map(|p| [f(&p[0]), f(&p[1])]).collect();
        let n = c.trim_rings as f64;
        let want = [n * sw, n * sw, (n + c.cols as f64) * sw, (n + c.rows as f64) * sw];
        let got = pts.iter().fold([f64::MAX, f64::MAX, f64::MIN, f64::MIN], |e, p| {
            [e[0].min(p[0]), e[1].min(p[1]), e[2].max(p[0]), e[3].max(p[1])]
        });
        assert!(got.iter().zip(want).all(|(g, w)| (g - w).abs() < 1e-9), "trim line {got:?} vs {want:?}");
    }
    let marks = r["counts"]["CENTRES"]["LINE"].as_u64().unwrap();
    assert_eq!(marks, 2 * c.mold_cells() as u64 + 2 * c.mold_cols().min(2) as u64);
    // Key dimensions and the ISO 1101 surface-profile frame (symbol U+2313, zone 2·tol).
    let dims: Vec<String> =
        r["texts"]["DIMENSIONS"].as_array().unwrap().iter().map(|t| t.as_str().unwrap().to_string()).collect();
    for want in [
        dim(px + 2.0 * c.wall),
        dim(px),
        dim(top),
        format!("SR{}", dim(sr)),
        format!("{} FLOOR", dim(c.floor)),
        format!("{} WALL", dim(c.wall)),
    ] {
        assert!(dims.contains(&want), "dimension {want:?} missing from {dims:?}");
    }
    if c.cols >= 2 {
        assert!(dims.contains(&dim(sw)), "pitch {} missing from {dims:?}", dim(sw));
    }
    let tol: Vec<String> =
        r["texts"]["TOLERANCE"].as_array().unwrap().iter().map(|t| t.as_str().unwrap().to_string()).collect();
    assert!(tol.contains(&"\u{2313}".to_string()) && tol.contains(&dim(2.0 * c.tolerance)), "{tol:?}");
    let notes = r["texts"]["NOTES"].to_string();
    assert!(notes.contains(&format!("profile of a surface {}", dim(2.0 * c.tolerance))), "{notes}");
}

fn check_drawing_svg(dir: &Dir, c: &Case) {
    let r = run_python_check("check_svg.py", &[dir.path().join("out/mold-drawing.svg")]);
    assert_eq!((r["width_unit"].as_str(), r["height_unit"].as_str()), (Some("mm"), Some("mm")));
    let vb: Vec<f64> = r["view_box"].as_array().unwrap().iter().map(f).collect();
    assert!((vb[2] - f(&r["width"])).abs() < 1e-12 && (vb[3] - f(&r["height"])).abs() < 1e-12);
    let sec = &r["groups"]["SECTION_A"]["paths"].as_array().unwrap()[0];
    let d = sec.as_str().unwrap();
    assert_eq!(d.matches('A').count(), c.mold_cols() as usize, "one SVG arc per dimple: {d}");
    let sr = c.radius / (1.0 - c.shrinkage);
    // Every arc command carries the cavity radius (rx = ry).
    for cmd in d.split('A').skip(1) {
        let rx: f64 = cmd.split(' ').next().unwrap().parse().unwrap();
        assert!((rx - sr).abs() < 1e-9, "{rx} vs {sr}");
    }
    let texts = r["groups"]["DIMENSIONS"]["texts"].to_string();
    assert!(texts.contains(&format!("SR{}", dim(sr))), "{texts}");
    assert!(r["groups"]["TOLERANCE"]["texts"].to_string().contains('\u{2313}'));
}

/// The cusp height between two ball passes, found numerically: the cusp lies on the bisector of the
/// two contact directions; bisect along it for the point at distance r from a ball centre.
fn numeric_scallop(step: f64, r: f64, big_r: f64) -> f64 {
    let alpha = step / big_r;
    let centre = |sign: f64| (big_r - r) * glam::DVec2::new((0.5 * alpha * sign).sin(), -(0.5 * alpha).cos());
    let c1 = centre(1.0);
    // Along the bisector (straight down from the sphere centre): distance t from the centre.
    let (mut lo, mut hi) = (big_r - r, big_r);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (glam::DVec2::new(0.0, -mid) - c1).length() < r {
            lo = mid
        } else {
            hi = mid
        }
    }
    big_r - lo
}

fn check_machining(dir: &Dir, c: &Case, stdout: &str) {
    let m: Value = serde_json::from_slice(&dir.read("out/build.json")).unwrap();
    let fab = &m["fabrication"];
    let s = 1.0 / (1.0 - c.shrinkage);
    let (sr, sw) = (s * c.radius, s * c.pitch);
    assert!((f(&fab["profile_tolerance_zone_mm"]) - 2.0 * c.tolerance).abs() < 1e-15);
    let ball = &fab["ball_end_mill"];
    assert!((f(&ball["cavity_radius_mm"]) - sr).abs() < 1e-12);
    // ≤ R and ≤ the pocket's concave corner radius when the spec has one.
    let max_r = sr.min(c.corner_radius);
    assert!((f(&ball["max_radius_mm"]) - max_r).abs() < 1e-12);
    let h = 0.2 * c.tolerance;
    assert!((f(&ball["scallop_target_mm"]) - h).abs() < 1e-15);
    let slope = (sw / 2f64.sqrt() / sr).asin();
    let mut usable = 0;
    for row in ball["table"].as_array().unwrap() {
        let rt = f(&row["radius_mm"]);
        assert_eq!(row["usable"], rt <= max_r, "{row}");
        if rt > max_r {
            continue;
        }
        usable += 1;
        let st = f(&row["stepover_mm"]);
        let expect = (8.0 * h / (1.0 / rt - 1.0 / sr)).sqrt().min(sw);
        assert!((st - expect).abs() < 1e-12 * expect, "stepover {st} vs {expect}");
        // The raster spaces ball centres (on the offset sphere R − r), not contact points: the
        // contact spacing st shrinks by (R − r)/R on the centres, then projects at the steepest slope.
        assert!((f(&row["raster_stepover_mm"]) - st * (sr - rt) / sr * slope.cos()).abs() < 1e-12);
        // The approximation's stepover gives a true scallop close to the target (second-order error).
        let exact = numeric_scallop(st, rt, sr);
        assert!(
            (f(&row["exact_scallop_mm"]) - exact).abs() < 1e-9,
            "exact scallop {} vs numeric {exact}",
            row["exact_scallop_mm"]
        );
        if st < sw {
            assert!((exact - h).abs() < 0.05 * h, "Ø{}: scallop {exact} vs target {h}", row["diameter_mm"]);
        }
        // Wall band: contact points reachable from a + R(r − a)/(R − r) on.
        let a = 0.5 * sw;
        let band = a + sr * (rt - a) / (sr - rt);
        assert!((f(&row["wall_fillet_band_mm"]) - band).abs() < 1e-9);
    }
    assert!(usable > 0);
    // Shrinkage registration: ρ·δ/(1 − shrinkage) at the outermost and corner lenses, δ = 0.5 %.
    let sh = &fab["shrinkage"];
    let edge = 0.5 * (c.rows.max(c.cols) as f64 - 1.0) * c.pitch;
    let corner_r = (0.5 * (c.cols as f64 - 1.0) * c.pitch).hypot(0.5 * (c.rows as f64 - 1.0) * c.pitch);
    assert!((f(&sh["cavity_scale"]) - s).abs() < 1e-15);
    assert!((f(&sh["edge_misregistration_mm"]) - edge * 0.005 / (1.0 - c.shrinkage)).abs() < 1e-12);
    assert!((f(&sh["corner_misregistration_mm"]) - corner_r * 0.005 / (1.0 - c.shrinkage)).abs() < 1e-12);
    // Every warning is on stdout and in fabrication.md.
    let md = String::from_utf8(dir.read("out/fabrication.md")).unwrap();
    for w in fab["warnings"].as_array().unwrap() {
        let code = w["code"].as_str().unwrap();
        assert!(stdout.contains(&format!("DFM warning [{code}]")), "{code} not on stdout:\n{stdout}");
        assert!(md.contains(&format!("**{code}**")), "{code} not in fabrication.md");
    }
    assert!(md.contains("| ball Ø |") && md.contains("h ≈ (s²/8)(1/r_tool − 1/R)"), "{md}");
    assert!(
        md.contains(&format!("±{:.4}", corner_r * 0.005 / (1.0 - c.shrinkage))),
        "corner misregistration in the table"
    );
}

fn codes(m: &Value) -> Vec<String> {
    m["fabrication"]["warnings"].as_array().unwrap().iter().map(|w| w["code"].as_str().unwrap().to_string()).collect()
}

#[test]
fn default_shop_drawing_and_machining_aids() {
    let b = embedded();
    check_drawing_dxf(&b.dir, &DEFAULT);
    check_drawing_svg(&b.dir, &DEFAULT);
    check_machining(&b.dir, &DEFAULT, &b.stdout);
    // The paper's prototype: 16 pitches to the edge lens, 0.5 % of that is 0.56 mm > the 0.25 mm hole radius.
    assert!((f(&b.manifest["fabrication"]["shrinkage"]["edge_misregistration_mm"]) - 0.56).abs() < 1e-12);
    let c = codes(&b.manifest);
    for want in ["shrinkage-misregistration", "hole-aspect"] {
        assert!(c.iter().any(|x| x == want), "{want} missing from {c:?}");
    }
    // The trim ring holds the Ø6 ball's wall band: no rim pass, so neither its fillet on the lenses nor
    // the Ø2 rim ball's 26 mm reach (13 diameters) is a warning any more.
    assert!(b.manifest["fabrication"]["ball_end_mill"]["rim_diameter_mm"].is_null(), "{:#}", b.manifest["fabrication"]);
    assert!(!c.iter().any(|x| x.starts_with("wall-fillet") || x == "tool-reach"), "{c:?}");
    assert!(!c.iter().any(|x| x == "thin-wall" || x == "hole-below-kerf"), "{c:?}");
}

#[test]
fn shrinkage_spec_drawing_is_scaled_as_machined() {
    let b = build(&SHRINK);
    check_drawing_dxf(&b.dir, &SHRINK);
    check_drawing_svg(&b.dir, &SHRINK);
    check_machining(&b.dir, &SHRINK, &b.stdout);
}

#[test]
fn single_row_thin_wall_tiny_holes_warn_but_build() {
    let b = build(&SINGLE_ROW);
    check_drawing_dxf(&b.dir, &SINGLE_ROW);
    check_drawing_svg(&b.dir, &SINGLE_ROW);
    check_machining(&b.dir, &SINGLE_ROW, &b.stdout);
    let c = codes(&b.manifest);
    for want in ["thin-wall", "hole-below-kerf", "no-fiducials"] {
        assert!(c.iter().any(|x| x == want), "{want} missing from {c:?}");
    }
}
