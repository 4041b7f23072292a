//! The surrogate front: the fitted sphere plus a polynomial height correction, fitted to whatever
//! exact front a [`super::LensSystem`] holds, with its measured distance and normal error. It is a
//! front the `f32` column filter ([`super::column`]) can trace, so a bent lens runs at the filter's
//! speed with nearly the exact front's answer.
//!
//! Why: the exact mapped front costs a Newton solve on the deformation map per ray (~3 M rays/s on
//! 2 cores) against ~110 M rays/s for a sphere in the SIMD filter, and the fitted sphere alone is far
//! from the exact front (at κT = 0.085 its height is off by up to 0.15–0.2 mm at the cell corners and
//! its normal by 0.12 rad, and `FOV_sim` moves by ~0.09°): a bent cell is toroidal, not spherical.
//! The surrogate height field is `z(X, Y) = z_sphere(X, Y) + ρ(X, Y)` in the cell's local frame, `ρ` a
//! total-degree-[`SURROGATE_DEGREE`] polynomial least-squares fitted (in a Chebyshev basis, then
//! converted to monomials) to the exact front sampled through the system's own front evaluation
//! ([`super::LensSystem::front_point`]) — so a perturbed front is fitted as it is.
//!
//! A ray meets it by the sphere's root followed by Newton on the height field (the `f64` tracer
//! iterates to 1e-13 mm, the filter takes [`FILTER_NEWTON`] steps, enough for its margin). The
//! measured geometric error ([`SurrogateBound`]) is reported; the error that matters, on `FOV_sim`, is
//! measured against the exact front on the same question by the rung chooser ([`super::ladder`]).
//! An FEM front is piecewise (Q9 elements) and has a boundary layer at the valleys (the re-entrant
//! corner where neighbouring lenses meet: at κT = 0.085 its normal turns by ~1e-2 rad within 0.2 mm of
//! the wall and ~8e-2 rad at it, sharpening as the mesh is refined) that no smooth correction follows,
//! so its geometric bound is much looser than the analytic front's, and so is its `FOV_sim` error
//! (measured: 0.000° on the analytic front, ~0.04° on the FEM front of the prototype at κT = 0.085).
//! Handing a band along the walls to the exact front removes that error but not the cost: the rays
//! meeting the band are ~20 % of the beam and cost a Newton solve each, so the run is as slow as exact.

use glam::DVec3;

/// Degree of the height-correction polynomial: on the prototype's analytic (Rivlin) front at
/// κT = 0.085 degree 10 leaves a normal error ~1e-4 rad at the cell corners and ~4e-5 rad 0.15 mm in.
pub const SURROGATE_DEGREE: usize = 10;

/// Newton steps of the `f32` filter on the height field, from the sphere's root: the correction moves
/// the hit by up to ~0.3 mm, and the steps converge quadratically (0.3 → ~5e-3 → ~1e-6 → rounding).
pub const FILTER_NEWTON: usize = 3;

/// Samples per axis of the fit (material coordinates over the cell, edges included); the error is
/// measured on a grid twice as dense (the fit's points and the midpoints between them).
const FIT_SAMPLES: usize = 49;

/// The surrogate's measured error against the exact front over the cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurrogateBound {
    /// Largest height difference (mm) at the same `(X, Y)`.
    pub max_height_error: f64,
    /// Largest angle (rad) between the surrogate's and the exact normal.
    pub max_normal_error: f64,
}

/// The fitted sphere and the height correction, in the cell's local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Surrogate {
    pub centre: DVec3,
    pub radius: f64,
    /// `u = X/scale`, `v = Y/scale`.
    pub scale: f64,
    /// Monomial coefficients `c[i][j]` of `u^i v^j` (`i + j <= D`, zero elsewhere), `(D+1)²` row-major.
    pub coeffs: Vec<f64>,
    pub bound: SurrogateBound,
    /// The same errors for the fitted sphere alone (what the correction buys).
    pub sphere_bound: SurrogateBound,
}

/// Chebyshev polynomials `T_0..=T_d` as monomial coefficient rows.
fn chebyshev_monomials(d: usize) -> Vec<Vec<f64>> {
    let mut t = vec![vec![0.0; d + 1]; d + 1];
    t[0][0] = 1.0;
    if d >= 1 {
        t[1][1] = 1.0;
    }
    for n in 2..=d {
        for k in 0..=d {
            let up = if k >= 1 { 2.0 * t[n - 1][k - 1] } else { 0.0 };
            t[n][k] = up - t[n - 2][k];
        }
    }
    t
}

