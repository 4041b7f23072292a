//! The lens-array spec: TOML in, a validated [`Spec`] out.
//!
//! Parsing never stops at the first mistake: every problem is collected with its dotted key, the
//! value, the constraint and the fix ([`SpecError::Invalid`]). A `Spec` that exists is buildable:
//! downstream code never re-checks these invariants.

pub mod check;
mod design;
pub mod optics;
mod read;

use crate::num::shortest;
pub use check::{CheckSpec, LensSite, ToleranceSpec};
pub use optics::OpticsSpec;
pub use read::Problem;
use read::{quoted_names, Reader, SectionKeys};
use serde::Serialize;

use crate::fabrication::rules::STANDARD_END_MILLS_MM;
use crate::geometry::cell::LensCell;
use crate::mechanics::ModelKind;

/// The paper's prototype, embedded so `lensmold build` works with no arguments.
pub const DEFAULT_SPEC_TOML: &str = include_str!("../../templates/sims2016.toml");

/// Largest number of lenses one build accepts (the B-rep, STEP and meshes grow linearly with it).
pub const MAX_CELLS: u64 = 100_000;
/// Largest number of triangles (lens array + mold) one build accepts: ~2.4 GB of mesh in memory.
pub const MAX_TRIANGLES: u64 = 40_000_000;

/// Why a spec was rejected.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    #[error("spec is not valid TOML")]
    Toml(#[from] toml::de::Error),
    #[error("{}", list(.0))]
    Invalid(Vec<Problem>),
}

fn list(problems: &[Problem]) -> String {
    let mut s = format!("spec has {} problem{}:", problems.len(), if problems.len() == 1 { "" } else { "s" });
    for p in problems {
        s.push_str("\n  ");
        s.push_str(&p.to_string());
    }
    s
}

/// `[array]`: the lens grid. Rows run along y, columns along x.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArraySpec {
    pub rows: u32,
    pub cols: u32,
    pub pitch: f64,
    pub lens_radius: f64,
    pub thickness: f64,
}

/// `[material]`: the cast silicone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialSpec {
    pub name: String,
    pub refractive_index: f64,
    pub poisson_ratio: f64,
    pub shore_a: f64,
    /// Linear cure shrinkage as a fraction (0.02 = 2 %).
    pub linear_shrinkage: f64,
}

/// `[aperture]`: the sheet with one hole under each lens.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApertureSpec {
    pub sheet_thickness: f64,
    pub hole_diameter: f64,
    /// Refractive index of the hole's medium (1 = air).
    pub fill_index: f64,
    /// Laser kerf: cut paths are drawn at `hole_diameter - kerf`.
    pub kerf: f64,
}

/// `[mold]`: the machined aluminium negative.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MoldSpec {
    /// ± form deviation of the cavity (mm).
    pub tolerance: f64,
    pub wall: f64,
    pub floor: f64,
    pub pour_margin: f64,
    /// Radius of the end mill that cuts the pocket's corner reliefs (dog-bones).
    pub corner_radius: f64,
    /// Rings of sacrificial dimples around the array in the mold, trimmed off the casting: the fillet a
    /// ball leaves where the pocket walls meet the outermost dimples then lies outside the optics.
    pub trim_rings: u32,
}

/// `[mesh]`: tessellation accuracy of the STL/glB outputs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshSpec {
    /// Largest distance of any point of any triangle from the exact surface (mm).
    pub max_deviation: f64,
}

/// `[mechanics]`: how `lensmold trace` predicts the bent lens (see `lensmold::mechanics`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MechanicsSpec {
    /// Deformation model: `analytic`, `fem-cell` or `fem-strip`.
    #[serde(serialize_with = "model_name")]
    pub model: ModelKind,
    /// Relative error target on R' for the FEM models; picks the mesh.
    pub accuracy: f64,
    /// Lenses across the `fem-strip` cross-section (along x, the bending direction).
    pub strip_lenses: u32,
}

/// `build.json` names the model as the CLI and reports do (the mechanics enum derives no serde).
fn model_name<S: serde::Serializer>(kind: &ModelKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(kind.name())
}

/// `[machining]`: the toolpaths' tools and cutting data (defaults for 6061-T6 with carbide tools on a
/// 12 000 rpm spindle). The ball mills and the relief end mill are the ones `fabrication.md` picks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MachiningSpec {
    /// Spindle speed of every tool (rpm).
    pub spindle_speed: f64,
    /// Flat end mill that roughs the pocket (mm).
    pub rough_diameter: f64,
    /// Flutes of the flat end mills (rough, walls and reliefs).
    pub rough_flutes: u32,
    /// Flutes of the ball-end mills.
    pub ball_flutes: u32,
    /// Chip load of the rough end mill (mm per tooth); feed = rpm × flutes × chip load.
    pub rough_chip_load: f64,
    /// Chip load of the finishing tools: balls and the wall/relief end mill (mm per tooth).
    pub finish_chip_load: f64,
    /// Depth of each roughing and wall level (mm).
    pub rough_stepdown: f64,
    /// Roughing stepover as a fraction of the rough diameter.
    pub rough_stepover: f64,
    /// Flat end mill that roughs each dimple below the pocket level (mm).
    pub dimple_diameter: f64,
    /// Depth of each dimple-roughing level (mm).
    pub dimple_stepdown: f64,
    /// Material the roughing leaves above the finished surface and on the walls (mm).
    pub stock_allowance: f64,
    /// Helix and ramp angle of the entries (degrees).
    pub ramp_angle: f64,
    /// Rapid plane above the block top (mm).
    pub safe_clearance: f64,
    /// Largest distance of a programmed polyline from the exact ball-centre path (mm).
    pub chord_tolerance: f64,
    /// Path acceleration of the cycle-time model (mm/s²).
    pub acceleration: f64,
    /// G0 speed of the cycle-time model (mm/min).
    pub rapid_feed: f64,
}

