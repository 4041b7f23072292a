//! The build's files judged by the clients a user would open them with: OpenCASCADE for STEP,
//! trimesh for STL, the Khronos validator for glB. Expected volumes and boxes come from closed forms
//! and an in-test quadrature, not from lensmold.

use crate::cli_util::Dir;
use crate::interop::{assert_step_clean, num, run_check_glb, run_check_step, run_check_stl};

struct Case {
    name: &'static str,
    rows: u32,
    cols: u32,
    pitch: f64,
    radius: f64,
    thickness: f64,
    shrinkage: f64,
    max_dev: f64,
    corner_r: f64,
}

/// Volume of one cell, `∬ (T − R + √(R² − x² − y²))`, by composite Simpson on a 512² grid
/// (error ~1e-12 relative for these cells), independent of lensmold's quadrature.
fn cell_volume(c: &Case) -> f64 {
    let m = 512usize;
    let a = c.pitch / 2.0;
    let h = 2.0 * a / m as f64;
    let wt = |i: usize| {
        if i == 0 || i == m {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        }
    };
    let mut s = 0.0;
    for i in 0..=m {
        let x = -a + i as f64 * h;
        for j in 0..=m {
            let y = -a + j as f64 * h;
            s += wt(i) * wt(j) * (c.thickness - c.radius + (c.radius * c.radius - x * x - y * y).sqrt());
        }
    }
    s * h * h / 9.0
}

/// Cavity volume of the four dog-bone reliefs (radius r, cutting each wall r/4 from the corner, from
/// the field corner height to the rim), with the part of each disc inside the pocket found by Simpson
/// on the circle's upper boundary over the pocket quadrant: an independent route to the closed form.
fn reliefs_volume(r: f64, depth: f64) -> f64 {
    let d = 0.25 * r;
    // Centre (−q, −q) such that the circle passes through (0, d) and (d, 0).
    let q = 0.5 * (-d + (2.0 * r * r - d * d).sqrt());
    assert!((q * q + (d + q).powi(2) - r * r).abs() < 1e-12);
    let m = 20_000usize;
    let h = d / m as f64;
    let inside: f64 = (0..=m)
        .map(|i| {
            let x = i as f64 * h;
            let y = (-q + (r * r - (x + q).powi(2)).max(0.0).sqrt()).max(0.0);
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * y
        })
        .sum::<f64>()
        * h
        / 3.0;
    4.0 * (std::f64::consts::PI * r * r - inside) * depth
}

/// The default `mold.corner_radius`.
const CORNER_R: f64 = 3.0;
const WALL: f64 = 15.0;
const FLOOR: f64 = 10.0;
const POUR: f64 = 3.0;

fn build(c: &Case) -> (Dir, serde_json::Value) {
    let dir = Dir::new();
    let spec = format!(
        "name = \"{}\"\n[array]\nrows = {}\ncols = {}\npitch = {}\nlens_radius = {}\nthickness = {}\n[material]\nlinear_shrinkage = {}\n[mold]\nwall = {WALL}\nfloor = {FLOOR}\npour_margin = {POUR}\ncorner_radius = {}\n[mesh]\nmax_deviation = {}\n",
        c.name, c.rows, c.cols, c.pitch, c.radius, c.thickness, c.shrinkage, c.corner_r, c.max_dev
    );
    dir.create("spec.toml", spec);
    dir.command().args(["build", "spec.toml", "-o", "out", "-q"]).run().assert_success();
    let manifest = serde_json::from_slice(&dir.read("out/build.json")).unwrap();
    (dir, manifest)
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
    let (dir, manifest) = build(c);
    let out = dir.path().join("out");
    let cells = (c.rows * c.cols) as usize;
    let s = 1.0 / (1.0 - c.shrinkage);
    let lens_v = cells as f64 * cell_volume(c);
    let (lx, ly) = (c.cols as f64 * c.pitch, c.rows as f64 * c.pitch);
    let top = FLOOR + s * c.thickness + POUR;
    let (px, py) = (s * lx, s * ly);
    // Field corners of the cavity sit s·(corner sag) above the floor: the reliefs' flat bottoms.
    let half_diag2 = c.pitch * c.pitch / 2.0;
    let corner_z = FLOOR + s * (c.radius - (c.radius * c.radius - half_diag2).sqrt());
    let mold_v = (px + 2.0 * WALL) * (py + 2.0 * WALL) * top
        - px * py * POUR
        - s * s * s * lens_v
        - reliefs_volume(c.corner_r, top - corner_z);

    // STEP: one clean, valid solid; one sphere per lens at the (scaled) radius; exact volume and box.
    let lens = run_check_step(&out.join("lens-array.step"));
    assert_step_clean(&lens);
    assert_eq!(lens["face_types"]["sphere"], cells, "{}", c.name);
    assert!(
        close(num(&lens, "volume"), lens_v, 1e-6),
        "{}: OCC lens volume {} vs {lens_v}",
        c.name,
        num(&lens, "volume")
    );
    assert!(close(manifest["lens_array"]["volume_mm3"].as_f64().unwrap(), lens_v, 1e-9));
    assert_box(&lens, [0.0, 0.0, 0.0], [lx, ly, c.thickness], 1e-6);
    let mold = run_check_step(&out.join("mold.step"));
    assert_step_clean(&mold);
    assert_eq!(mold["face_types"]["sphere"], cells);
    assert_eq!(mold["face_types"]["cylinder"], 4, "one relief per pocket corner");
    assert!(
        close(num(&mold, "volume"), mold_v, 1e-6),
        "{}: OCC mold volume {} vs {mold_v}",
        c.name,
        num(&mold, "volume")
    );
    assert!(close(manifest["mold"]["volume_mm3"].as_f64().unwrap(), mold_v, 1e-9));
    assert_box(&mold, [-WALL, -WALL, 0.0], [px + WALL, py + WALL, top], 1e-6);

    // STL: watertight, consistent outward winding; the volume misses the exact one by at most the
    // deviation times the cap area (bounded by the projected area times the steepest secant).
    let caps = cells as f64 * c.pitch * c.pitch * c.radius / (c.radius.powi(2) - c.pitch.powi(2) / 2.0).sqrt();
    let relief_walls = 4.0 * std::f64::consts::TAU * c.corner_r * (top - corner_z);
    for (file, exact, area, key) in
        [("lens-array.stl", lens_v, caps, "lens_array"), ("mold.stl", mold_v, caps * s * s + relief_walls, "mold")]
    {
        let r = run_check_stl(&out.join(file));
        assert_eq!(r["is_watertight"], true, "{file}: {r:#}");
        assert_eq!(r["is_winding_consistent"], true, "{file}: {r:#}");
        assert!(num(&r, "signed_volume") > 0.0, "{file} winds inward");
        let dev = manifest[key]["measured_max_deviation_mm"].as_f64().unwrap();
        assert!(dev <= c.max_dev, "{file}: measured deviation {dev} over the bound {}", c.max_dev);
        let bound = c.max_dev * area + 1e-6 * exact;
        assert!(
            (num(&r, "volume") - exact).abs() <= bound,
            "{file}: STL volume {} vs exact {exact} (bound {bound})",
            num(&r, "volume")
        );
        assert_eq!(r["n_triangles"], manifest[key]["triangles"]);
    }

    // glB: zero errors and warnings from the Khronos validator.
    let g = run_check_glb(&out.join("mold.glb"));
    assert_eq!(g["numErrors"], 0, "{g:#}");
    assert_eq!(g["numWarnings"], 0, "{g:#}");
}

