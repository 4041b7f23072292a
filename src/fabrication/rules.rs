//! The shop's rules and the closed forms of machining, knowing no spec (so the spec's defaults and
//! checks and the fabrication report apply the same ones): stock tool series, the scallop budget, the
//! shrinkage band, DFM limits, and the scallop and wall-fillet geometry.
//!
//! Scallop (cusp) height of a ball of radius `r` stepping `s` over a concave surface of radius `R`
//! (`r ≤ R`): `h ≈ (s²/8)(1/r − 1/R)`, the two-circle relation to second order in `s`. The exact
//! height ([`exact_scallop`]) is reported next to it so the approximation's error is visible.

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
