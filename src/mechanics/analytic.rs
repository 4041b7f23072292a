//! The ideal incompressible model (paper section 5 and appendix B) and Rivlin's exact flexure map.
//!
//! An incompressible slab whose base is bonded to an inextensible sheet bent to curvature `κ` maps,
//! exactly, onto an annular sector (Rivlin's flexure): material line `x = const` goes to the radial line
//! `θ = κx` through the centre of curvature and the fibre at height `z` to the circle of radius
//! `r(z) = (1/κ)√(1 + 2κz)` (area conservation of every strip `0..z`). The paper's eq 7 is its apex:
//! `κT' = √(1 + 2κT) − 1`. The lens front surface is carried through the same map, and appendix B
//! approximates the deformed front by a circle with chord `a' = a·L'/L` and height `b' = b·T'/T`
//! (eq 13); both are reported so the FEM can measure how good they are.
//!
//! Everything is written in forms that keep full relative precision down to `κ = 0` (where the map is
//! the identity), because the tracer evaluates it at tiny curvatures and the printed forms divide
//! `0/0` there.

use glam::{DMat2, DVec2};
use std::sync::Arc;

use super::{check_kappa_t, DeformationModel, DeformedCell, MechanicsError, Neighbours, PlaneMap};
use crate::geometry::cell::LensCell;

/// `sin(u)/u`, exact to rounding for every `u` (the Taylor branch below 1e-4 covers the `0/0` at the
/// origin). The crate's one copy: the flexure map, the FEM base arc and the tracer's bent frames use it.
#[inline]
pub fn sinc(u: f64) -> f64 {
    if u.abs() < 1e-4 {
        let u2 = u * u;
        1.0 - u2 / 6.0 * (1.0 - u2 / 20.0)
    } else {
        u.sin() / u
    }
}

/// `(√(1 + 2κz) − 1)/κ`, the deformed height of the fibre at undeformed height `z`, written as
/// `2z/(√(1 + 2κz) + 1)`, which has no cancellation and is `z` at `κ = 0`. Past the fold
/// (`1 + 2κz < 0`, only reachable for `κ < 0`) it is clamped to the fold height `−1/κ` instead of NaN.
pub fn flexure_height(kappa: f64, z: f64) -> f64 {
    let q = (1.0 + 2.0 * kappa * z).max(0.0).sqrt();
    2.0 * z / (q + 1.0)
}

/// Ideal incompressible deformed thickness `T'` (eq 7) for base curvature `κ`.
pub fn t_prime(thickness: f64, kappa: f64) -> f64 {
    flexure_height(kappa, thickness)
}

/// Outer-to-base arc-length ratio `L'/L = 1 + κT' = √(1 + 2κT)` (eqs 6 and 7).
pub fn length_ratio(thickness: f64, kappa: f64) -> f64 {
    (1.0 + 2.0 * kappa * thickness).max(0.0).sqrt()
}

/// Appendix B's deformed front radius (eq 13): the circle through the deformed chord `2a'` with height
/// `b'`, `a' = a·L'/L`, `b' = b·T'/T`, `a = w/2`, `b` the undeformed sag at `a`.
pub fn r_prime_appendix_b(cell: &LensCell, kappa: f64) -> f64 {
    let t = cell.thickness();
    let a = 0.5 * cell.pitch();
    let b = cell.sag(a);
    let a1 = a * length_ratio(t, kappa);
    let b1 = b * t_prime(t, kappa) / t;
    (a1 * a1 + b1 * b1) / (2.0 * b1)
}

/// Rivlin's flexure of the half-plane `z >= 0` bonded at `z = 0` to an arc of curvature `κ`, in the
/// module frame: `(x, z) ↦ o + r(z)(sin κx, cos κx)` with `o = (0, −1/κ)`. Incompressible (`det F = 1`)
/// wherever `1 + 2κz > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RivlinFlexure {
    pub kappa: f64,
}

impl PlaneMap for RivlinFlexure {
    fn map(&self, p: DVec2) -> DVec2 {
        let k = self.kappa;
        let theta = k * p.x;
        let s = flexure_height(k, p.y);
        // X = sin(θ)/κ + s·sin θ,  Z = (cos θ − 1)/κ + s·cos θ, with the 1/κ terms through sinc so the
        // map is exact at κ = 0: sin(θ)/κ = x·sinc(θ), (1 − cos θ)/κ = x·sin(θ/2)·sinc(θ/2).
        let (sin, cos) = theta.sin_cos();
        let half = 0.5 * theta;
        DVec2::new(p.x * sinc(theta) + s * sin, -p.x * half.sin() * sinc(half) + s * cos)
    }

    fn gradient(&self, p: DVec2) -> DMat2 {
        let k = self.kappa;
        let (sin, cos) = (k * p.x).sin_cos();
        let q = (1.0 + 2.0 * k * p.y).max(0.0).sqrt(); // κ·r(z) = 1 + κs
                                                       // ∂/∂x: radius κr times the unit tangent; ∂/∂z: dr/dz = 1/q along the radial direction.
        let inv_q = if q > 0.0 { 1.0 / q } else { f64::MAX };
        DMat2::from_cols(DVec2::new(q * cos, -q * sin), DVec2::new(sin * inv_q, cos * inv_q))
    }
}

/// The ideal incompressible model: Rivlin's flexure for the field, eq 7 for `T'`, eq 13 for `R'`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Analytic;