/// Largest `mechanics.strip_lenses` (a 1000-lens strip is ~1.2 M unknowns at the default accuracy).
pub const MAX_STRIP_LENSES: u32 = 1000;

/// A validated lens-array spec. Fields are private: a `Spec` can only come from [`Spec::from_toml`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spec {
    name: String,
    array: ArraySpec,
    material: MaterialSpec,
    aperture: ApertureSpec,
    mold: MoldSpec,
    mesh: MeshSpec,
    mechanics: MechanicsSpec,
    optics: OpticsSpec,
    tolerance: ToleranceSpec,
    check: CheckSpec,
    machining: MachiningSpec,
}

const SECTIONS: &[SectionKeys] = &[
    SectionKeys { name: "", keys: &["name"] },
    SectionKeys { name: "array", keys: &["rows", "cols", "pitch", "lens_radius", "thickness"] },
    SectionKeys {
        name: "material",
        keys: &["name", "refractive_index", "poisson_ratio", "shore_a", "linear_shrinkage"],
    },
    SectionKeys { name: "aperture", keys: &["sheet_thickness", "hole_diameter", "fill_index", "kerf"] },
    SectionKeys { name: "mold", keys: &["tolerance", "wall", "floor", "pour_margin", "corner_radius", "trim_rings"] },
    SectionKeys { name: "mesh", keys: &["max_deviation"] },
    SectionKeys { name: "mechanics", keys: &["model", "accuracy", "strip_lenses"] },
    SectionKeys {
        name: "optics",
        keys: &[
            "kappa_t",
            "scene_distance",
            "fov_energy",
            "rel_tol",
            "front",
            "seed",
            "max_rays",
            "fresnel",
            "fov_budget",
        ],
    },
    SectionKeys {
        name: "tolerance",
        keys: &[
            "form_correlation",
            "scallop",
            "position",
            "shrinkage",
            "refractive_index",
            "poisson_ratio",
            "hole_diameter",
            "sheet_thickness",
            "registration",
            "registration_rotation",
            "measured_shrinkage",
            "fiducial_registration",
        ],
    },
    SectionKeys {
        name: "check",
        keys: &[
            "kappa_t",
            "scene_distance",
            "gap",
            "overlap",
            "accuracy",
            "min_yield",
            "lenses",
            "seed",
            "samples",
            "max_samples",
        ],
    },
    SectionKeys {
        name: "machining",
        keys: &[
            "spindle_speed",
            "rough_diameter",
            "rough_flutes",
            "ball_flutes",
            "rough_chip_load",
            "finish_chip_load",
            "rough_stepdown",
            "rough_stepover",
            "dimple_diameter",
            "dimple_stepdown",
            "stock_allowance",
            "ramp_angle",
            "safe_clearance",
            "chord_tolerance",
            "acceleration",
            "rapid_feed",
        ],
    },
];

fn positive(r: &mut Reader, section: &str, key: &str, v: f64, what: &str) {
    r.check(section, key, v, v.is_finite() && v > 0.0, format!("must be a finite length > 0 mm ({what})"));
}

impl Spec {
    /// The embedded default spec (the paper's prototype).
    pub fn default_spec() -> Self {
        Self::from_toml(DEFAULT_SPEC_TOML).expect("the embedded default spec is valid (tested)")
    }

