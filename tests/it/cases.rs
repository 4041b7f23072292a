//! The spec numbers the topic modules restate (never read from the library), the spec text written
//! from them, the mold frame the README describes, and builds of them with the real binary.
//!
//! `DEFAULT` restates the embedded spec (`templates/sims2016.toml`); other cases derive from it with
//! `..DEFAULT`. Every build checks that `build.json`'s resolved spec has the case's numbers, so a
//! restated number cannot drift from the spec it claims to restate.

use std::path::PathBuf;
use std::sync::OnceLock;

use serde_json::Value;

use crate::cli_util::Dir;

/// One spec's numbers (lengths in mm).
#[derive(Clone, Copy, Debug)]
pub struct Case {
    pub name: &'static str,
    pub rows: u32,
    pub cols: u32,
    pub pitch: f64,
    pub radius: f64,
    pub thickness: f64,
    pub shrinkage: f64,
    pub hole_diameter: f64,
    pub tolerance: f64,
    pub wall: f64,
    pub floor: f64,
    pub pour: f64,
    pub corner_radius: f64,
    /// Rings of sacrificial dimples around the lenses in the mold (`mold.trim_rings`).
    pub trim_rings: u32,
    pub max_dev: f64,
}

/// The embedded spec: the paper's prototype.
pub const DEFAULT: Case = Case {
    name: "sims2016",
    rows: 33,
    cols: 33,
    pitch: 7.0,
    radius: 7.5,
    thickness: 23.0,
    shrinkage: 0.0,
    hole_diameter: 0.5,
    tolerance: 0.05,
    wall: 15.0,
    floor: 10.0,
    pour: 3.0,
    corner_radius: 3.0,
    trim_rings: 1,
    max_dev: 0.005,
};

impl Case {
    /// The spec text with every number of the case (the rest at their defaults).
    pub fn toml(&self) -> String {
        format!(
            "name = \"{}\"\n[array]\nrows = {}\ncols = {}\npitch = {}\nlens_radius = {}\nthickness = {}\n\
             [material]\nlinear_shrinkage = {}\n[aperture]\nhole_diameter = {}\n\
             [mold]\ntolerance = {}\nwall = {}\nfloor = {}\npour_margin = {}\ncorner_radius = {}\ntrim_rings = {}\n\
             [mesh]\nmax_deviation = {}\n",
            self.name,
            self.rows,
            self.cols,
            self.pitch,
            self.radius,
            self.thickness,
            self.shrinkage,
            self.hole_diameter,
            self.tolerance,
            self.wall,
            self.floor,
            self.pour,
            self.corner_radius,
            self.trim_rings,
            self.max_dev
        )
    }

    pub fn cells(&self) -> usize {
        (self.rows * self.cols) as usize
    }

    /// The cavity scale `s = 1/(1 − shrinkage)`.
    pub fn scale(&self) -> f64 {
        1.0 / (1.0 - self.shrinkage)
    }

    /// The pocket `[s·cols·w, s·rows·w]` (mold frame, corner at the origin).
    /// The mold's dimples per row and column: the lenses' and the trim rings' (README: the mold frame).
    pub fn mold_cols(&self) -> u32 {
        self.cols + 2 * self.trim_rings
    }
    pub fn mold_rows(&self) -> u32 {
        self.rows + 2 * self.trim_rings
    }
    pub fn mold_cells(&self) -> usize {
        (self.mold_rows() * self.mold_cols()) as usize
    }

    pub fn pocket(&self) -> [f64; 2] {
        let s = self.scale();
        [s * self.mold_cols() as f64 * self.pitch, s * self.mold_rows() as f64 * self.pitch]
    }

    /// The rim: `floor + s·T + pour_margin` above the block bottom.
    pub fn top(&self) -> f64 {
        self.floor + self.scale() * self.thickness + self.pour
    }

    /// Height of the cavity field's corner points (the reliefs' flat bottoms): the dimple bottoms are
    /// at `floor`, and a cell corner sits `s·(R − √(R² − w²/2))` above its dimple's bottom.
    pub fn field_corner_z(&self) -> f64 {
        let (r, w) = (self.radius, self.pitch);
        self.floor + self.scale() * (r - (r * r - 0.5 * w * w).sqrt())
    }