/// `T_0..=T_d` at `x`.
fn chebyshev(x: f64, d: usize, out: &mut [f64]) {
    out[0] = 1.0;
    if d >= 1 {
        out[1] = x;
    }
    for n in 2..=d {
        out[n] = 2.0 * x * out[n - 1] - out[n - 2];
    }
}

impl Surrogate {
    /// Fit to the exact front `point(x, y)` (material coordinates over the cell `|x|, |y| <= w/2` →
    /// local point), around the fitted sphere `(centre, radius)`. `None` if the sphere does not cover
    /// a sampled point (no height field to correct) or the fit fails.
    pub fn fit(point: &dyn Fn(f64, f64) -> DVec3, w: f64, centre: DVec3, radius: f64) -> Option<Self> {
        let d = SURROGATE_DEGREE;
        let n = FIT_SAMPLES;
        let half = 0.5 * w;
        let grid = |i: usize| half * (2.0 * i as f64 / (n - 1) as f64 - 1.0);
        let pts: Vec<DVec3> =
            (0..n).flat_map(|i| (0..n).map(move |j| (i, j))).map(|(i, j)| point(grid(i), grid(j))).collect();
        let scale = pts.iter().map(|p| p.x.abs().max(p.y.abs())).fold(0.0, f64::max) * 1.02;
        let mut s = Self {
            centre,
            radius,
            scale,
            coeffs: vec![0.0; (d + 1) * (d + 1)],
            bound: SurrogateBound { max_height_error: 0.0, max_normal_error: 0.0 },
            sphere_bound: SurrogateBound { max_height_error: 0.0, max_normal_error: 0.0 },
        };
        let rhs = pts.iter().map(|p| Some(p.z - s.sphere_z(p.x, p.y)?)).collect::<Option<Vec<f64>>>()?;
        let terms: Vec<(usize, usize)> = (0..=d).flat_map(|i| (0..=d - i).map(move |j| (i, j))).collect();
        let (mut tu, mut tv) = (vec![0.0; d + 1], vec![0.0; d + 1]);
        let a = faer::Mat::<f64>::from_fn(pts.len(), terms.len(), |r, c| {
            let (i, j) = terms[c];
            chebyshev(pts[r].x / scale, d, &mut tu);
            chebyshev(pts[r].y / scale, d, &mut tv);
            tu[i] * tv[j]
        });
        let b = faer::Mat::<f64>::from_fn(pts.len(), 1, |r, _| rhs[r]);
        use faer::linalg::solvers::SolveLstsq;
        let sol = a.qr().solve_lstsq(&b);
        s.sphere_bound = s.measure(point, w, 2 * n - 1)?;
        let t = chebyshev_monomials(d);
        for (c, &(i, j)) in terms.iter().enumerate() {
            let k = sol[(c, 0)];
            for (a, ta) in t[i].iter().enumerate().filter(|(_, t)| **t != 0.0) {
                for (b, tb) in t[j].iter().enumerate().filter(|(_, t)| **t != 0.0) {
                    s.coeffs[a * (d + 1) + b] += k * ta * tb;
                }
            }
        }
        if !s.coeffs.iter().all(|c| c.is_finite()) {
            return None;
        }
        s.bound = s.measure(point, w, 2 * n - 1)?;
        Some(s)
    }

    /// The largest height and normal errors against `point` on an `m × m` material grid.
    pub fn measure(&self, point: &dyn Fn(f64, f64) -> DVec3, w: f64, m: usize) -> Option<SurrogateBound> {
        let half = 0.5 * w;
        let grid = |i: usize| half * (2.0 * i as f64 / (m - 1) as f64 - 1.0);
        let (mut dz, mut dn) = (0.0f64, 0.0f64);
        for i in 0..m {
            for j in 0..m {
                let (x, y) = (grid(i), grid(j));
                let p = point(x, y);
                let (z, n) = self.height_and_normal(p.x, p.y)?;
                dz = dz.max((z - p.z).abs());
                dn = dn.max(n.cross(exact_normal(point, x, y, w)).length().asin());
            }
        }
        Some(SurrogateBound { max_height_error: dz, max_normal_error: dn })
    }

    /// Height of the fitted sphere's upper cap at local `(X, Y)`; `None` off the sphere.
    fn sphere_z(&self, x: f64, y: f64) -> Option<f64> {
        let q = self.radius * self.radius - (x - self.centre.x).powi(2) - (y - self.centre.y).powi(2);
        (q > 0.0).then(|| self.centre.z + q.sqrt())
    }

