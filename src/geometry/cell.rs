//! One lens cell of the array: the closed forms every other module builds on.
//!
//! Frame (used crate-wide): base plane `z = 0`, lens axis through the cell centre, apex at `z = T`,
//! the cell is the square `|x|, |y| <= w/2`. The front face is the sphere of radius `R` whose apex is at
//! `z = T`, clipped to the cell; equal neighbouring spheres meet exactly in the bisector planes.

/// Pitch, sphere radius and thickness of one cell, in mm. Constructed only from a validated spec (or
/// with [`LensCell::new`], which enforces the same invariants), so `R > w/√2` and `T > sag(corner)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensCell {
    pitch: f64,
    radius: f64,
    thickness: f64,
}

/// Why a [`LensCell`] cannot exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    #[error(
        "pitch, lens radius and thickness must be finite and positive (got w = {pitch}, R = {radius}, T = {thickness})"
    )]
    NonPositive { pitch: f64, radius: f64, thickness: f64 },
    #[error("lens radius {radius} mm is not larger than the cell half-diagonal {half_diagonal} mm")]
    RadiusTooSmall { radius: f64, half_diagonal: f64 },
    #[error("thickness {thickness} mm is not larger than the corner sag {corner_sag} mm")]
    ThicknessTooSmall { thickness: f64, corner_sag: f64 },
}

impl LensCell {
    pub fn new(pitch: f64, radius: f64, thickness: f64) -> Result<Self, CellError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(pitch) && ok(radius) && ok(thickness)) {
            return Err(CellError::NonPositive { pitch, radius, thickness });
        }
        let half_diagonal = pitch * std::f64::consts::FRAC_1_SQRT_2;
        if radius <= half_diagonal {
            return Err(CellError::RadiusTooSmall { radius, half_diagonal });
        }
        let cell = Self { pitch, radius, thickness };
        let corner_sag = cell.sag(half_diagonal);
        if thickness <= corner_sag {
            return Err(CellError::ThicknessTooSmall { thickness, corner_sag });
        }
        Ok(cell)
    }
    /// Lens pitch `w` (mm).
    pub fn pitch(&self) -> f64 {
        self.pitch
    }
    /// Front-sphere radius `R` (mm).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Apex height above the base `T` (mm).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }
    /// Half of the cell diagonal, `w/√2`: the farthest point of the cell from its axis.
    pub fn half_diagonal(&self) -> f64 {
        self.pitch * std::f64::consts::FRAC_1_SQRT_2
    }
    /// Height of the sphere centre above the base, `T − R` (may be negative).
    pub fn centre_z(&self) -> f64 {
        self.thickness - self.radius
    }
    /// Sag at distance `rho` from the axis: `R − √(R² − ρ²)`, written as `ρ²/(R + √(R² − ρ²))` so it
    /// keeps full relative precision near the axis.
    pub fn sag(&self, rho: f64) -> f64 {
        let r = self.radius;
        rho * rho / (r + (r * r - rho * rho).sqrt())
    }
    /// Height of the front surface above the base at `(x, y)` in the cell frame.
    pub fn front_z(&self, x: f64, y: f64) -> f64 {
        self.thickness - self.sag((x * x + y * y).sqrt())
    }
}

impl LensCell {
    /// Volume of one cast cell (mm³): `w²(T − R) + ∬ √(R² − x² − y²) dx dy` over the square cell.
    ///
    /// The inner integral is closed form, `½[y√(c² − y²) + c² asin(y/c)]` with `c² = R² − x²`; the
    /// outer one is analytic on `[0, w/2]` (the nearest singularity, `x = √(R² − w²/4)`, lies outside
    /// it because `R > w/√2`), so Gauss–Legendre converges geometrically: 64 nodes give full double
    /// precision (checked against 128 nodes in the tests).
    pub fn volume(&self) -> f64 {
        self.volume_gauss(64)
    }

    /// [`LensCell::volume`] with an explicit number of Gauss–Legendre nodes (accuracy parameter).
    pub fn volume_gauss(&self, nodes: usize) -> f64 {
        let (r, a) = (self.radius, self.pitch / 2.0);
        let inner = |x: f64| {
            let c2 = r * r - x * x;
            let c = c2.sqrt();
            0.5 * (a * (c2 - a * a).sqrt() + c2 * (a / c).asin())
        };
        // ∬ over the square = 4 ∫₀ᵃ inner(x) dx.
        let quarter: f64 =
            gauss_legendre(nodes).iter().map(|&(t, wt)| wt * inner(0.5 * a * (t + 1.0))).sum::<f64>() * 0.5 * a;
        self.pitch * self.pitch * (self.thickness - self.radius) + 4.0 * quarter
    }