    /// Parse and validate; every problem is reported at once. Each section is read by its own function,
    /// in document order; a rule that relates two sections is checked where the later one is read.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        let root: toml::Table = toml::from_str(text)?;
        let mut r = Reader::new(&root, SECTIONS);
        let name = read_name(&mut r);
        let array = read_array(&mut r);
        let material = read_material(&mut r);
        let aperture = read_aperture(&mut r, &array);
        let (mold, pocket_min) = read_mold(&mut r, &array, material.linear_shrinkage);
        let mesh = read_mesh(&mut r, &mold);
        let mechanics = read_mechanics(&mut r, &array);
        let optics = optics::read(&mut r, array.thickness);
        // The cell's pitch in the mold (not finite when [array] was invalid).
        let mold_pitch = array.pitch / (1.0 - material.linear_shrinkage);
        let machining = read_machining(&mut r, &mold, pocket_min, mold_pitch);
        let tolerance = check::read_tolerance(&mut r, material.poisson_ratio, array.pitch);
        let check =
            check::read_check(&mut r, array.thickness, optics.scene_distance, array.cols, mechanics.strip_lenses);
        check_size(&mut r, &array, mesh.max_deviation);
        if !r.problems.is_empty() {
            return Err(SpecError::Invalid(r.problems));
        }
        let spec = Self { name, array, material, aperture, mold, mesh, mechanics, optics, machining, tolerance, check };
        // STL and glB store f32: the tessellator keeps the stored mesh within the bound (rebuilding at the
        // bound less the rounding when rounding pushed a corner out), which needs the bound to be at
        // least twice the rounding of this part's largest coordinates.
        let floor = 2.0 * crate::geometry::tessellate::design_f32_rounding(&spec.design());
        if spec.mesh.max_deviation < floor {
            r.problem(
                "mesh.max_deviation",
                Some(shortest(spec.mesh.max_deviation)),
                format!(
                    "is below what the STL/glB's f32 coordinates hold at this part's size (a vertex moves by up to {:.2e} mm when stored); use at least {floor:.2e} mm",
                    0.5 * floor
                ),
            );
            return Err(SpecError::Invalid(r.problems));
        }
        Ok(spec)
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn array(&self) -> &ArraySpec {
        &self.array
    }
    pub fn material(&self) -> &MaterialSpec {
        &self.material
    }
    pub fn aperture(&self) -> &ApertureSpec {
        &self.aperture
    }
    pub fn mold(&self) -> &MoldSpec {
        &self.mold
    }
    pub fn mesh(&self) -> &MeshSpec {
        &self.mesh
    }
    pub fn mechanics(&self) -> &MechanicsSpec {
        &self.mechanics
    }
    pub fn optics(&self) -> &OpticsSpec {
        &self.optics
    }
    pub fn tolerance(&self) -> &ToleranceSpec {
        &self.tolerance
    }
    pub fn check(&self) -> &CheckSpec {
        &self.check
    }
    pub fn machining(&self) -> &MachiningSpec {
        &self.machining
    }
    /// The cured lens cell (the part's dimensions, after shrinkage).
    pub fn cell(&self) -> LensCell {
        LensCell::new(self.array.pitch, self.array.lens_radius, self.array.thickness).expect("validated in from_toml")
    }
    /// Linear factor applied to the cavity so the part shrinks to the spec's size: `1/(1 − s)`.
    pub fn cavity_scale(&self) -> f64 {
        1.0 / (1.0 - self.material.linear_shrinkage)
    }
}

/// The top-level `name`: it names the output folder.
fn read_name(r: &mut Reader) -> String {
    let name = r.string_or("", "name", "lens-array");
    if name.is_empty()
        || name.len() > 64
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        || name.starts_with('.')
    {
        r.problem(
            "name",
            Some(format!("{name:?}")),
            "must be 1-64 characters of A-Z a-z 0-9 - _ . (it names the output folder), not starting with a dot",
        );
    }
    name
}

/// `[array]` (required), with the rules that make the cell buildable.
fn read_array(r: &mut Reader) -> ArraySpec {
    if !r.has_section("array") {
        r.problem(
            "array",
            None,
            "the [array] section is required: add rows, cols, pitch, lens_radius and thickness (see `lensmold spec`)",
        );
    }
    let a = "array";
    let array = ArraySpec {
        rows: r.req_count(a, "rows", "lenses along y"),
        cols: r.req_count(a, "cols", "lenses along x"),
        pitch: r.req_f64(a, "pitch", "lens spacing w in mm"),
        lens_radius: r.req_f64(a, "lens_radius", "front sphere radius R in mm"),
        thickness: r.req_f64(a, "thickness", "apex-to-base thickness T in mm"),
    };
    positive(r, a, "pitch", array.pitch, "the lens spacing");
    positive(r, a, "lens_radius", array.lens_radius, "the front sphere radius");
    positive(r, a, "thickness", array.thickness, "apex to base");
    let cells = array.rows as u64 * array.cols as u64;
    if cells > MAX_CELLS {
        r.problem(
            "array.rows",
            Some(format!("{} (x cols {} = {cells} lenses)", array.rows, array.cols)),
            format!("the array is too large to build in memory: at most {MAX_CELLS} lenses; reduce array.rows or array.cols"),
        );
    }
    let geometric = [array.pitch, array.lens_radius, array.thickness].iter().all(|v| v.is_finite() && *v > 0.0);
    if geometric {
        let half_diag = array.pitch * std::f64::consts::FRAC_1_SQRT_2;
        r.check(
            a,
            "lens_radius",
            array.lens_radius,
            array.lens_radius > half_diag,
            format!(
                "is not larger than the cell half-diagonal {} mm (pitch/√2): the sphere must cover its square cell; increase array.lens_radius or decrease array.pitch",
                shortest(half_diag)
            ),
        );
        if array.lens_radius > half_diag {
            let sag = array.lens_radius - (array.lens_radius.powi(2) - half_diag * half_diag).sqrt();
            r.check(
                a,
                "thickness",
                array.thickness,
                array.thickness > sag,
                format!(
                    "is not larger than the corner sag {} mm: the cell corners would have no material; increase array.thickness",
                    shortest(sag)
                ),
            );
        }
    }
    array
}

