//! Machining aids and design-for-manufacture checks of a [`Job`]: the ball-end mill table for the
//! dimples and its stepover, the cavity's shrinkage scale and what an error in it does to the sheet's
//! registration, and warnings a shop would raise before quoting. The rules and closed forms they
//! apply are [`super::rules`].

use super::rules::{
    exact_scallop, stepover_for, wall_fillet_band, wall_fillet_height, MAX_FILLET_BAND_FRACTION, MAX_LASER_ASPECT,
    MAX_REACH_RATIO, MIN_WALL_MM, SCALLOP_FRACTION, SHRINKAGE_ERROR, STANDARD_BALLS_MM, TYPICAL_LASER_KERF_MM,
};
use super::Job;
use crate::geometry::aperture::sheet_layout;
use crate::geometry::array::{mold_field, mold_levels};

/// One row of the ball-end mill table.
#[derive(Debug, Clone, PartialEq)]
pub struct BallOption {
    pub diameter_mm: f64,
    pub radius_mm: f64,
    pub usable: bool,
    /// Why the ball is not usable, when it is not.
    pub limited_by: Option<String>,
    /// Stepover along the surface for the scallop target (approximation); `None` if unusable.
    pub stepover_mm: Option<f64>,
    /// Horizontal stepover of a parallel-planes raster: the surface stepover scaled to the ball
    /// centres' offset sphere, `(R − r)/R`, times the cosine of the steepest slope of the dimple (at
    /// the cell corner), so the scallop target holds everywhere (the cutting simulation checks it).
    pub raster_stepover_mm: Option<f64>,
    /// Exact scallop height at `stepover_mm`.
    pub exact_scallop_mm: Option<f64>,
    /// Raster passes across one cell and the approximate finishing path over the whole pocket (m).
    pub passes_per_cell: Option<u32>,
    pub finishing_path_m: Option<f64>,
    /// Width along the pocket walls that this ball cannot finish (see [`wall_fillet_band`]).
    pub wall_fillet_band_mm: Option<f64>,
    /// Height of the material this ball leaves against a wall, at an outer dimple's middle (see [`wall_fillet_height`]).
    pub wall_fillet_height_mm: Option<f64>,
    /// Depth from the block top to the dimple bottoms over the tool diameter.
    pub reach_to_diameter: f64,
}

/// Ball-end mill choice for finishing the dimples.
#[derive(Debug, Clone, PartialEq)]
pub struct BallChoice {
    /// Dimple (cavity) sphere radius, `s·R`.
    pub cavity_radius_mm: f64,
    /// Concave corner radius of the pocket (the corner-relief end mill), when the spec has one.
    pub pocket_corner_radius_mm: Option<f64>,
    /// Largest usable ball radius: `min(s·R, pocket corner radius)` (the same tool is assumed to
    /// finish the pocket walls and their corner reliefs).
    pub max_radius_mm: f64,
    pub scallop_fraction_of_tolerance: f64,
    /// Scallop target: `SCALLOP_FRACTION × mold.tolerance`.
    pub scallop_target_mm: f64,
    /// Steepest dimple slope (at the cell corners), degrees.
    pub max_slope_deg: f64,
    /// Depth the tool must reach: block top to the dimple bottoms.
    pub reach_depth_mm: f64,
    /// Largest usable standard diameter (fewest passes over the inner dimples), `None` if none fits.
    pub recommended_diameter_mm: Option<f64>,
    /// `mold.trim_rings` and their width from the walls to the lenses (mm): the sacrificial dimples
    /// that hold the walls' fillet and are trimmed off the casting.
    pub trim_rings: u32,
    pub trim_ring_width_mm: f64,
    /// The tool for a finishing pass along the pocket walls, when the trim rings do not hold the
    /// recommended ball's fillet: the largest usable standard diameter whose wall fillet band stays
    /// within `MAX_FILLET_BAND_FRACTION` of the pitch. `None` when no pass is needed or no ball fits.
    pub rim_diameter_mm: Option<f64>,
    pub table: Vec<BallOption>,
}

