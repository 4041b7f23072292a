//! Independent 1-D reference: the compressible flat slab bent with an inextensible base.
//!
//! A flat slab of thickness `T` bonded at `Z = 0` to a sheet bent to curvature `κ` deforms, by the
//! rotational symmetry of the problem, with material lines `X = const` going to radial lines `θ = κX`
//! and each fibre `Z` to a circle of radius `1/κ + s(Z)`. The principal stretches are `λ_r = s'` and
//! `λ_θ = 1 + κs` (with `λ₃ = 1`), so the energy per unit base length is `∫₀ᵀ W(s', 1 + κs) dZ` and its
//! Euler–Lagrange equation is the ODE `d/dZ W_r = κ W_θ`, with `s(0) = 0` and a traction-free top
//! `W_r(T) = 0`. Solved here by shooting on `s'(0)` with classical RK4; the step count is the accuracy
//! parameter (the test measures the error against step doubling).
//!
//! This shares nothing with the FEM but the constitutive law (written again here in principal
//! stretches), which is exactly what makes it a check of the FEM at `ν = 0.49`, where Rivlin's
//! incompressible closed form no longer applies. In the limit `ν → 0.5` it must reproduce Rivlin.

use super::material::NeoHookean;
use super::MechanicsError;

/// Energy derivatives of `W(a, b)` for principal stretches `a = λ_r`, `b = λ_θ`, `λ₃ = 1`:
/// `(W_a, W_b, W_aa, W_ab)`, from `W = μ/2 (J^(−2/3)(a² + b² + 1) − 3) + K/2 (J − 1)²`, `J = ab`.
fn derivatives(m: &NeoHookean, a: f64, b: f64) -> (f64, f64, f64, f64) {
    let (mu, k) = (m.mu(), m.bulk());
    let j = a * b;
    let i1 = a * a + b * b + 1.0;
    let g = j.powf(-2.0 / 3.0);
    let wa = mu * g * (a - i1 / (3.0 * a)) + k * (j - 1.0) * b;
    let wb = mu * g * (b - i1 / (3.0 * b)) + k * (j - 1.0) * a;
    let waa = mu * g * (-1.0 / 3.0 + 5.0 * i1 / (9.0 * a * a)) + k * b * b;
    let wab = mu * g * (-2.0 * a / (3.0 * b) + 2.0 * i1 / (9.0 * a * b) - 2.0 * b / (3.0 * a)) + k * (2.0 * j - 1.0);
    (wa, wb, waa, wab)
}

/// The solved slab: `s(Z)` and `s'(Z)` on a uniform grid.
#[derive(Debug, Clone)]
pub struct SlabProfile {
    thickness: f64,
    s: Vec<f64>,
    ds: Vec<f64>,
}

impl SlabProfile {
    /// Deformed thickness `T' = s(T)`.
    pub fn t_prime(&self) -> f64 {
        *self.s.last().expect("grid has at least two points")
    }

    /// Deformed height `s(Z)` of the fibre at undeformed height `Z` (cubic Hermite between grid points,
    /// as accurate as the RK4 grid itself).
    pub fn height(&self, z: f64) -> f64 {
        let n = self.s.len() - 1;
        let h = self.thickness / n as f64;
        let t = (z / h).clamp(0.0, n as f64);
        let i = (t.floor() as usize).min(n - 1);
        let u = t - i as f64;
        let (h00, h10, h01, h11) = (
            2.0 * u.powi(3) - 3.0 * u * u + 1.0,
            u.powi(3) - 2.0 * u * u + u,
            -2.0 * u.powi(3) + 3.0 * u * u,
            u.powi(3) - u * u,
        );
        h00 * self.s[i] + h10 * h * self.ds[i] + h01 * self.s[i + 1] + h11 * h * self.ds[i + 1]
    }

    /// Radial stretch at the base `s'(0)`.
    pub fn base_stretch(&self) -> f64 {
        self.ds[0]
    }
}