    /// Relief centres sit `q` outside each pocket corner on its diagonal, `(−q, −q)` at the origin:
    /// the circle of radius `r` through `(r/4, 0)` and `(0, r/4)`, so `(d + q)² + q² = r²`, `d = r/4`.
    pub fn relief_offset(&self) -> f64 {
        let (r, d) = (self.corner_radius, 0.25 * self.corner_radius);
        0.5 * (-d + (2.0 * r * r - d * d).sqrt())
    }

    /// The four relief axes (x, y), one outside each pocket corner.
    pub fn relief_centres(&self) -> [[f64; 2]; 4] {
        let ([px, py], q) = (self.pocket(), self.relief_offset());
        [[-q, -q], [px + q, -q], [px + q, py + q], [-q, py + q]]
    }
}

/// A finished `lensmold build` in a fresh temp dir, into its folder `out`.
pub struct Built {
    pub dir: Dir,
    pub stdout: String,
    pub manifest: Value,
}

impl Built {
    /// A file of the build.
    pub fn out(&self, name: &str) -> PathBuf {
        self.dir.path().join("out").join(name)
    }
}

/// Builds `case` from the spec text `Case::toml` writes.
pub fn build(case: &Case) -> Built {
    let dir = Dir::new();
    dir.create("spec.toml", case.toml());
    let out = dir.command().args(["build", "spec.toml", "-o", "out", "-q"]).run();
    finish(dir, out, case)
}

/// Builds the spec text `toml`, whose numbers `case` restates (the keys it leaves out at their defaults).
pub fn build_text(case: &Case, toml: &str) -> Built {
    let dir = Dir::new();
    dir.create("spec.toml", toml);
    let out = dir.command().args(["build", "spec.toml", "-o", "out", "-q"]).run();
    finish(dir, out, case)
}

/// The spec embedded in the binary (no spec file), whose numbers `DEFAULT` restates, built once per test
/// process and shared by the tests that only read its files (none may
/// write into its folder): the 33x33 build is ~130 MB and ~16 CPU-seconds, and those tests check the
/// same command's outputs. The first test that asks builds it (the others wait), into a kept folder of
/// `target/tmp` that each process empties first.
pub fn embedded() -> &'static Built {
    static BUILT: OnceLock<Built> = OnceLock::new();
    BUILT.get_or_init(|| {
        let dir = Dir::kept("embedded-build");
        let out = dir.command().args(["build", "-o", "out", "-q"]).run();
        finish(dir, out, &DEFAULT)
    })
}

fn finish(dir: Dir, out: crate::cli_util::Outcome, case: &Case) -> Built {
    // Warnings are not errors: the build succeeds and lists them on stdout.
    let stdout = out.assert_success().stdout;
    let manifest: Value = serde_json::from_slice(&dir.read("out/build.json")).expect("build.json is JSON");
    let spec = &manifest["spec"];
    let got = |section: &str, key: &str| {
        spec[section][key].as_f64().unwrap_or_else(|| panic!("build.json spec.{section}.{key}: {}", spec[section]))
    };
    assert_eq!(spec["name"], case.name);
    for (section, key, want) in [
        ("array", "rows", case.rows as f64),
        ("array", "cols", case.cols as f64),
        ("array", "pitch", case.pitch),
        ("array", "lens_radius", case.radius),
        ("array", "thickness", case.thickness),
        ("material", "linear_shrinkage", case.shrinkage),
        ("aperture", "hole_diameter", case.hole_diameter),
        ("mold", "tolerance", case.tolerance),
        ("mold", "wall", case.wall),
        ("mold", "floor", case.floor),
        ("mold", "pour_margin", case.pour),
        ("mold", "corner_radius", case.corner_radius),
        ("mold", "trim_rings", case.trim_rings as f64),
        ("mesh", "max_deviation", case.max_dev),
    ] {
        assert_eq!(got(section, key), want, "{}: spec.{section}.{key} is not the case's", case.name);
    }
    Built { dir, stdout, manifest }
}