impl DeformationModel for Analytic {
    fn name(&self) -> &'static str {
        "analytic"
    }

    fn deform(&self, cell: &LensCell, kappa: f64) -> Result<DeformedCell, MechanicsError> {
        check_kappa_t(kappa * cell.thickness())?;
        let t_prime = t_prime(cell.thickness(), kappa);
        Ok(DeformedCell {
            kappa,
            t_prime,
            r_prime: r_prime_appendix_b(cell, kappa),
            apex: DVec2::new(0.0, t_prime),
            map: Arc::new(RivlinFlexure { kappa }),
            neighbours: Neighbours::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_cell() -> LensCell {
        LensCell::new(7.0, 7.5, 23.0).unwrap()
    }

    #[test]
    fn thickness_ratio_matches_the_printed_values() {
        // t/T = (√(1+2κT) − 1)/(κT), from the issue: 0.96077 at +0.085, 1.04655 at −0.085.
        for (kt, expect) in [(0.085, 0.96077), (-0.085, 1.04655)] {
            let got = t_prime(1.0, kt);
            assert!((got - expect).abs() < 5e-6, "κT = {kt}: {got}");
            let printed = ((1.0 + 2.0 * kt).sqrt() - 1.0) / kt;
            assert!((got - printed).abs() < 1e-14);
        }
    }

    #[test]
    fn stable_forms_follow_the_series_near_zero() {
        // (√(1+2x) − 1)/x = 1 − x/2 + x²/2 − 5x³/8 + …; the printed form loses ~|log10 x| digits.
        for x in [1e-3, 1e-6, 1e-9, 1e-12, 0.0, -1e-9, -1e-4] {
            let series = 1.0 - x / 2.0 + x * x / 2.0 - 5.0 * x * x * x / 8.0;
            assert!((t_prime(1.0, x) - series).abs() < 1e-12 * (1.0 + x.abs()), "x = {x}");
        }
        for u in [0.0f64, 1e-8, 9.9e-5, 1.01e-4, 0.3] {
            let exact = if u == 0.0 { 1.0 } else { u.sin() / u };
            assert!((sinc(u) - exact).abs() < 4e-16, "u = {u}");
        }
    }

    #[test]
    fn flexure_is_incompressible_and_keeps_base_arc_length() {
        let cell = paper_cell();
        for kt in [0.085, 1e-9, 0.0, -0.085, -0.45] {
            let k = kt / cell.thickness();
            let m = RivlinFlexure { kappa: k };
            for &(x, z) in &[(0.0, 0.0), (3.5, 0.0), (-3.5, 11.0), (2.0, 23.0)] {
                let f = m.gradient(DVec2::new(x, z));
                assert!((f.determinant() - 1.0).abs() < 1e-13, "κT {kt} at ({x},{z})");
            }
            // base point stays on the arc at arc length x: |p − o| = 1/κ and angle κx
            if k != 0.0 {
                let o = DVec2::new(0.0, -1.0 / k);
                let p = m.map(DVec2::new(3.5, 0.0));
                assert!(((p - o).length() - 1.0 / k.abs()).abs() < 1e-9 / k.abs());
            } else {
                assert_eq!(m.map(DVec2::new(3.5, 7.0)), DVec2::new(3.5, 7.0));
            }
        }
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_map() {
        let m = RivlinFlexure { kappa: 0.085 / 23.0 };
        let p = DVec2::new(2.7, 15.0);
        let f = m.gradient(p);
        let h = 1e-5;
        let dx = (m.map(p + DVec2::X * h) - m.map(p - DVec2::X * h)) / (2.0 * h);
        let dz = (m.map(p + DVec2::Y * h) - m.map(p - DVec2::Y * h)) / (2.0 * h);
        assert!((dx - f.x_axis).length() < 1e-9 && (dz - f.y_axis).length() < 1e-9);
    }

    #[test]
    fn appendix_b_radius_reduces_to_r_when_flat_and_grows_when_convex() {
        let cell = paper_cell();
        assert!((r_prime_appendix_b(&cell, 0.0) - 7.5).abs() < 1e-12);
        let r = Analytic.deform(&cell, 0.085 / 23.0).unwrap();
        // hand evaluation of eq 13: a = 3.5, b = 7.5 − √(7.5² − 3.5²) = 0.866808…, L'/L = √1.17,
        // T'/T = 0.960769…, R' = (1.17a² + 0.923077…b²)/(2·0.960769…b)
        let b = 7.5 - (7.5f64 * 7.5 - 3.5 * 3.5).sqrt();
        let tt = 2.0 / (1.17f64.sqrt() + 1.0);
        let expect = (1.17 * 3.5 * 3.5 + tt * tt * b * b) / (2.0 * tt * b);
        assert!((r.r_prime - expect).abs() < 1e-12);
        assert!(r.r_prime > cell.radius(), "{}", r.r_prime);
        assert_eq!(r.apex, DVec2::new(0.0, r.t_prime));
    }

    #[test]
    fn curvature_beyond_the_fold_is_an_error_not_nan() {
        let cell = paper_cell();
        for kt in [-0.5, -0.7, f64::NAN, f64::INFINITY] {
            assert!(Analytic.deform(&cell, kt / 23.0).is_err(), "κT = {kt}");
        }
        assert!(Analytic.deform(&cell, -0.4999 / 23.0).is_ok());
    }
}
