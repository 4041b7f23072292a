//! Machining aids and design-for-manufacture checks of a spec: the ball-end mill table for the
//! dimples and its stepover, the cavity's shrinkage scale and what an error in it does to the sheet's
//! registration, and warnings a shop would raise before quoting. The rules and closed forms they
//! apply are [`super::rules`].

use super::rules::{
    exact_scallop, stepover_for, wall_fillet_band, wall_fillet_height, MAX_FILLET_BAND_FRACTION, MAX_LASER_ASPECT,
    MAX_REACH_RATIO, MIN_WALL_MM, SCALLOP_FRACTION, SHRINKAGE_ERROR, STANDARD_BALLS_MM, TYPICAL_LASER_KERF_MM,
};
use crate::geometry::aperture::sheet_layout;
use crate::geometry::array::{mold_field, mold_levels};
use crate::report::fabrication::{BallEndMill, BallRow, DfmWarning, Fabrication, ShrinkageRegistration};
use crate::spec::Spec;

/// The pocket's concave corner radius: the end mill that cuts the corner reliefs (dog-bones),
/// `mold.corner_radius`. An `Option` so a pocket without reliefs needs no special case downstream.
pub fn pocket_corner_radius(spec: &Spec) -> Option<f64> {
    Some(spec.mold().corner_radius)
}

pub fn ball_end_mill(spec: &Spec) -> BallEndMill {
    let design = spec.design();
    let lv = mold_levels(&design);
    // The dimples: the cavity's sphere radius and pitch, `s·R` and `s·w`.
    let dimples = mold_field(&design);
    let (big_r, pitch) = (dimples.radius, dimples.pitch);
    let m = spec.mold();
    let corner = pocket_corner_radius(spec);
    let max_radius = corner.map_or(big_r, |c| c.min(big_r));
    let h = SCALLOP_FRACTION * m.tolerance;
    let slope = (pitch * std::f64::consts::FRAC_1_SQRT_2 / big_r).asin();
    let reach = lv.top_z - lv.dimple_bottom_z;
    let table: Vec<BallRow> = STANDARD_BALLS_MM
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
            BallRow {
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
    let largest = |ok: &dyn Fn(&BallRow) -> bool| {
        table.iter().filter(|r| r.usable && ok(r)).map(|r| r.diameter_mm).reduce(f64::max)
    };
    let recommended = largest(&|_| true);
    // The trim rings hold the finishing ball's wall fillet when it is no wider than they are; then no
    // rim pass is needed (what it would finish is cut off the casting).
    let rings = pitch * m.trim_rings as f64;
    let band_of = |d: Option<f64>| table.iter().find(|r| Some(r.diameter_mm) == d).and_then(|r| r.wall_fillet_band_mm);
    let held = band_of(recommended).is_some_and(|b| m.trim_rings > 0 && b <= rings);
    let rim = if held {
        None
    } else {
        largest(&|r| r.wall_fillet_band_mm.is_some_and(|b| b <= MAX_FILLET_BAND_FRACTION * pitch))
    };
    BallEndMill {
        cavity_radius_mm: big_r,
        pocket_corner_radius_mm: corner,
        max_radius_mm: max_radius,
        scallop_fraction_of_tolerance: SCALLOP_FRACTION,
        scallop_target_mm: h,
        max_slope_deg: slope.to_degrees(),
        reach_depth_mm: reach,
        recommended_diameter_mm: recommended,
        trim_rings: m.trim_rings,
        trim_ring_width_mm: rings,
        rim_diameter_mm: rim,
        table,
    }
}

pub fn shrinkage_registration(spec: &Spec) -> ShrinkageRegistration {
    let a = spec.array();
    let sh = spec.material().linear_shrinkage;
    let half = |n: u32| 0.5 * (n as f64 - 1.0) * a.pitch;
    let edge = half(a.cols.max(a.rows));
    let corner = half(a.cols).hypot(half(a.rows));
    let per = SHRINKAGE_ERROR / (1.0 - sh);
    let hole_r = sheet_layout(&spec.design()).hole_radius;
    ShrinkageRegistration {
        linear_shrinkage: sh,
        cavity_scale: spec.cavity_scale(),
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

/// The full fabrication report for `spec`.
pub fn fabrication(spec: &Spec) -> Fabrication {
    let ball = ball_end_mill(spec);
    let shrink = shrinkage_registration(spec);
    let warnings = warnings(spec, &ball, &shrink);
    Fabrication {
        ball_end_mill: ball,
        shrinkage: shrink,
        profile_tolerance_zone_mm: 2.0 * spec.mold().tolerance,
        warnings,
    }
}

fn warnings(spec: &Spec, ball: &BallEndMill, sh: &ShrinkageRegistration) -> Vec<DfmWarning> {
    let mut w = Vec::new();
    let mut warn = |code: &'static str, message: String| w.push(DfmWarning { code, message });
    let (a, m, p) = (spec.array(), spec.mold(), spec.aperture());
    if m.wall < MIN_WALL_MM {
        warn("thin-wall", format!("mold.wall = {} mm is below {MIN_WALL_MM} mm: the pocket walls will chatter while milled and the block may distort when clamped", m.wall));
    }
    if m.floor < MIN_WALL_MM {
        warn("thin-floor", format!("mold.floor = {} mm is below {MIN_WALL_MM} mm under the deepest dimple: the floor may spring while the dimples are milled", m.floor));
    }
    if p.hole_diameter < TYPICAL_LASER_KERF_MM {
        warn("hole-below-kerf", format!("aperture.hole_diameter = {} mm is smaller than a typical laser kerf ({TYPICAL_LASER_KERF_MM} mm): a laser cannot cut it as a hole; drill it (aperture-sheet.drl) or etch it", p.hole_diameter));
    }
    let aspect = p.sheet_thickness / p.hole_diameter;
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
            let pitch = mold_field(&spec.design()).pitch;
            let last = ball.rim_diameter_mm.and_then(|d| ball.table.iter().find(|r| r.diameter_mm == d)).unwrap_or(row);
            if m.trim_rings == 0 {
                // The walls meet the outer lenses' dimples: whatever ball finishes last leaves its fillet
                // on the optics.
                let smallest = ball.table.iter().find(|r| r.usable && r.wall_fillet_height_mm.is_some());
                if let (Some(h), Some(b), Some(sm)) = (last.wall_fillet_height_mm, last.wall_fillet_band_mm, smallest) {
                    if h > m.tolerance {
                        warn("wall-fillet-on-lenses", format!(
                            "with mold.trim_rings = 0 the pocket walls meet the outer lenses' dimples: the Ø{} mm ball that finishes them last leaves a fillet {h:.3} mm high at the wall and {b:.3} mm wide on every outer lens, beyond mold.tolerance = {} mm (the smallest standard ball, Ø{} mm, would leave {:.3} mm, and must reach {:.1} mm deep); set mold.trim_rings = 1 (the default) and trim the casting to the array's outline",
                            last.diameter_mm, m.tolerance, sm.diameter_mm, sm.wall_fillet_height_mm.unwrap_or_default(), ball.reach_depth_mm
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
