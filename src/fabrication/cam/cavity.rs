//! The mold cavity as a machining target, exactly: the nominal floor height and the exact drop-cutter
//! of a ball against it, with no tessellation.
//!
//! The floor in the pocket is the dimple field (mold frame, [`crate::geometry::array::mold_field`]):
//! in cell `(i, j)` the lower cap of a sphere of radius `R` about `C_ij`. Its features are the
//! spherical faces, the ridge arcs where neighbouring spheres meet (circles of radius
//! `a = √(R² − w²/4)` in the grid planes) and the grid corners where four meet. A ball of radius `r`
//! dropped at `(x, y)` comes to rest at the highest of the heights at which it first touches each
//! feature (the classic drop-cutter, as OpenCAMLib does it per triangle, here per exact feature):
//! - a face: the ball inside the sphere, its centre on the offset sphere `|P − C| = R − r`; valid
//!   when the contact point `C + R/(R − r)·(P − C)` lies in the cell;
//! - a ridge arc in the plane `x = x_i`: the ball cuts that plane in a disc of radius
//!   `r' = √(r² − dx²)`, which rests inside the arc's circle, its centre `a − r'` from the circle's
//!   centre; valid when the contact point is between the arc's ends;
//! - a corner: `z = z_corner + √(r² − d²)`.
//!
//! The pocket walls are not features: every ball path stays at least `r` from them.

use glam::DVec2;

use crate::geometry::array::{mold_field, mold_levels, trim_outline, Field};
use crate::geometry::design::Design;

/// Which feature holds the ball up ([`Cavity::ball_centre`]); paths use it to find the stretches where
/// the centre runs on one offset sphere, which G-code can state as an exact arc.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// The spherical face of cell `(i, j)`.
    Face(u32, u32),
    /// A ridge arc between two cells.
    Ridge,
    /// A grid corner.
    Corner,
}

/// The dimple field and the pocket around it (mold frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cavity {
    pub field: Field,
    /// Pocket size in x and y; the pocket spans `[0, pocket.x] × [0, pocket.y]`.
    pub pocket: DVec2,
    /// Block top (the pocket rim).
    pub top_z: f64,
    /// The lenses' cells (`[lo, hi]`, [`crate::geometry::array::trim_outline`]): the floor the optics
    /// sees; the trim rings around it are cut off the casting.
    pub lenses: [DVec2; 2],
}

impl Cavity {
    pub fn new(design: &Design) -> Self {
        let lv = mold_levels(design);
        Self {
            field: mold_field(design),
            pocket: DVec2::from(lv.pocket),
            top_z: lv.top_z,
            lenses: trim_outline(design),
        }
    }

    /// Whether `(x, y)` lies over a lens's cell (the trim outline, edges included).
    pub fn under_lens(&self, p: DVec2) -> bool {
        let [lo, hi] = self.lenses;
        p.cmpge(lo).all() && p.cmple(hi).all()
    }

    /// The cell whose column holds `(x, y)`, clamped to the field.
    fn cell(&self, x: f64, y: f64) -> (i64, i64) {
        let f = &self.field;
        // Clamped first, then truncated: the floor of a non-negative value (`f64::floor` is a library
        // call on the baseline x86-64, and this runs for every drop-cutter sample and node).
        let i = ((x - f.origin.x) / f.pitch).clamp(0.0, f.cols as f64 - 1.0) as i64;
        let j = ((y - f.origin.y) / f.pitch).clamp(0.0, f.rows as f64 - 1.0) as i64;
        (i, j)
    }

    /// Nominal floor height at `(x, y)` in the pocket: the cap of the cell that holds the point.
    pub fn floor_z(&self, x: f64, y: f64) -> f64 {
        let (i, j) = self.cell(x, y);
        self.field.z(i as u32, j as u32, x, y)
    }

    /// The highest floor point in the pocket (the grid corners).
    pub fn floor_top(&self) -> f64 {
        self.field.corner_z()
    }