#[test]
fn default_spec_outputs_open_cleanly() {
    let dir = Dir::new();
    dir.command().args(["build", "-o", "out", "-q"]).run().assert_success();
    // Same numbers as the embedded spec (the paper's prototype).
    let c = Case {
        name: "sims2016",
        rows: 33,
        cols: 33,
        pitch: 7.0,
        radius: 7.5,
        thickness: 23.0,
        shrinkage: 0.0,
        max_dev: 0.005,
        corner_r: CORNER_R,
    };
    let lens = run_check_step(&dir.path().join("out/lens-array.step"));
    assert_step_clean(&lens);
    assert_eq!(lens["face_types"]["sphere"], 1089);
    let v = 1089.0 * cell_volume(&c);
    assert!(close(num(&lens, "volume"), v, 1e-6), "{} vs {v}", num(&lens, "volume"));
    assert_box(&lens, [0.0; 3], [231.0, 231.0, 23.0], 1e-6);
    let mold = run_check_step(&dir.path().join("out/mold.step"));
    assert_step_clean(&mold);
    assert_eq!(mold["face_types"]["sphere"], 1089);
    let corner_z = 10.0 + 7.5 - (7.5f64 * 7.5 - 24.5).sqrt();
    let mold_v = 261.0 * 261.0 * 36.0 - 231.0 * 231.0 * 3.0 - v - reliefs_volume(CORNER_R, 36.0 - corner_z);
    assert!(close(num(&mold, "volume"), mold_v, 1e-6), "{} vs {mold_v}", num(&mold, "volume"));
    for f in ["lens-array.stl", "mold.stl"] {
        let r = run_check_stl(&dir.path().join("out").join(f));
        assert_eq!((r["is_watertight"].clone(), r["is_winding_consistent"].clone()), (true.into(), true.into()), "{f}");
    }
    let g = run_check_glb(&dir.path().join("out/mold.glb"));
    assert_eq!((g["numErrors"].clone(), g["numWarnings"].clone()), (0.into(), 0.into()), "{g:#}");
}

#[test]
fn non_square_small_pitch_with_shrinkage() {
    check_case(&Case {
        name: "strip",
        rows: 3,
        cols: 17,
        pitch: 1.5,
        radius: 1.2,
        thickness: 4.0,
        shrinkage: 0.025,
        max_dev: 0.002,
        corner_r: 0.5,
    });
}

#[test]
fn another_radius_and_thickness() {
    check_case(&Case {
        name: "flat",
        rows: 5,
        cols: 4,
        pitch: 7.0,
        radius: 20.0,
        thickness: 10.0,
        shrinkage: 0.0,
        max_dev: 0.01,
        corner_r: 4.0,
    });
}

#[test]
fn single_steep_lens() {
    // One lens whose sphere barely covers its cell (R just above the half-diagonal 3.5355).
    check_case(&Case {
        name: "one",
        rows: 1,
        cols: 1,
        pitch: 5.0,
        radius: 3.6,
        thickness: 6.0,
        shrinkage: 0.01,
        max_dev: 0.001,
        corner_r: CORNER_R,
    });
}