/// `[material]`.
fn read_material(r: &mut Reader) -> MaterialSpec {
    let m = "material";
    let material = MaterialSpec {
        name: r.string_or(m, "name", "Momentive Silopren LSR 7005"),
        refractive_index: r.f64_or(m, "refractive_index", 1.41),
        poisson_ratio: r.f64_or(m, "poisson_ratio", 0.49),
        shore_a: r.f64_or(m, "shore_a", 5.0),
        linear_shrinkage: r.f64_or(m, "linear_shrinkage", 0.0),
    };
    let n = material.refractive_index;
    r.check(
        m,
        "refractive_index",
        n,
        n.is_finite() && n > 1.0 && n < 5.0,
        "must be a refractive index in (1, 5): a lens needs an index above air's 1.0 (silicones are 1.40-1.43)",
    );
    let nu = material.poisson_ratio;
    r.check(
        m,
        "poisson_ratio",
        nu,
        nu.is_finite() && nu > -1.0 && nu < 0.5,
        "must lie in (-1, 0.5), the range of a stable isotropic solid (use 0.49-0.4999 for silicone)",
    );
    let sh = material.shore_a;
    r.check(m, "shore_a", sh, sh.is_finite() && (0.0..=100.0).contains(&sh), "must be a Shore A hardness in [0, 100]");
    let s = material.linear_shrinkage;
    r.check(
        m,
        "linear_shrinkage",
        s,
        s.is_finite() && (0.0..0.1).contains(&s),
        "must be a fraction in [0, 0.1) (0.02 = 2 %); take it from the silicone's datasheet",
    );
    material
}

/// `[aperture]`; the holes must fit the pitch of `array`.
fn read_aperture(r: &mut Reader, array: &ArraySpec) -> ApertureSpec {
    let p = "aperture";
    let aperture = ApertureSpec {
        sheet_thickness: r.f64_or(p, "sheet_thickness", 2.0),
        hole_diameter: r.f64_or(p, "hole_diameter", 0.5),
        fill_index: r.f64_or(p, "fill_index", 1.0),
        kerf: r.f64_or(p, "kerf", 0.0),
    };
    positive(r, p, "sheet_thickness", aperture.sheet_thickness, "the aperture sheet");
    positive(r, p, "hole_diameter", aperture.hole_diameter, "one hole per lens");
    if aperture.hole_diameter.is_finite() && array.pitch.is_finite() {
        r.check(
            p,
            "hole_diameter",
            aperture.hole_diameter,
            aperture.hole_diameter < array.pitch,
            format!(
                "must be smaller than array.pitch = {} mm or neighbouring holes merge; reduce aperture.hole_diameter",
                shortest(array.pitch)
            ),
        );
    }
    let fi = aperture.fill_index;
    r.check(
        p,
        "fill_index",
        fi,
        fi.is_finite() && (1.0..5.0).contains(&fi),
        "must be a refractive index in [1, 5) (1.0 = air-filled holes)",
    );
    let k = aperture.kerf;
    r.check(p, "kerf", k, k.is_finite() && k >= 0.0, "must be a finite width >= 0 mm");
    if k.is_finite() && k > 0.0 && aperture.hole_diameter.is_finite() {
        r.check(p, "kerf", k, k < aperture.hole_diameter, format!("must be smaller than aperture.hole_diameter = {} mm (the cut path would vanish); check the laser's kerf", shortest(aperture.hole_diameter)));
    }
    aperture
}

/// Slack of the fit rules (mm), far below the programs' 0.1 µm resolution: a tool that fits exactly
/// (0.75 × 0.4 + 0.3 = 0.6) must not fail by the rounding of the sum.
const FIT_SLACK_MM: f64 = 1e-9;

/// The largest standard flat end mill ([`STANDARD_END_MILLS_MM`]) of at most `cap` mm (the key's fixed
/// default before it followed the geometry, so every spec that took it keeps it) whose diameter passes
/// `fits`, the rule an explicit value is checked by; `None` when even the smallest does not.
fn fitting_end_mill(cap: f64, fits: impl Fn(f64) -> bool) -> Option<f64> {
    STANDARD_END_MILLS_MM.into_iter().filter(|&d| d <= cap).find(|&d| fits(d))
}

/// A tool key whose default follows the geometry: its value as written, else `default`; unset with no
/// default (no standard end mill fits), the key is named with `none` (what to change) and NaN returned.
fn tool_or(r: &mut Reader, section: &str, key: &str, default: Option<f64>, none: impl FnOnce() -> String) -> f64 {
    match default {
        Some(d) => r.f64_or(section, key, d),
        None if r.value(section, key).is_some() => r.f64_or(section, key, f64::NAN),
        None => {
            r.problem(&format!("{section}.{key}"), None, none());
            f64::NAN
        }
    }
}

/// Largest `mold.trim_rings`: each ring costs two pitches of block and silicone. One ring (a pitch wide)
/// holds the finishing ball's wall band whenever that band is within a pitch (2.7 mm of 7 for the
/// prototype's Ø6 ball); `wall-fillet-past-trim-rings` says when it is not.
pub const MAX_TRIM_RINGS: u64 = 3;