    /// Exact drop-cutter: the height of the centre of a ball of radius `r` (`0 < r < R`) resting on
    /// the floor at `(x, y)`, and the feature it rests on.
    pub fn ball_centre(&self, x: f64, y: f64, r: f64) -> (f64, Contact) {
        let f = &self.field;
        let (big_r, w, cz) = (f.radius, f.pitch, f.centre_z);
        let (ci, cj) = self.cell(x, y);
        let in_range = |i: i64, n: u32| i >= 0 && i < n as i64;
        let mut best = (f64::NEG_INFINITY, Contact::Corner);
        let mut take = |z: f64, c: Contact| {
            if z > best.0 {
                best = (z, c);
            }
        };
        // Every contact lies within r of (x, y) and r < w, so the 3x3 cells around hold every feature.
        debug_assert!(r > 0.0 && r < big_r.min(w), "ball radius {r} must be below R and the pitch");
        let rho = big_r - r;
        let k = big_r / rho;
        for j in cj - 1..=cj + 1 {
            for i in ci - 1..=ci + 1 {
                if !(in_range(i, f.cols) && in_range(j, f.rows)) {
                    continue;
                }
                let c = f.centre(i as u32, j as u32);
                let d2 = (x - c.x).powi(2) + (y - c.y).powi(2);
                if d2 > rho * rho {
                    continue;
                }
                let (px, py) = (c.x + k * (x - c.x), c.y + k * (y - c.y));
                let (x0, y0) = (f.x(i as u32), f.y(j as u32));
                if px >= x0 && px <= x0 + w && py >= y0 && py <= y0 + w {
                    take(cz - (rho * rho - d2).sqrt(), Contact::Face(i as u32, j as u32));
                }
            }
        }
        // Ridge arcs: in the planes x = x_i (between cells i−1 and i) and y = y_j, interior lines only.
        let a = (big_r * big_r - 0.25 * w * w).sqrt();
        let mut ridge = |across: f64, along: f64, n_along: u32, origin_along: f64| {
            let rp2 = r * r - across * across;
            if rp2 <= 0.0 {
                return;
            }
            let rp = rp2.sqrt();
            let t = (along - origin_along) / w;
            let jc = t as i64 - i64::from(t < (t as i64) as f64);
            for j in jc - 1..=jc + 1 {
                if !in_range(j, n_along) {
                    continue;
                }
                let lo = origin_along + j as f64 * w;
                let q = lo + 0.5 * w;
                let d = along - q;
                let g = (a - rp).powi(2) - d * d;
                if g < 0.0 {
                    continue;
                }
                let contact = q + a / (a - rp) * d;
                if contact >= lo && contact <= lo + w {
                    take(cz - g.sqrt(), Contact::Ridge);
                }
            }
        };
        for i in ci..=ci + 1 {
            if i >= 1 && i < f.cols as i64 {
                ridge(x - f.x(i as u32), y, f.rows, f.origin.y);
            }
        }
        for j in cj..=cj + 1 {
            if j >= 1 && j < f.rows as i64 {
                ridge(y - f.y(j as u32), x, f.cols, f.origin.x);
            }
        }
        // Corners (including those on the walls, which a ball at least r from the walls touches at most
        // tangentially).
        let zc = f.corner_z();
        for j in cj..=cj + 1 {
            for i in ci..=ci + 1 {
                let d2 = (x - f.x(i as u32)).powi(2) + (y - f.y(j as u32)).powi(2);
                if d2 < r * r {
                    take(zc + (r * r - d2).sqrt(), Contact::Corner);
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;

    fn cavity(toml: &str) -> Cavity {
        Cavity::new(&Spec::from_toml(toml).unwrap().design())
    }

    /// Brute-force reference, independent of the feature analysis: the ball rests on the highest of
    /// the floor points under it, `max(z_floor(p) + √(r² − |p − (x, y)|²))` over a fine grid of floor
    /// points aligned with the cells (so the ridges, where the floor has a kink, are sampled exactly);
    /// it approaches the exact value from below as the grid refines.
    fn brute(c: &Cavity, x: f64, y: f64, r: f64, per_pitch: usize) -> f64 {
        let h = c.field.pitch / per_pitch as f64;
        let (i0, i1) = (((x - r) / h).floor() as i64, ((x + r) / h).ceil() as i64);
        let (j0, j1) = (((y - r) / h).floor() as i64, ((y + r) / h).ceil() as i64);
        let mut best = f64::NEG_INFINITY;
        for a in i0..=i1 {
            for b in j0..=j1 {
                let (px, py) = (a as f64 * h, b as f64 * h);
                let d2 = (px - x).powi(2) + (py - y).powi(2);
                if d2 > r * r || px < 0.0 || py < 0.0 || px > c.pocket.x || py > c.pocket.y {
                    continue;
                }
                // At a ridge both neighbouring caps meet: take the cell on either side, the lower.
                let z = c.floor_z(px, py).min(c.floor_z(px - 1e-12, py)).min(c.floor_z(px, py - 1e-12));
                best = best.max(z + (r * r - d2).sqrt());
            }
        }
        best
    }

    #[test]
    fn drop_cutter_matches_brute_force_on_faces_ridges_and_corners() {
        let c = cavity("[array]\nrows = 4\ncols = 5\npitch = 7.0\nlens_radius = 7.5\nthickness = 23.0\n");
        let mut kinds = [0usize; 3];
        for r in [1.0, 3.0] {
            for k in 0..200 {
                // A deterministic scatter over the interior (at least r from the walls).
                let (u, v) = ((k as f64 * 0.618_034).fract(), (k as f64 * 0.414_214).fract());
                let x = r + u * (c.pocket.x - 2.0 * r);
                let y = r + v * (c.pocket.y - 2.0 * r);
                let (z, contact) = c.ball_centre(x, y, r);
                kinds[match contact {
                    Contact::Face(..) => 0,
                    Contact::Ridge => 1,
                    Contact::Corner => 2,
                }] += 1;
                let b = brute(&c, x, y, r, 700);
                // Brute force is a lower bound; with the ridges on the grid (step 10 µm) it is within a
                // fraction of a micrometre (second order in the step where the contact is smooth, first
                // order only at the corners, which lie on the grid too).
                assert!(b <= z + 1e-9, "({x}, {y}) r {r}: brute {b} above exact {z}");
                assert!(z - b < 5e-5, "({x}, {y}) r {r}: exact {z} brute {b} ({contact:?})");
            }
        }
        assert!(kinds.iter().all(|&n| n > 10), "every kind of contact was exercised: {kinds:?}");
    }

    #[test]
    fn ball_at_a_dimple_bottom_rests_on_the_offset_sphere() {
        let c = cavity("[array]\nrows = 3\ncols = 3\npitch = 7.0\nlens_radius = 7.5\nthickness = 23.0\n");
        let centre = c.field.centre(1, 1);
        let (z, contact) = c.ball_centre(centre.x, centre.y, 2.0);
        assert_eq!(contact, Contact::Face(1, 1));
        // Tip at the dimple bottom: centre r above it.
        assert!((z - 2.0 - (c.field.centre_z - c.field.radius)).abs() < 1e-12);
    }
}
