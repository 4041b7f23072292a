//! Machining aids and design-for-manufacture checks, all closed forms of the spec: the ball-end mill
//! for the dimples and its stepover, the cavity's shrinkage scale and what an error in it does to
//! the sheet's registration, and warnings a shop would raise before quoting.
//!
//! Scallop (cusp) height of a ball of radius `r` stepping `s` over a concave surface of radius `R`
//! (`r ≤ R`): `h ≈ (s²/8)(1/r − 1/R)`, the two-circle relation to second order in `s`. The exact
//! height ([`exact_scallop`]) is reported next to it so the approximation's error is visible.

use crate::geometry::aperture::sheet_layout;
use crate::geometry::array::{mold_field, mold_levels};
use crate::report::fabrication::{BallEndMill, BallRow, DfmWarning, Fabrication, ShrinkageRegistration};
use crate::spec::Spec;

/// Standard metric ball-end mill diameters (mm) a job shop stocks.
pub const STANDARD_BALLS_MM: [f64; 12] = [0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 16.0];
/// Standard metric flat end-mill diameters (mm), largest first: the solid-carbide sizes a job shop
/// stocks, whole millimetres from 10 down to 1, then the micro end mills 0.5, 0.4, 0.3 and 0.2. The
/// tools that must fit the geometry (`machining.rough_diameter`, `machining.dimple_diameter`,
/// `mold.corner_radius`) default to the largest of these that fits (`spec::fitting_end_mill`).
pub const STANDARD_END_MILLS_MM: [f64; 12] = [10.0, 8.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.5, 0.4, 0.3, 0.2];
/// Share of the ± form tolerance the finishing scallop may use; the rest is left for machine,
/// tool-wear and set-up errors.
pub const SCALLOP_FRACTION: f64 = 0.2;
/// The shrinkage-uncertainty band the registration figures assume (±0.5 % linear).
pub const SHRINKAGE_ERROR: f64 = 0.005;
/// Thinnest sensible aluminium wall and floor (mm): below this a pocket wall chatters while being
/// milled and the block distorts when clamped.
pub const MIN_WALL_MM: f64 = 5.0;
/// A typical CO₂/fibre laser kerf in polymer sheet (mm); a hole below it cannot be cut as a hole.
pub const TYPICAL_LASER_KERF_MM: f64 = 0.15;
/// Largest sheet-thickness-to-hole-diameter ratio a laser cuts without a noticeable taper.
pub const MAX_LASER_ASPECT: f64 = 3.0;
/// Largest reach-to-diameter ratio of a stock long-neck ball mill; beyond it tools deflect and chatter.
pub const MAX_REACH_RATIO: f64 = 10.0;
/// Largest band (fraction of the pitch) along the pocket walls that the ball may leave unfinished.
pub const MAX_FILLET_BAND_FRACTION: f64 = 0.1;

/// Scallop height by the approximation `h ≈ (s²/8)(1/r − 1/R)`.
pub fn approx_scallop(stepover: f64, r_tool: f64, r_surface: f64) -> f64 {
    stepover * stepover / 8.0 * (1.0 / r_tool - 1.0 / r_surface)
}

/// The stepover (measured along the surface) that gives scallop `h` by the approximation; `None`
/// when the ball matches the surface (`r = R`, no scallop at any stepover) or does not fit (`r > R`).
pub fn stepover_for(h: f64, r_tool: f64, r_surface: f64) -> Option<f64> {
    let k = 1.0 / r_tool - 1.0 / r_surface;
    (k > 0.0).then(|| (8.0 * h / k).sqrt())
}

/// Exact scallop height between two passes of a ball of radius `r` whose contact points are `s`
/// apart along a concave circle of radius `R`: the ball centres lie on the circle of radius `R − r`,
/// `α = s/R` apart; the cusp is where the two ball circles meet on the bisector, at distance
/// `ρ·cos(α/2) + √(r² − ρ²·sin²(α/2))` from the centre (`ρ = R − r`), and `h = R −` that.
pub fn exact_scallop(stepover: f64, r_tool: f64, r_surface: f64) -> f64 {
    let rho = r_surface - r_tool;
    let half = 0.5 * stepover / r_surface;
    let d = rho * half.cos() + (r_tool * r_tool - (rho * half.sin()).powi(2)).sqrt();
    r_surface - d
}

/// How far from a pocket wall a ball of radius `r` can first touch a dimple of radius `R` whose
/// centre is `a` from the wall. Touching the dimple at `P` puts the ball's centre on the line from
/// the sphere's centre `C` through `P`, at `R − r` from `C`; not gouging the wall needs that centre at
/// least `r` from it. So the reachable contact points start at `a + R·(r − a)/(R − r)` from the wall —
/// the same at every height and position along the wall. Between the wall and that line the ball
/// leaves a fillet, so the outer ring of cast lenses gets a rounded edge that wide; a value beyond
/// the pitch means the ball cannot touch the outer dimples at all. `None` when `r ≥ R`.
pub fn wall_fillet_band(r_tool: f64, r_surface: f64, a: f64) -> Option<f64> {
    let rho = r_surface - r_tool;
    (rho > 0.0).then(|| a + r_surface * (r_tool - a) / rho)
}