/// Registration of the sheet's holes to the lens axes under a shrinkage error.
#[derive(Debug, Clone, PartialEq)]
pub struct Registration {
    pub linear_shrinkage: f64,
    /// Scale applied to the cavity, `1/(1 − shrinkage)`.
    pub cavity_scale: f64,
    /// The error band in the shrinkage assumption (absolute, ± fraction).
    pub shrinkage_error: f64,
    /// Distance from the array centre to the outermost lens axis along the longer side, and to
    /// the corner lens axis.
    pub centre_to_edge_lens_mm: f64,
    pub centre_to_corner_lens_mm: f64,
    /// Misregistration `ρ·δ/(1 − shrinkage)` at those lenses for δ = ±`shrinkage_error`, with the
    /// sheet aligned at the array centre (best case; aligned at one corner the far corner sees twice
    /// the corner figure).
    pub edge_misregistration_mm: f64,
    pub corner_misregistration_mm: f64,
    pub hole_radius_mm: f64,
    /// Largest shrinkage error that keeps the corner lenses within a hole radius of their holes.
    pub max_shrinkage_error_for_hole_radius: f64,
}

/// A design-for-manufacture warning: not an error (the files are still written), but something the
/// shop or the designer should look at.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub code: &'static str,
    pub message: String,
}

/// Everything `fabrication.md`, the shop drawing and the `fabrication` section of `build.json` say
/// (`report::fabrication::Fabrication` is its serialized form).
#[derive(Debug, Clone, PartialEq)]
pub struct MachiningAids {
    pub ball_end_mill: BallChoice,
    pub shrinkage: Registration,
    /// ISO 1101 / ASME Y14.5 surface-profile zone width for the dimples: `2 × mold.tolerance`.
    pub profile_tolerance_zone_mm: f64,
    pub warnings: Vec<Warning>,
}

/// The pocket's concave corner radius: the end mill that cuts the corner reliefs (dog-bones),
/// `mold.corner_radius`. An `Option` so a pocket without reliefs needs no special case downstream.
pub fn pocket_corner_radius(job: &Job) -> Option<f64> {
    Some(job.design.mold.corner_radius)
}

pub fn ball_end_mill(job: &Job) -> BallChoice {
    let design = job.design;
    let lv = mold_levels(&design);
    // The dimples: the cavity's sphere radius and pitch, `s·R` and `s·w`.
    let dimples = mold_field(&design);
    let (big_r, pitch) = (dimples.radius, dimples.pitch);
    let (tolerance, trim_rings) = (job.tolerance, design.mold.trim_rings);
    let corner = pocket_corner_radius(job);
    let max_radius = corner.map_or(big_r, |c| c.min(big_r));
    let h = SCALLOP_FRACTION * tolerance;
    let slope = (pitch * std::f64::consts::FRAC_1_SQRT_2 / big_r).asin();
    let reach = lv.top_z - lv.dimple_bottom_z;
    let table: Vec<BallOption> = STANDARD_BALLS_MM
        .iter()
        .map(|&d| {
            let r = 0.5 * d;
            let limited_by = if r > big_r {
                Some(format!("radius {r} mm > dimple radius {big_r:.4} mm: cannot reach the dimple bottoms"))
            } else if corner.is_some_and(|c| r > c) {
                Some(format!("radius {r} mm > pocket corner radius {} mm", corner.unwrap_or_default()))
            } else {
                None
            };
            let usable = limited_by.is_none();
            // A ball equal to the dimple leaves no scallop: one pass per cell would do; cap at the pitch.
            let stepover = usable.then(|| stepover_for(h, r, big_r).unwrap_or(pitch).min(pitch));
            // Raster lines space the ball centres, which run on the offset sphere of radius R − r: contact
            // points a surface distance s apart (angle s/R about the sphere centre) have centres
            // (R − r)·s/R apart, and at the steepest slope that is s·(R − r)/R·cos(slope) horizontally.
            let raster = stepover.map(|st| st * (big_r - r) / big_r * slope.cos());
            let passes = raster.map(|dx| (pitch / dx).ceil() as u32);
            BallOption {
                diameter_mm: d,
                radius_mm: r,
                usable,
                limited_by,
                stepover_mm: stepover,
                raster_stepover_mm: raster,
                exact_scallop_mm: stepover.map(|st| exact_scallop(st, r, big_r)),
                passes_per_cell: passes,
                finishing_path_m: raster.map(|dx| lv.pocket[0] * lv.pocket[1] / dx / 1000.0),
                wall_fillet_band_mm: wall_fillet_band(r, big_r, 0.5 * pitch),
                wall_fillet_height_mm: wall_fillet_height(r, big_r, 0.5 * pitch),
                reach_to_diameter: reach / d,
            }
        })
        .collect();
    let largest = |ok: &dyn Fn(&BallOption) -> bool| {
        table.iter().filter(|r| r.usable && ok(r)).map(|r| r.diameter_mm).reduce(f64::max)
    };
    let recommended = largest(&|_| true);
    // The trim rings hold the finishing ball's wall fillet when it is no wider than they are; then no
    // rim pass is needed (what it would finish is cut off the casting).
    let rings = pitch * trim_rings as f64;
    let band_of = |d: Option<f64>| table.iter().find(|r| Some(r.diameter_mm) == d).and_then(|r| r.wall_fillet_band_mm);
    let held = band_of(recommended).is_some_and(|b| trim_rings > 0 && b <= rings);
    let rim = if held {
        None
    } else {
        largest(&|r| r.wall_fillet_band_mm.is_some_and(|b| b <= MAX_FILLET_BAND_FRACTION * pitch))
    };
    BallChoice {
        cavity_radius_mm: big_r,
        pocket_corner_radius_mm: corner,
        max_radius_mm: max_radius,
        scallop_fraction_of_tolerance: SCALLOP_FRACTION,
        scallop_target_mm: h,
        max_slope_deg: slope.to_degrees(),
        reach_depth_mm: reach,
        recommended_diameter_mm: recommended,
        trim_rings,
        trim_ring_width_mm: rings,
        rim_diameter_mm: rim,
        table,
    }
}