/// `[mold]` and the pocket's smaller side `s·(min(rows, cols) + 2·trim_rings)·pitch` (not finite when
/// `[array]` was invalid), which the machining keys' fit rules use. The corner reliefs must fit the wall
/// and the corner cell of the mold's field, and their end mill (which also contours the walls) the
/// pocket's smaller side. Unset, `corner_radius` is the radius of the largest standard end mill up to
/// Ø6 (radius 3) that meets all three.
fn read_mold(r: &mut Reader, array: &ArraySpec, linear_shrinkage: f64) -> (MoldSpec, f64) {
    let o = "mold";
    let trim_rings = r
        .u64_or(o, "trim_rings", 1, 0, "rings of sacrificial dimples around the array, trimmed off the casting")
        .unwrap_or(1);
    r.check(
        o,
        "trim_rings",
        trim_rings as f64,
        trim_rings <= MAX_TRIM_RINGS,
        format!("must be at most {MAX_TRIM_RINGS}: each ring adds two pitches of block and silicone, and one ring already holds the wall band of a ball whose band is within a pitch (fabrication.md lists each ball's band); use 1 unless the wall-fillet-past-trim-rings warning asks for more"),
    );
    let trim_rings = trim_rings.min(MAX_TRIM_RINGS) as u32;
    let pocket_min = array.pitch * (array.rows.min(array.cols) + 2 * trim_rings) as f64 / (1.0 - linear_shrinkage);
    let (tolerance, wall) = (r.f64_or(o, "tolerance", 0.05), r.f64_or(o, "wall", 15.0));
    let (floor, pour_margin) = (r.f64_or(o, "floor", 10.0), r.f64_or(o, "pour_margin", 3.0));
    // Each rule holds vacuously while the length it relates to is invalid (reported by its own key).
    let known = |v: f64| v.is_finite() && v > 0.0;
    let in_wall = |cr: f64| !known(wall) || crate::geometry::array::relief_reach(cr) < wall;
    let in_cell = |cr: f64| !known(array.pitch) || cr < 2.0 * array.pitch;
    let in_pocket = |cr: f64| !known(pocket_min) || 2.0 * cr < pocket_min;
    let fitting = fitting_end_mill(6.0, |d| in_wall(0.5 * d) && in_cell(0.5 * d) && in_pocket(0.5 * d));
    let corner_radius = tool_or(r, o, "corner_radius", fitting.map(|d| 0.5 * d), || {
        format!(
            "no standard end mill (smallest Ø{} mm) makes corner reliefs within mold.wall, below 2 x array.pitch and with its diameter below the pocket's smaller side; set mold.corner_radius to a special end mill's radius or increase mold.wall",
            shortest(STANDARD_END_MILLS_MM[STANDARD_END_MILLS_MM.len() - 1])
        )
    });
    let mold = MoldSpec { tolerance, wall, floor, pour_margin, corner_radius, trim_rings };
    positive(r, o, "tolerance", mold.tolerance, "the ± form deviation of the cavity");
    positive(r, o, "wall", mold.wall, "aluminium around the pocket");
    positive(r, o, "floor", mold.floor, "aluminium under the dimples");
    positive(r, o, "pour_margin", mold.pour_margin, "pocket depth above the fill line");
    positive(r, o, "corner_radius", mold.corner_radius, "the end mill cutting the pocket-corner reliefs");
    let cr = mold.corner_radius;
    if cr.is_finite() && cr > 0.0 && mold.wall.is_finite() && mold.wall > 0.0 {
        let reach = crate::geometry::array::relief_reach(cr);
        r.check(o, "corner_radius", cr, reach < mold.wall, format!("makes corner reliefs reaching {} mm into the wall, which is only mold.wall = {} mm; reduce mold.corner_radius or increase mold.wall", shortest(reach), shortest(mold.wall)));
    }
    if cr.is_finite() && cr > 0.0 && array.pitch.is_finite() && array.pitch > 0.0 {
        r.check(o, "corner_radius", cr, in_cell(cr), format!("must be below 2 x array.pitch = {} mm so the relief stays within the corner lens's cell; use a smaller end mill", shortest(2.0 * array.pitch)));
    }
    if cr.is_finite() && cr > 0.0 {
        r.check(o, "corner_radius", cr, in_pocket(cr), format!("makes a wall end mill Ø{} mm (2 x mold.corner_radius) that does not fit the pocket's smaller side {} mm; use a smaller end mill", shortest(2.0 * cr), shortest(pocket_min)));
    }
    (mold, pocket_min)
}

/// `[mesh]`; the default deviation and its bound come from the mold tolerance.
fn read_mesh(r: &mut Reader, mold: &MoldSpec) -> MeshSpec {
    let default_dev = if mold.tolerance.is_finite() && mold.tolerance > 0.0 { mold.tolerance / 10.0 } else { 0.005 };
    let mesh = MeshSpec { max_deviation: r.f64_or("mesh", "max_deviation", default_dev) };
    let dev = mesh.max_deviation;
    positive(r, "mesh", "max_deviation", dev, "the largest triangle-to-surface distance");
    if dev.is_finite() && dev > 0.0 && mold.tolerance.is_finite() && mold.tolerance > 0.0 {
        r.check("mesh", "max_deviation", dev, dev <= mold.tolerance, format!("must not exceed mold.tolerance = {} mm or the STL itself is out of tolerance; reduce mesh.max_deviation", shortest(mold.tolerance)));
    }
    mesh
}

