//! The build's files judged by the clients a user would open them with: OpenCASCADE for STEP,
//! trimesh for STL, the Khronos validator for glB. Expected volumes and boxes come from closed forms
//! and an in-test quadrature, not from lensmold.

use crate::cases::{build, embedded, Case, DEFAULT};
use crate::interop::{assert_step_clean, num, run_check_glb, run_check_step, run_check_stl};

const STRIP: Case = Case {
    name: "strip",
    rows: 3,
    cols: 17,
    pitch: 1.5,
    radius: 1.2,
    thickness: 4.0,
    shrinkage: 0.025,
    max_dev: 0.002,
    corner_radius: 0.5,
    ..DEFAULT
};

const FLAT: Case = Case {
    name: "flat",
    rows: 5,
    cols: 4,
    pitch: 7.0,
    radius: 20.0,
    thickness: 10.0,
    max_dev: 0.01,
    corner_radius: 4.0,
    ..DEFAULT
};

/// One lens whose sphere barely covers its cell (R just above the half-diagonal 3.5355).
const ONE: Case = Case {
    name: "one",
    rows: 1,
    cols: 1,
    pitch: 5.0,
    radius: 3.6,
    thickness: 6.0,
    shrinkage: 0.01,
    max_dev: 0.001,
    // Ø4 reliefs: the wall end mill (2 x corner_radius) must fit the 5.05 mm pocket.
    corner_radius: 2.0,
    ..DEFAULT
};

/// Composite Simpson weight of node `i` of `0..=m` (`m` even).
fn simpson_weight(i: usize, m: usize) -> f64 {
    if i == 0 || i == m {
        1.0
    } else if i % 2 == 1 {
        4.0
    } else {
        2.0
    }
}

/// Volume of one cell, `∬ (T − R + √(R² − x² − y²))`, by composite Simpson on a 512² grid
/// (error ~1e-12 relative for these cells), independent of lensmold's quadrature.
fn cell_volume(c: &Case) -> f64 {
    let m = 512usize;
    let a = c.pitch / 2.0;
    let h = 2.0 * a / m as f64;
    let mut s = 0.0;
    for i in 0..=m {
        let x = -a + i as f64 * h;
        for j in 0..=m {
            let y = -a + j as f64 * h;
            s += simpson_weight(i, m)
                * simpson_weight(j, m)
                * (c.thickness - c.radius + (c.radius * c.radius - x * x - y * y).sqrt());
        }
    }
    s * h * h / 9.0
}

/// The cast lens array: every cell the same.
fn lens_volume(c: &Case) -> f64 {
    c.cells() as f64 * cell_volume(c)
}

/// Cavity volume of the four dog-bone reliefs (radius r, cutting each wall r/4 from the corner, from
/// the field corner height to the rim): each disc less its part inside the pocket, which is found by
/// Simpson on the circle's upper boundary over the pocket quadrant, not by a closed form.
fn reliefs_volume(c: &Case) -> f64 {
    let (r, d, q) = (c.corner_radius, 0.25 * c.corner_radius, c.relief_offset());
    // The centre (−q, −q) puts the circle through (d, 0) and (0, d).
    assert!((q * q + (d + q).powi(2) - r * r).abs() < 1e-12);
    let m = 20_000usize;
    let h = d / m as f64;
    let inside: f64 = (0..=m)
        .map(|i| {
            let x = i as f64 * h;
            simpson_weight(i, m) * (-q + (r * r - (x + q).powi(2)).max(0.0).sqrt()).max(0.0)
        })
        .sum::<f64>()
        * h
        / 3.0;
    4.0 * (std::f64::consts::PI * r * r - inside) * (c.top() - c.field_corner_z())
}

/// The mold as the README describes it: the block `(s·(cols + 2n)·w + 2·wall) × (s·(rows + 2n)·w +
/// 2·wall) × top` (n trim rings), less the pocket's headroom above the fill line, less the cavity (a
/// lens array of the mold's cells reflected and scaled by s, so s³ times its volume), less the four
/// reliefs.
fn mold_volume(c: &Case) -> f64 {
    let ([px, py], s) = (c.pocket(), c.scale());
    (px + 2.0 * c.wall) * (py + 2.0 * c.wall) * c.top()
        - px * py * c.pour
        - s.powi(3) * c.mold_cells() as f64 * cell_volume(c)
        - reliefs_volume(c)
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1.0)
}

fn assert_box(report: &serde_json::Value, lo: [f64; 3], hi: [f64; 3], tol: f64) {
    for k in 0..3 {
        let (l, h) = (report["bbox"]["min"][k].as_f64().unwrap(), report["bbox"]["max"][k].as_f64().unwrap());
        assert!(
            (l - lo[k]).abs() < tol && (h - hi[k]).abs() < tol,
            "bbox axis {k}: [{l}, {h}] vs [{}, {}]",
            lo[k],
            hi[k]
        );
    }
}