    /// Grid divisions per cell side whose flat triangles stay within `max_deviation` of the sphere,
    /// from the chord estimate `δ ≈ ρ_c²/(2R)` with the circumradius `ρ_c` of the worst (corner) triangle.
    /// The tessellator starts here and refines until the *measured* deviation meets the bound.
    pub fn estimated_divisions(&self, max_deviation: f64) -> u32 {
        let r = self.radius;
        let a = self.pitch / 2.0;
        // Meridian arc length of the half-cell and the corner stretch of the surface.
        let arc = r * (a / r).asin();
        let rho = (2.0f64).sqrt() * a;
        let slope = rho / (r * r - rho * rho).sqrt();
        let stretch = (1.0 + slope * slope).sqrt().min(4.0);
        // Right triangle legs h: circumradius h/√2 stretched; δ = ρ_c²/(2R) → h.
        let h = (4.0 * r * max_deviation).sqrt() / stretch.sqrt();
        ((2.0 * arc / h).ceil() as u32).clamp(2, 1 << 14)
    }

    /// Triangles of one cell's front patch at `max_deviation` (for memory limits before building).
    pub fn triangles_per_cell(&self, max_deviation: f64) -> u64 {
        let n = self.estimated_divisions(max_deviation) as u64;
        2 * n * n
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on the Legendre recurrence; no crate offers
/// these without pulling a whole numerics stack).
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p0 = 1.0;
                p1 = x;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> LensCell {
        LensCell::new(7.0, 7.5, 23.0).unwrap()
    }

    #[test]
    fn sag_matches_the_textbook_form_and_is_exact_at_the_rim() {
        let c = paper();
        for rho in [0.0, 1e-6, 0.5, 3.5, c.half_diagonal()] {
            let textbook = 7.5 - (7.5f64 * 7.5 - rho * rho).sqrt();
            assert!((c.sag(rho) - textbook).abs() < 1e-13, "rho {rho}");
        }
        // Near the axis the stable form keeps relative precision: sag ≈ ρ²/2R.
        let rho = 1e-7;
        assert!((c.sag(rho) / (rho * rho / 15.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in [1usize, 2, 5, 16, 64] {
            let q = gauss_legendre(n);
            let total: f64 = q.iter().map(|p| p.1).sum();
            assert!((total - 2.0).abs() < 1e-13, "weights sum n={n}");
            // Degree 2n-1 is integrated exactly: ∫ x^(2n-2) = 2/(2n-1).
            let d = 2 * n - 2;
            let v: f64 = q.iter().map(|&(x, w)| w * x.powi(d as i32)).sum();
            assert!((v - 2.0 / (d as f64 + 1.0)).abs() < 1e-12, "n={n}");
        }
    }

    /// Independent reference: composite Simpson on the 2-D height field (no closed-form inner step),
    /// converging at O(h⁴) towards the quadrature value over a sweep of resolutions.
    #[test]
    fn cell_volume_agrees_with_2d_simpson_over_a_sweep() {
        for cell in [paper(), LensCell::new(2.0, 1.6, 3.0).unwrap(), LensCell::new(7.0, 20.0, 10.0).unwrap()] {
            let exact = cell.volume();
            let a = cell.pitch() / 2.0;
            let mut prev_err = f64::INFINITY;
            for m in [8usize, 16, 32, 64, 128, 256] {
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
                    for j in 0..=m {
                        s += wt(i) * wt(j) * cell.front_z(-a + i as f64 * h, -a + j as f64 * h);
                    }
                }
                let v = s * h * h / 9.0;
                let err = (v - exact).abs() / exact;
                assert!(err < prev_err * 0.2 || err < 1e-13, "simpson m={m} err {err} prev {prev_err}");
                prev_err = err;
            }
            assert!(prev_err < 1e-9, "final simpson error {prev_err}");
            assert!((cell.volume_gauss(128) - exact).abs() / exact < 1e-15);
        }
        // The independently published figure (notes: numerical integration, OpenCASCADE agrees).
        assert!((paper().volume() - 1098.77).abs() < 0.005);
    }

    #[test]
    fn invalid_cells_are_rejected_with_values() {
        assert!(matches!(LensCell::new(7.0, 4.9, 23.0), Err(CellError::RadiusTooSmall { .. })));
        assert!(matches!(LensCell::new(7.0, 7.5, 1.0), Err(CellError::ThicknessTooSmall { .. })));
        assert!(matches!(LensCell::new(f64::NAN, 7.5, 23.0), Err(CellError::NonPositive { .. })));
    }
}