/// `[mechanics]`; the strip defaults to the columns of `array`.
fn read_mechanics(r: &mut Reader, array: &ArraySpec) -> MechanicsSpec {
    let c = "mechanics";
    let model =
        r.keyword_or(c, "model", ModelKind::FemCell, &format!("must be one of {}", quoted_names::<ModelKind>()));
    let accuracy = r.f64_or(c, "accuracy", 1e-4);
    r.check(
        c,
        "accuracy",
        accuracy,
        accuracy.is_finite() && (1e-6..=0.1).contains(&accuracy),
        "must be a relative error target on R' in [1e-6, 0.1] (1e-4 costs ~20 ms per curvature for a unit cell)",
    );
    let lenses = r.f64_or(c, "strip_lenses", array.cols as f64);
    let lenses_ok =
        lenses.is_finite() && lenses == lenses.trunc() && lenses >= 1.0 && lenses <= MAX_STRIP_LENSES as f64;
    r.check(
        c,
        "strip_lenses",
        lenses,
        lenses_ok,
        format!("must be a whole number of lenses in [1, {MAX_STRIP_LENSES}] (default array.cols)"),
    );
    MechanicsSpec { model, accuracy, strip_lenses: if lenses_ok { lenses as u32 } else { 1 } }
}

/// `[machining]`; the stock allowance must stay below the form tolerance's reach of the roughing and the
/// chord tolerance well inside the scallop budget.
fn read_machining(r: &mut Reader, mold: &MoldSpec, pocket_min: f64, mold_pitch: f64) -> MachiningSpec {
    let c = "machining";
    let flutes = |r: &mut Reader, key: &str, default: u64| {
        r.u64_or(c, key, default, 1, "cutting edges of the tool").map_or(1, |n| n.min(16) as u32)
    };
    let stock_allowance = r.f64_or(c, "stock_allowance", 0.3);
    // The fit rules below take an invalid allowance (reported by its own key) as the default's.
    let allow = if stock_allowance.is_finite() { stock_allowance.max(0.0) } else { 0.3 };
    // Each rule holds vacuously while the pocket or pitch is invalid (reported under [array]).
    let known = |v: f64| v.is_finite() && v > 0.0;
    // The rough end mill clears the pocket keeping the allowance from both walls (`cam::rough`).
    let rough_fits = |d: f64| !known(pocket_min) || d + 2.0 * allow < pocket_min;
    // The dimple end mill helixes on a radius of a quarter of its diameter and keeps the allowance
    // from the walls in the outer cells: 0.75·D + allowance ≤ pitch/2 (`cam::dimples`).
    let dimple_fits = |d: f64| !known(mold_pitch) || 0.75 * d + allow <= 0.5 * mold_pitch + FIT_SLACK_MM;
    let smallest = shortest(STANDARD_END_MILLS_MM[STANDARD_END_MILLS_MM.len() - 1]);
    let rough_diameter = tool_or(r, c, "rough_diameter", fitting_end_mill(10.0, rough_fits), || {
        format!("no standard end mill (smallest Ø{smallest} mm) is narrower than the pocket's smaller side {} mm less twice machining.stock_allowance ({} mm); lower machining.stock_allowance or set machining.rough_diameter to a special end mill that fits", shortest(pocket_min), shortest(allow))
    });
    let dimple_diameter = tool_or(r, c, "dimple_diameter", fitting_end_mill(4.0, dimple_fits), || {
        format!("no standard end mill (smallest Ø{smallest} mm) satisfies 0.75 x D + machining.stock_allowance ({} mm) <= half the mold pitch {} mm; lower machining.stock_allowance or set machining.dimple_diameter to a special end mill that fits", shortest(allow), shortest(0.5 * mold_pitch))
    });
    let m = MachiningSpec {
        spindle_speed: r.f64_or(c, "spindle_speed", 12_000.0),
        rough_diameter,
        rough_flutes: flutes(r, "rough_flutes", 3),
        ball_flutes: flutes(r, "ball_flutes", 2),
        rough_chip_load: r.f64_or(c, "rough_chip_load", 0.05),
        finish_chip_load: r.f64_or(c, "finish_chip_load", 0.03),
        rough_stepdown: r.f64_or(c, "rough_stepdown", 2.0),
        rough_stepover: r.f64_or(c, "rough_stepover", 0.4),
        dimple_diameter,
        dimple_stepdown: r.f64_or(c, "dimple_stepdown", 0.5),
        stock_allowance,
        ramp_angle: r.f64_or(c, "ramp_angle", 3.0),
        safe_clearance: r.f64_or(c, "safe_clearance", 5.0),
        chord_tolerance: r.f64_or(c, "chord_tolerance", 0.001),
        acceleration: r.f64_or(c, "acceleration", 1000.0),
        rapid_feed: r.f64_or(c, "rapid_feed", 10_000.0),
    };
    let range = |r: &mut Reader, key: &str, v: f64, lo: f64, hi: f64, what: &str| {
        r.check(
            c,
            key,
            v,
            v.is_finite() && v >= lo && v <= hi,
            format!("must be in [{}, {}] ({what})", shortest(lo), shortest(hi)),
        );
    };
    range(r, "spindle_speed", m.spindle_speed, 100.0, 100_000.0, "rpm of every tool");
    range(r, "rough_diameter", m.rough_diameter, 0.2, 50.0, "mm, the flat end mill that roughs the pocket");
    range(r, "rough_chip_load", m.rough_chip_load, 0.001, 1.0, "mm per tooth");
    range(r, "finish_chip_load", m.finish_chip_load, 0.001, 1.0, "mm per tooth");
    range(r, "rough_stepdown", m.rough_stepdown, 0.05, 20.0, "mm per roughing level");
    range(
        r,
        "rough_stepover",
        m.rough_stepover,
        0.05,
        0.9,
        "fraction of the rough diameter; above 0.9 the passes leave ridges",
    );
    range(r, "dimple_diameter", m.dimple_diameter, 0.2, 50.0, "mm, the flat end mill that roughs each dimple");
    range(r, "dimple_stepdown", m.dimple_stepdown, 0.05, 5.0, "mm per dimple-roughing level");
    if mold_pitch.is_finite() && m.dimple_diameter.is_finite() && m.stock_allowance.is_finite() {
        r.check(c, "dimple_diameter", m.dimple_diameter, dimple_fits(m.dimple_diameter), format!("must satisfy 0.75 x D + machining.stock_allowance <= half the mold pitch {} mm (the helix of radius D/4 and the allowance from the walls in the outer dimples); use a smaller end mill, or leave the key out for the largest standard one that fits", shortest(0.5 * mold_pitch)));
    }
    range(r, "stock_allowance", m.stock_allowance, 0.0, 5.0, "mm left for the finishing tools");
    range(r, "ramp_angle", m.ramp_angle, 0.5, 30.0, "degrees of the helical and ramped entries");
    range(r, "safe_clearance", m.safe_clearance, 0.5, 200.0, "mm above the block top for rapids");
    range(r, "acceleration", m.acceleration, 10.0, 100_000.0, "mm/s² of the cycle-time model");
    range(r, "rapid_feed", m.rapid_feed, 100.0, 200_000.0, "mm/min of the cycle-time model");
    let need = m.rough_diameter + 2.0 * m.stock_allowance;
    if pocket_min.is_finite() && pocket_min > 0.0 && need.is_finite() {
        r.check(c, "rough_diameter", m.rough_diameter, need < pocket_min, format!("plus twice machining.stock_allowance ({} mm) must be below the pocket's smaller side {} mm; use a smaller rough end mill, or leave the key out for the largest standard one that fits", shortest(need), shortest(pocket_min)));
    }
    let budget = crate::fabrication::rules::SCALLOP_FRACTION * mold.tolerance;
    let ct = m.chord_tolerance;
    if budget.is_finite() && budget > 0.0 {
        r.check(c, "chord_tolerance", ct, ct.is_finite() && ct >= 1e-4 && ct <= 0.25 * budget, format!("must be in [0.0001, {}] mm: a quarter of the scallop budget {} x mold.tolerance, so the polylines stay well inside it (below 0.0001 mm the segments get shorter than a machine can follow)", shortest(0.25 * budget), crate::fabrication::rules::SCALLOP_FRACTION));
    }
    m
}