pub fn shrinkage_registration(job: &Job) -> Registration {
    let a = &job.design.array;
    let sh = job.linear_shrinkage;
    let half = |n: u32| 0.5 * (n as f64 - 1.0) * a.cell.pitch();
    let edge = half(a.cols.max(a.rows));
    let corner = half(a.cols).hypot(half(a.rows));
    let per = SHRINKAGE_ERROR / (1.0 - sh);
    let hole_r = sheet_layout(&job.design).hole_radius;
    Registration {
        linear_shrinkage: sh,
        cavity_scale: job.design.mold.cavity_scale,
        shrinkage_error: SHRINKAGE_ERROR,
        centre_to_edge_lens_mm: edge,
        centre_to_corner_lens_mm: corner,
        edge_misregistration_mm: edge * per,
        corner_misregistration_mm: corner * per,
        hole_radius_mm: hole_r,
        // A single lens (corner = 0) registers at any shrinkage error.
        max_shrinkage_error_for_hole_radius: if corner > 0.0 { hole_r * (1.0 - sh) / corner } else { f64::INFINITY },
    }
}

/// The machining aids and DFM warnings of `job`.
pub fn aids(job: &Job) -> MachiningAids {
    let ball = ball_end_mill(job);
    let shrink = shrinkage_registration(job);
    let warnings = warnings(job, &ball, &shrink);
    MachiningAids { ball_end_mill: ball, shrinkage: shrink, profile_tolerance_zone_mm: 2.0 * job.tolerance, warnings }
}