/// Solve the slab of thickness `thickness` at curvature `kappa` with `steps` RK4 steps.
pub fn solve_slab(m: &NeoHookean, thickness: f64, kappa: f64, steps: usize) -> Result<SlabProfile, MechanicsError> {
    super::check_kappa_t(kappa * thickness)?;
    let steps = steps.max(8);
    let h = thickness / steps as f64;
    let integrate = |lam0: f64, keep: bool| -> Option<(f64, SlabProfile)> {
        let rhs = |s: f64, ds: f64| -> Option<f64> {
            let b = 1.0 + kappa * s;
            if !(ds > 0.0 && b > 0.0) {
                return None;
            }
            let (_, wb, waa, wab) = derivatives(m, ds, b);
            Some(kappa * (wb - wab * ds) / waa)
        };
        let (mut s, mut ds) = (0.0f64, lam0);
        let mut prof = SlabProfile { thickness, s: Vec::new(), ds: Vec::new() };
        if keep {
            prof.s.push(s);
            prof.ds.push(ds);
        }
        for _ in 0..steps {
            let k1 = rhs(s, ds)?;
            let k2 = rhs(s + 0.5 * h * ds, ds + 0.5 * h * k1)?;
            let k3 = rhs(s + 0.5 * h * (ds + 0.5 * h * k1), ds + 0.5 * h * k2)?;
            let k4 = rhs(s + h * (ds + 0.5 * h * k2), ds + h * k3)?;
            s += h * (ds + h / 6.0 * (k1 + k2 + k3));
            ds += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            if keep {
                prof.s.push(s);
                prof.ds.push(ds);
            }
        }
        let b = 1.0 + kappa * s;
        if !(ds > 0.0 && b > 0.0) {
            return None;
        }
        // radial stress at the top, scaled by the stiffest modulus so the tolerance means the same
        // thing at any ν
        Some((derivatives(m, ds, b).0 / (m.mu() + m.bulk()), prof))
    };
    let residual = |lam0: f64| integrate(lam0, false).map(|r| r.0);
    let fail = || MechanicsError::Solver(format!("slab reference shooting failed at κT = {}", kappa * thickness));
    // secant iteration on the base stretch, started from Rivlin's value 1 (λ_r λ_θ = 1 at the base)
    let (mut x0, mut x1) = (1.0, 1.0 + 1e-3 * (kappa * thickness).abs().max(1e-6));
    let (mut f0, mut f1) = (residual(x0).ok_or_else(fail)?, residual(x1).ok_or_else(fail)?);
    for _ in 0..60 {
        if f1 == 0.0 || (x1 - x0).abs() < 1e-15 {
            break;
        }
        let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        let f2 = residual(x2).ok_or_else(fail)?;
        (x0, f0, x1, f1) = (x1, f1, x2, f2);
        if f1.abs() < 1e-15 {
            break;
        }
    }
    if !(f1.abs() < 1e-12) {
        return Err(fail());
    }
    Ok(integrate(x1, true).ok_or_else(fail)?.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanics::analytic::t_prime;

    #[test]
    fn derivatives_match_finite_differences() {
        let m = NeoHookean::new(0.1, 0.49).unwrap();
        let w = |a: f64, b: f64| {
            let j: f64 = a * b;
            0.5 * m.mu() * (j.powf(-2.0 / 3.0) * (a * a + b * b + 1.0) - 3.0) + 0.5 * m.bulk() * (j - 1.0).powi(2)
        };
        let (a, b, h) = (0.93, 1.06, 1e-5);
        let (wa, wb, waa, wab) = derivatives(&m, a, b);
        assert!((wa - (w(a + h, b) - w(a - h, b)) / (2.0 * h)).abs() < 1e-9);
        assert!((wb - (w(a, b + h) - w(a, b - h)) / (2.0 * h)).abs() < 1e-9);
        let wa_of = |a: f64, b: f64| derivatives(&m, a, b).0;
        assert!((waa - (wa_of(a + h, b) - wa_of(a - h, b)) / (2.0 * h)).abs() < 1e-7);
        assert!((wab - (wa_of(a, b + h) - wa_of(a, b - h)) / (2.0 * h)).abs() < 1e-7);
    }

    #[test]
    fn incompressible_limit_is_rivlin() {
        // ν = 0.4999999: K/μ ≈ 5e6, so the slab's volume change (∼ stress/K) is below 1e-7
        let m = NeoHookean::new(0.1, 0.4999999).unwrap();
        for kt in [0.085, -0.085, 0.3] {
            let p = solve_slab(&m, 23.0, kt / 23.0, 2000).unwrap();
            let rivlin = t_prime(23.0, kt / 23.0);
            assert!((p.t_prime() - rivlin).abs() < 1e-5, "κT {kt}: {} vs {rivlin}", p.t_prime());
        }
    }

    #[test]
    fn rk4_grid_is_converged_and_flat_is_identity() {
        let m = NeoHookean::new(0.1, 0.49).unwrap();
        let k = 0.085 / 23.0;
        let a = solve_slab(&m, 23.0, k, 1000).unwrap().t_prime();
        let b = solve_slab(&m, 23.0, k, 2000).unwrap().t_prime();
        assert!((a - b).abs() < 1e-11 * 23.0, "{a} vs {b}");
        let flat = solve_slab(&m, 23.0, 0.0, 100).unwrap();
        assert!((flat.t_prime() - 23.0).abs() < 1e-13 && (flat.height(7.3) - 7.3).abs() < 1e-13);
    }

    #[test]
    fn compressible_slab_thins_less_than_rivlin_in_convex_bending() {
        let m = NeoHookean::new(0.1, 0.49).unwrap();
        let k = 0.085 / 23.0;
        let p = solve_slab(&m, 23.0, k, 2000).unwrap();
        let rivlin = t_prime(23.0, k);
        assert!(p.t_prime() > rivlin && p.t_prime() < 23.0, "{} vs {rivlin}", p.t_prime());
    }
}