/// The whole build must fit in memory (`dev` is `mesh.max_deviation`); checked last and only on an
/// otherwise valid spec, because it needs the cell.
fn check_size(r: &mut Reader, array: &ArraySpec, dev: f64) {
    if !r.problems.is_empty() {
        return;
    }
    let cell =
        LensCell::new(array.pitch, array.lens_radius, array.thickness).expect("cell invariants were checked above");
    let tris = 2 * array.rows as u64 * array.cols as u64 * cell.triangles_per_cell(dev);
    if tris > MAX_TRIANGLES {
        r.problem(
            "mesh.max_deviation",
            Some(shortest(dev)),
            format!(
                "needs about {tris} triangles, more than the {MAX_TRIANGLES} one build holds in memory; increase mesh.max_deviation or build fewer lenses"
            ),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_spec_is_the_papers_prototype() {
        let s = Spec::default_spec();
        assert_eq!((s.array().rows, s.array().cols), (33, 33));
        assert_eq!((s.array().pitch, s.array().lens_radius, s.array().thickness), (7.0, 7.5, 23.0));
        assert_eq!(s.material().refractive_index, 1.41);
        assert_eq!(s.material().poisson_ratio, 0.49);
        assert_eq!(s.material().shore_a, 5.0);
        assert_eq!((s.aperture().sheet_thickness, s.aperture().hole_diameter), (2.0, 0.5));
        assert_eq!(s.mold().tolerance, 0.05);
        assert_eq!(s.mesh().max_deviation, 0.005);
        // The template shows every [optics] key at the built-in default.
        assert_eq!(s.optics(), &OpticsSpec::default());
    }

    #[test]
    fn only_array_is_required_and_defaults_follow_the_paper() {
        let s = Spec::from_toml("[array]\nrows = 2\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n").unwrap();
        assert_eq!(s.material().refractive_index, 1.41);
        assert_eq!(s.aperture().fill_index, 1.0);
        assert_eq!(s.mesh().max_deviation, s.mold().tolerance / 10.0);
        assert_eq!(s.optics(), &OpticsSpec::default());
        assert_eq!(s.optics().kappa_t, crate::optics::sweep::DEFAULT_KAPPA_T.to_vec());
    }

    #[test]
    fn machining_defaults_match_the_template_and_bad_keys_are_named() {
        let bare =
            Spec::from_toml("[array]\nrows = 33\ncols = 33\npitch = 7\nlens_radius = 7.5\nthickness = 23\n").unwrap();
        assert_eq!(bare.machining(), Spec::default_spec().machining());
        // A one-row pocket (7 mm, no trim rings) takes the largest standard end mill that fits with the
        // allowance; a one-ring pocket (21 mm) the largest standard one, Ø10.
        let narrow = "[array]\nrows = 1\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";
        assert_eq!(Spec::from_toml(narrow).unwrap().machining().rough_diameter, 10.0);
        let narrow = Spec::from_toml(&format!("{narrow}[mold]\ntrim_rings = 0\n")).unwrap();
        assert_eq!(narrow.machining().rough_diameter, 6.0);
        // trim_rings: an integer in 0..=3, named when outside.
        for (bad, what) in [("4", "at most 3"), ("-1", ""), ("1.5", "")] {
            let toml = format!("[array]\nrows = 2\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[mold]\ntrim_rings = {bad}\n");
            let Err(SpecError::Invalid(p)) = Spec::from_toml(&toml) else { panic!("trim_rings = {bad} accepted") };
            assert_eq!(p.iter().map(|p| p.key.as_str()).collect::<Vec<_>>(), ["mold.trim_rings"], "{bad}: {p:?}");
            assert!(p[0].message.contains(what), "{bad}: {p:?}");
        }
        let bad = "[array]\nrows = 2\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[mold]\ntrim_rings = 0\n[machining]\n\
                   rough_diameter = 20\nrough_stepover = 1.5\ndimple_diameter = 5\nchord_tolerance = 0.01\nrough_flutes = 0\nspindle_speed = -1\n";
        let Err(SpecError::Invalid(problems)) = Spec::from_toml(bad) else { panic!("accepted") };
        let keys: Vec<&str> = problems.iter().map(|p| p.key.as_str()).collect();
        for k in [
            "machining.rough_diameter",
            "machining.rough_stepover",
            "machining.dimple_diameter",
            "machining.chord_tolerance",
            "machining.rough_flutes",
            "machining.spindle_speed",
        ] {
            assert!(keys.contains(&k), "{k} not named: {problems:?}");
        }
    }

    #[test]
    fn unset_tools_follow_the_pitch_and_a_misfit_names_its_key() {
        let ringed = "[array]\nrows = 1\ncols = 3\npitch = 1.2\nlens_radius = 1.3\nthickness = 2\n";
        // By hand from the rules, with the default trim ring the pocket is 3 cells (3.6 mm) across:
        // rough D + 0.6 < 3.6 gives 2; dimples 0.75 D + 0.3 <= 0.6 gives 0.4 (exactly); reliefs
        // D/2 < 2.4 and D < 3.6 give 3, radius 1.5.
        let s = Spec::from_toml(ringed).unwrap();
        assert_eq!(s.mold().trim_rings, 1);
        assert_eq!((s.machining().rough_diameter, s.machining().dimple_diameter), (2.0, 0.4));
        assert_eq!(s.mold().corner_radius, 1.5);
        // Without it the pocket is the 1-row array (1.2 mm): rough D + 0.6 < 1.2 gives 0.5; reliefs
        // D/2 < 2.4 and D < 1.2 give 1, radius 0.5.
        let fine = format!("{ringed}[mold]\ntrim_rings = 0\n");
        let s = Spec::from_toml(&fine).unwrap();
        assert_eq!((s.machining().rough_diameter, s.machining().dimple_diameter), (0.5, 0.4));
        assert_eq!(s.mold().corner_radius, 0.5);
        // Set by hand, a tool that does not fit stays an error naming its key.
        let Err(SpecError::Invalid(p)) = Spec::from_toml(&format!("{fine}[machining]\ndimple_diameter = 0.5\n")) else {
            panic!("accepted")
        };
        assert_eq!(p.len(), 1, "{p:?}");
        assert_eq!(p[0].key, "machining.dimple_diameter");
        // An explicit relief radius whose wall end mill (Ø2r) is wider than the 1.2 mm pocket would cut
        // the walls: an error naming the key, not a build with broken toolpaths.
        let Err(SpecError::Invalid(p)) = Spec::from_toml(&format!(
            "{fine}corner_radius = 1
"
        )) else {
            panic!("accepted")
        };
        assert_eq!(p.iter().map(|p| p.key.as_str()).collect::<Vec<_>>(), ["mold.corner_radius"], "{p:?}");
        assert!(p[0].message.contains("pocket"), "{p:?}");
        // When not even the smallest standard end mill fits, the unset keys are named with the fix.
        let tiny =
            "[array]\nrows = 1\ncols = 1\npitch = 0.8\nlens_radius = 0.6\nthickness = 1\n[mold]\ntrim_rings = 0\n";
        let Err(SpecError::Invalid(p)) = Spec::from_toml(tiny) else { panic!("accepted") };
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["machining.rough_diameter", "machining.dimple_diameter"], "{p:?}");
        assert!(p.iter().all(|p| p.message.contains("no standard end mill") && p.message.contains("stock_allowance")));
        // A thinner allowance lets the smallest ones in.
        let s = Spec::from_toml(&format!("{tiny}[machining]\nstock_allowance = 0.1\n")).unwrap();
        assert_eq!((s.machining().rough_diameter, s.machining().dimple_diameter), (0.5, 0.4));
    }
}