fn check_case(c: &Case) {
    let b = build(c);
    let cells = c.cells();
    let s = c.scale();
    let lens_v = lens_volume(c);
    let mold_v = mold_volume(c);
    let (lx, ly) = (c.cols as f64 * c.pitch, c.rows as f64 * c.pitch);
    let ([px, py], top) = (c.pocket(), c.top());

    // STEP: one clean, valid solid; one sphere per lens at the (scaled) radius; exact volume and box.
    let lens = run_check_step(&b.out("lens-array.step"));
    assert_step_clean(&lens);
    assert_eq!(lens["face_types"]["sphere"], cells, "{}", c.name);
    assert!(
        close(num(&lens, "volume"), lens_v, 1e-6),
        "{}: OCC lens volume {} vs {lens_v}",
        c.name,
        num(&lens, "volume")
    );
    assert_box(&lens, [0.0, 0.0, 0.0], [lx, ly, c.thickness], 1e-6);
    let mold = run_check_step(&b.out("mold.step"));
    assert_step_clean(&mold);
    assert_eq!(mold["face_types"]["sphere"], c.mold_cells());
    assert_eq!(mold["face_types"]["cylinder"], 4, "one relief per pocket corner");
    assert!(
        close(num(&mold, "volume"), mold_v, 1e-6),
        "{}: OCC mold volume {} vs {mold_v}",
        c.name,
        num(&mold, "volume")
    );
    assert_box(&mold, [-c.wall, -c.wall, 0.0], [px + c.wall, py + c.wall, top], 1e-6);

    // STL: watertight, consistent outward winding; the volume misses the exact one by at most the
    // deviation times the cap area (bounded by the projected area times the steepest secant).
    let caps = |n: usize| n as f64 * c.pitch * c.pitch * c.radius / (c.radius.powi(2) - c.pitch.powi(2) / 2.0).sqrt();
    let relief_walls = 4.0 * std::f64::consts::TAU * c.corner_radius * (top - c.field_corner_z());
    for (file, exact, area, key) in [
        ("lens-array.stl", lens_v, caps(cells), "lens_array"),
        ("mold.stl", mold_v, caps(c.mold_cells()) * s * s + relief_walls, "mold"),
    ] {
        let r = run_check_stl(&b.out(file));
        assert_eq!(r["is_watertight"], true, "{file}: {r:#}");
        assert_eq!(r["is_winding_consistent"], true, "{file}: {r:#}");
        assert!(num(&r, "signed_volume") > 0.0, "{file} winds inward");
        let bound = c.max_dev * area + 1e-6 * exact;
        assert!(
            (num(&r, "volume") - exact).abs() <= bound,
            "{file}: STL volume {} vs exact {exact} (bound {bound})",
            num(&r, "volume")
        );
        assert_eq!(r["n_triangles"], b.manifest[key]["triangles"]);
    }

    // glB: zero errors and warnings from the Khronos validator.
    let g = run_check_glb(&b.out("mold.glb"));
    assert_eq!(g["numErrors"], 0, "{g:#}");
    assert_eq!(g["numWarnings"], 0, "{g:#}");
}

#[test]
fn default_spec_outputs_open_cleanly() {
    let b = embedded();
    let lens = run_check_step(&b.out("lens-array.step"));
    assert_step_clean(&lens);
    assert_eq!(lens["face_types"]["sphere"], 1089);
    let v = lens_volume(&DEFAULT);
    assert!(close(num(&lens, "volume"), v, 1e-6), "{} vs {v}", num(&lens, "volume"));
    assert_box(&lens, [0.0; 3], [231.0, 231.0, 23.0], 1e-6);
    let mold = run_check_step(&b.out("mold.step"));
    assert_step_clean(&mold);
    // The default mold: 33 x 33 lenses inside one trim ring.
    assert_eq!(mold["face_types"]["sphere"], 35 * 35);
    let mold_v = mold_volume(&DEFAULT);
    assert!(close(num(&mold, "volume"), mold_v, 1e-6), "{} vs {mold_v}", num(&mold, "volume"));
    for f in ["lens-array.stl", "mold.stl"] {
        let r = run_check_stl(&b.out(f));
        assert_eq!((r["is_watertight"].clone(), r["is_winding_consistent"].clone()), (true.into(), true.into()), "{f}");
    }
    let g = run_check_glb(&b.out("mold.glb"));
    assert_eq!((g["numErrors"].clone(), g["numWarnings"].clone()), (0.into(), 0.into()), "{g:#}");
}

/// The volumes `build.json` reports (lensmold's closed forms and Gauss–Legendre) against the ones
/// computed here from the README's description of the parts, with and without shrinkage. Needs no
/// interop validator; the Simpson and relief quadratures are good to ~1e-12, far inside the bound.
#[test]
fn build_json_volumes_match_the_readme_description() {
    let (strip, flat, one) = (build(&STRIP), build(&FLAT), build(&ONE));
    for (c, b) in [(&DEFAULT, embedded()), (&STRIP, &strip), (&FLAT, &flat), (&ONE, &one)] {
        for (key, oracle) in [("lens_array", lens_volume(c)), ("mold", mold_volume(c))] {
            let reported = num(&b.manifest[key], "volume_mm3");
            let rel = (reported - oracle).abs() / oracle;
            eprintln!(
                "{} (shrinkage {}): {key} volume {reported} in build.json, {oracle} here: {rel:.1e} relative",
                c.name, c.shrinkage
            );
            assert!(rel <= 1e-9, "{}: {key} volume {reported} in build.json vs {oracle} from the README", c.name);
        }
    }
}

#[test]
fn non_square_small_pitch_with_shrinkage() {
    check_case(&STRIP);
}

#[test]
fn another_radius_and_thickness() {
    check_case(&FLAT);
}

#[test]
fn single_steep_lens() {
    check_case(&ONE);
}