/// Height of the fillet a ball of radius `r` leaves against a pocket wall, at the middle of an outer
/// dimple of radius `R` whose centre is `a` from the wall: the ball touching the wall has its centre
/// `r` from it, `√((R − r)² − (a − r)²)` below the sphere centre, and its equator on the wall there;
/// the nominal floor meets the wall `√(R² − a²)` below the centre. The difference is the material left
/// at the wall, where a cast lens's rim gets rounded off. `None` when `r ≥ R` or the ball cannot touch
/// the dimple within its cell.
pub fn wall_fillet_height(r_tool: f64, r_surface: f64, a: f64) -> Option<f64> {
    let (rho, d) = (r_surface - r_tool, a - r_tool);
    (rho > 0.0 && rho > d.abs() && r_surface > a)
        .then(|| (r_surface * r_surface - a * a).sqrt() - (rho * rho - d * d).sqrt())
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approximation_matches_the_exact_scallop_to_second_order() {
        // h_exact − h_approx = O(s⁴): the relative error falls ~100x per decade of stepover.
        for (r, big_r) in [(3.0, 7.5), (1.0, 7.5), (0.5, 2.0), (5.0, 5.5)] {
            let mut last = f64::INFINITY;
            for s in [0.4, 0.04, 0.004] {
                let (ex, ap) = (exact_scallop(s, r, big_r), approx_scallop(s, r, big_r));
                let rel = (ex - ap).abs() / ex;
                assert!(rel < 0.3 * last.min(1.0) || rel < 1e-8, "r {r} R {big_r} s {s}: rel {rel} after {last}");
                last = rel;
            }
        }
        // A ball the size of the surface leaves none.
        assert!(exact_scallop(0.5, 7.5, 7.5).abs() < 1e-12);
    }

    #[test]
    fn stepover_inverts_the_approximation() {
        let s = stepover_for(0.01, 3.0, 7.5).unwrap();
        // (s²/8)(1/3 − 1/7.5) = 0.01 → s² = 0.08/0.2 = 0.4.
        assert!((s - 0.4f64.sqrt()).abs() < 1e-15);
        assert!(stepover_for(0.01, 7.5, 7.5).is_none());
        assert!(stepover_for(0.01, 8.0, 7.5).is_none());
    }

    /// Brute-force reference for the fillet height: the ball centred `r` from the wall over the middle
    /// of the outer dimple rests on the highest of the floor points under it, `max(z(p) + √(r² − |p − c|²))`
    /// over a fine grid of the dimple's lower cap (the cell's points only: the wall holds the ball off
    /// the rest), compared with the floor where the dimple meets the wall.
    #[test]
    fn fillet_height_matches_a_brute_force_drop_of_the_ball_against_the_wall() {
        for (r, big_r, a) in [(1.0, 7.5, 3.5), (0.25, 7.5, 3.5), (3.0, 7.5, 3.5), (0.5, 2.0, 0.7)] {
            let h = wall_fillet_height(r, big_r, a).unwrap();
            // Sphere centre at (a, 0, 0); the cap below it; the wall at x = 0.
            let floor = |x: f64, y: f64| -(big_r * big_r - (x - a).powi(2) - y * y).max(0.0).sqrt();
            let n = 2000;
            let mut centre = f64::NEG_INFINITY;
            for ix in 0..=n {
                let x = 2.0 * r * ix as f64 / n as f64;
                for iy in 0..=n {
                    let y = r * (2.0 * iy as f64 / n as f64 - 1.0);
                    let d2 = (x - r).powi(2) + y * y;
                    if d2 <= r * r {
                        centre = centre.max(floor(x, y) + (r * r - d2).sqrt());
                    }
                }
            }
            let brute = centre - floor(0.0, 0.0);
            // The grid approaches the exact rest from below (1 µm grid: within a few µm).
            assert!(brute <= h + 1e-9 && h - brute < 5e-3 * r, "r {r} R {big_r} a {a}: closed form {h}, brute {brute}");
        }
        // The default prototype's Ø2 mm rim ball: 0.633 mm of aluminium left at the wall.
        assert!((wall_fillet_height(1.0, 7.5, 3.5).unwrap() - (44.0f64.sqrt() - 6.0)).abs() < 1e-12);
        assert!(wall_fillet_height(7.5, 7.5, 3.5).is_none());
    }

    #[test]
    fn fillet_band_is_zero_for_a_point_tool_and_grows_with_the_ball() {
        assert!(wall_fillet_band(0.0, 7.5, 3.5).unwrap().abs() < 1e-15);
        // r = 3, R = 7.5, a = 3.5: 3.5 − 7.5·0.5/4.5 = 2.6667.
        assert!((wall_fillet_band(3.0, 7.5, 3.5).unwrap() - (3.5 - 7.5 * 0.5 / 4.5)).abs() < 1e-14);
        let mut last = -1.0;
        for r in [0.25, 0.5, 1.0, 2.0, 3.0] {
            let b = wall_fillet_band(r, 7.5, 3.5).unwrap();
            assert!(b > last);
            last = b;
        }
    }
}