fn warnings(job: &Job, ball: &BallChoice, sh: &Registration) -> Vec<Warning> {
    let mut w = Vec::new();
    let mut warn = |code: &'static str, message: String| w.push(Warning { code, message });
    let (a, m, p) = (&job.design.array, &job.design.mold, &job.design.sheet);
    if m.wall < MIN_WALL_MM {
        warn("thin-wall", format!("mold.wall = {} mm is below {MIN_WALL_MM} mm: the pocket walls will chatter while milled and the block may distort when clamped", m.wall));
    }
    if m.floor < MIN_WALL_MM {
        warn("thin-floor", format!("mold.floor = {} mm is below {MIN_WALL_MM} mm under the deepest dimple: the floor may spring while the dimples are milled", m.floor));
    }
    if p.hole_diameter < TYPICAL_LASER_KERF_MM {
        warn("hole-below-kerf", format!("aperture.hole_diameter = {} mm is smaller than a typical laser kerf ({TYPICAL_LASER_KERF_MM} mm): a laser cannot cut it as a hole; drill it (aperture-sheet.drl) or etch it", p.hole_diameter));
    }
    let aspect = p.thickness / p.hole_diameter;
    if aspect > MAX_LASER_ASPECT {
        warn("hole-aspect", format!("aperture.sheet_thickness / hole_diameter = {aspect:.2} > {MAX_LASER_ASPECT}: a laser-cut hole this deep tapers (entry wider than exit); drill the holes (aperture-sheet.drl) or measure the exit diameter on a test cut"));
    }
    if sh.corner_misregistration_mm > sh.hole_radius_mm {
        warn("shrinkage-misregistration", format!(
            "a ±{:.1} % error in material.linear_shrinkage moves the corner lens axes {:.3} mm (edge {:.3} mm) from their holes, more than the hole radius {} mm; confirm the shrinkage on a test casting (it must be known to ±{:.3} %) or cut the sheet to the measured part",
            100.0 * sh.shrinkage_error, sh.corner_misregistration_mm, sh.edge_misregistration_mm, sh.hole_radius_mm, 100.0 * sh.max_shrinkage_error_for_hole_radius
        ));
    }
    match ball.recommended_diameter_mm.and_then(|d| ball.table.iter().find(|r| r.diameter_mm == d)) {
        None => warn("no-ball-fits", format!("no standard ball-end mill (smallest Ø{} mm) fits a dimple of radius {:.4} mm: the dimple bottoms cannot be reached", STANDARD_BALLS_MM[0], ball.cavity_radius_mm)),
        Some(row) => {
            // Both the dimple tool and the rim tool work at the full depth.
            let rim = ball.rim_diameter_mm.and_then(|d| ball.table.iter().find(|r| r.diameter_mm == d));
            for (role, r) in std::iter::once(("dimple", row)).chain(rim.filter(|r| r.diameter_mm != row.diameter_mm).map(|r| ("rim-pass", r))) {
                if r.reach_to_diameter > MAX_REACH_RATIO {
                    warn("tool-reach", format!(
                        "the Ø{} mm {role} ball must reach {:.2} mm below the block top ({:.1} x its diameter, above {MAX_REACH_RATIO}): use a long-neck tool or reduce mold.pour_margin",
                        r.diameter_mm, ball.reach_depth_mm, r.reach_to_diameter
                    ));
                }
            }
            let pitch = mold_field(&job.design).pitch;
            let last = ball.rim_diameter_mm.and_then(|d| ball.table.iter().find(|r| r.diameter_mm == d)).unwrap_or(row);
            if m.trim_rings == 0 {
                // The walls meet the outer lenses' dimples: whatever ball finishes last leaves its fillet
                // on the optics.
                let smallest = ball.table.iter().find(|r| r.usable && r.wall_fillet_height_mm.is_some());
                if let (Some(h), Some(b), Some(sm)) = (last.wall_fillet_height_mm, last.wall_fillet_band_mm, smallest) {
                    if h > job.tolerance {
                        warn("wall-fillet-on-lenses", format!(
                            "with mold.trim_rings = 0 the pocket walls meet the outer lenses' dimples: the Ø{} mm ball that finishes them last leaves a fillet {h:.3} mm high at the wall and {b:.3} mm wide on every outer lens, beyond mold.tolerance = {} mm (the smallest standard ball, Ø{} mm, would leave {:.3} mm, and must reach {:.1} mm deep); set mold.trim_rings = 1 (the default) and trim the casting to the array's outline",
                            last.diameter_mm, job.tolerance, sm.diameter_mm, sm.wall_fillet_height_mm.unwrap_or_default(), ball.reach_depth_mm
                        ));
                    }
                }
            } else if let Some(band) = row.wall_fillet_band_mm.filter(|b| *b > ball.trim_ring_width_mm) {
                warn("wall-fillet-past-trim-rings", format!(
                    "the Ø{} mm ball's wall fillet reaches {band:.3} mm from the walls, past the {} trim ring{} ({:.3} mm){}",
                    row.diameter_mm,
                    m.trim_rings,
                    if m.trim_rings == 1 { "" } else { "s" },
                    ball.trim_ring_width_mm,
                    ball.rim_diameter_mm.map_or("; no standard ball keeps its band within 10 % of the pitch: add a trim ring".to_string(), |d| format!("; a rim pass along the walls with a Ø{d} mm ball finishes the rest"))
                ));
            }
            if let Some(band) = row.wall_fillet_band_mm.filter(|b| m.trim_rings == 0 && *b > MAX_FILLET_BAND_FRACTION * pitch) {
                let reach = if band >= pitch {
                    "cannot touch the outer ring of dimples at all (the wall holds it off)".to_string()
                } else {
                    format!("leaves a fillet reaching {band:.3} mm ({:.0} % of the pitch) into the outer ring of lenses", 100.0 * band / pitch)
                };
                warn("wall-fillet", format!(
                    "the Ø{} mm ball cannot finish the crease where the pocket walls meet the outer dimples: it {reach}; {}",
                    row.diameter_mm,
                    ball.rim_diameter_mm.map_or("no standard ball keeps that band within 10 % of the pitch".to_string(), |d| format!("finish a rim pass along the walls with a Ø{d} mm ball"))
                ));
            }
        }
    }
    if a.rows < 2 || a.cols < 2 {
        warn("no-fiducials", "the array has no interior cell corner, so the sheet carries no fiducial crosses; register it by its outline".to_string());
    }
    w
}