    /// `ρ` and its derivatives `∂ρ/∂X`, `∂ρ/∂Y` at local `(X, Y)` (nested Horner, as the filter does).
    pub fn correction(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let d = SURROGATE_DEGREE;
        let (u, v) = (x / self.scale, y / self.scale);
        let (mut r, mut ru, mut rv) = (0.0, 0.0, 0.0);
        for i in (0..=d).rev() {
            let (mut row, mut drow) = (0.0, 0.0);
            for j in (0..=d - i).rev() {
                drow = drow * v + row;
                row = row * v + self.coeffs[i * (d + 1) + j];
            }
            ru = ru * u + r;
            r = r * u + row;
            rv = rv * u + drow;
        }
        (r, ru / self.scale, rv / self.scale)
    }

    /// The surrogate's height and unit (upward) normal at local `(X, Y)`; `None` off the sphere.
    pub fn height_and_normal(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
        let (sx, sy) = (x - self.centre.x, y - self.centre.y);
        let q = self.radius * self.radius - sx * sx - sy * sy;
        if q <= 0.0 {
            return None;
        }
        let zeta = q.sqrt();
        let (r, rx, ry) = self.correction(x, y);
        let (zx, zy) = (-sx / zeta + rx, -sy / zeta + ry);
        Some((self.centre.z + zeta + r, DVec3::new(-zx, -zy, 1.0).normalize()))
    }

    /// First crossing `λ > 1e-12` of the ray `p + λd` (local frame) with the surrogate, and the unit
    /// upward normal there: the sphere's root (entering, or leaving when `inside`), then Newton on
    /// `g(λ) = z(λ) − Z(X(λ), Y(λ))` to 1e-13 mm. `None` if the sphere is missed or Newton leaves the cap.
    pub fn hit(&self, p: DVec3, d: DVec3, inside: bool) -> Option<(f64, DVec3)> {
        let o = p - self.centre;
        let b = o.dot(d);
        let disc = b * b - (o.length_squared() - self.radius * self.radius);
        if disc < 0.0 {
            return None;
        }
        let mut t = if inside { -b + disc.sqrt() } else { -b - disc.sqrt() };
        for _ in 0..30 {
            let s = o + t * d;
            let q = self.radius * self.radius - s.x * s.x - s.y * s.y;
            if q <= 0.0 {
                return None;
            }
            let zeta = q.sqrt();
            let (r, rx, ry) = self.correction(s.x + self.centre.x, s.y + self.centre.y);
            let (zx, zy) = (rx - s.x / zeta, ry - s.y / zeta);
            let g = s.z - zeta - r;
            let gp = d.z - zx * d.x - zy * d.y;
            if gp.abs() < 1e-12 {
                return None;
            }
            let step = g / gp;
            t -= step;
            if step.abs() < 1e-13 * (1.0 + t.abs()) {
                let s = o + t * d;
                let (_, n) = self.height_and_normal(s.x + self.centre.x, s.y + self.centre.y)?;
                return (t > 1e-12).then_some((t, n));
            }
        }
        None
    }
}

/// Unit upward normal of the exact front at material `(x, y)`, by central differences of `point`
/// (step `1e-5 w`: truncation ~1e-10, rounding ~1e-11 relative), one-sided (second order) at the edge.
pub fn exact_normal(point: &dyn Fn(f64, f64) -> DVec3, x: f64, y: f64, w: f64) -> DVec3 {
    let h = 1e-5 * w;
    let half = 0.5 * w;
    // Tangent along one material axis: central differences inside, the second-order one-sided
    // formula at the cell edge (the exact front is not defined beyond its cell).
    let tangent = |c: f64, at: &dyn Fn(f64) -> DVec3| {
        if c + h > half {
            (3.0 * at(c) - 4.0 * at(c - h) + at(c - 2.0 * h)) / (2.0 * h)
        } else if c - h < -half {
            (-3.0 * at(c) + 4.0 * at(c + h) - at(c + 2.0 * h)) / (2.0 * h)
        } else {
            (at(c + h) - at(c - h)) / (2.0 * h)
        }
    };
    let su = tangent(x, &|c| point(c, y));
    let sv = tangent(y, &|c| point(x, c));
    let n = su.cross(sv).normalize();
    if n.z < 0.0 {
        -n
    } else {
        n
    }
}
