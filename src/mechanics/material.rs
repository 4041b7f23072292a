//! The silicone: a nearly incompressible neo-Hookean solid in plane strain, and Shore A → modulus.
//!
//! Strain energy per undeformed volume (the decoupled form Abaqus calls NEO_HOOKE, which the paper's
//! simulations used): `W = μ/2 (J^(−2/3) I₁ − 3) + K/2 (J − 1)²`, with `I₁ = tr FᵀF` and `J = det F` of
//! the 3-D gradient. In plane strain `F₃₃ = 1`, so with the in-plane 2×2 block `f`: `I₁ = f:f + 1`,
//! `J = det f`. `K` comes from the small-strain relation `K = 2μ(1 + ν)/(3(1 − 2ν))`.
//!
//! The first Piola stress and its tangent are written out by hand (four components, one invariant pair)
//! because no crate offers hyperelastic kernels for glam types and an autodiff layer would cost more
//! than the closed forms; the finite-difference tests below are what keeps them honest.

/// In-plane deformation gradient, row-major `[F11, F12, F21, F22]` with `F_iJ = ∂x_i/∂X_J`.
pub type Grad = [f64; 4];

/// Gent's hardness–modulus correlation: Young's modulus (MPa) from Shore A hardness `s`,
/// `E = 0.0981 (56 + 7.62336 s) / (0.137505 (254 − 2.54 s))`.
///
/// It was fitted on harder rubbers than the paper's Shore A 5, so the value there (≈ 0.28 MPa) is
/// uncertain by tens of percent; that does not matter for the shape, which is independent of the
/// modulus at fixed `ν` (the model has displacement boundary conditions only and no body force).
pub fn gent_young_modulus(shore_a: f64) -> f64 {
    0.0981 * (56.0 + 7.62336 * shore_a) / (0.137505 * (254.0 - 2.54 * shore_a))
}

/// Why a material cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    #[error("poisson ratio {nu} is outside (-1, 0.5)")]
    PoissonRatio { nu: f64 },
    #[error("shear modulus {mu} MPa must be finite and positive")]
    Modulus { mu: f64 },
    #[error("shore a hardness {shore_a} is outside [0, 100) where gent's relation is finite")]
    ShoreA { shore_a: f64 },
}

/// Nearly incompressible neo-Hookean constants (MPa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    mu: f64,
    bulk: f64,
    nu: f64,
}

impl NeoHookean {
    /// From shear modulus `μ` (MPa) and Poisson ratio `ν` in `(−1, 0.5)`.
    pub fn new(mu: f64, nu: f64) -> Result<Self, MaterialError> {
        if !(mu.is_finite() && mu > 0.0) {
            return Err(MaterialError::Modulus { mu });
        }
        if !(nu > -1.0 && nu < 0.5) {
            return Err(MaterialError::PoissonRatio { nu });
        }
        let bulk = 2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu));
        Ok(Self { mu, bulk, nu })
    }

    /// From Shore A hardness through Gent's relation, `μ = E/(2(1 + ν))`.
    pub fn from_shore_a(shore_a: f64, nu: f64) -> Result<Self, MaterialError> {
        if !((0.0..100.0).contains(&shore_a)) {
            return Err(MaterialError::ShoreA { shore_a });
        }
        Self::new(gent_young_modulus(shore_a) / (2.0 * (1.0 + nu)), nu)
    }

    /// The same material with the shear (and bulk) modulus multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Result<Self, MaterialError> {
        Self::new(self.mu * factor, self.nu)
    }

    pub fn mu(&self) -> f64 {
        self.mu
    }
    pub fn bulk(&self) -> f64 {
        self.bulk
    }
    pub fn poisson_ratio(&self) -> f64 {
        self.nu
    }
}

fn invariants(f: &Grad) -> (f64, f64, Grad) {
    let i1 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2] + f[3] * f[3] + 1.0;
    let j = f[0] * f[3] - f[1] * f[2];
    // cofactor J F^{-T}, row-major
    (i1, j, [f[3], -f[2], -f[1], f[0]])
}

/// How the volumetric part enters a Gauss point: through `K/2 (J − 1)²` itself (pure displacement), or
/// through a pressure supplied by the element (mixed u/p, where only `p·J` is pointwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Volumetric {
    Penalty,
    Pressure(f64),
}

impl NeoHookean {
    /// Isochoric energy density, or `None` where `J <= 0` (an inverted point has no energy).
    pub(crate) fn energy_iso(&self, f: &Grad) -> Option<f64> {
        let (i1, j, _) = invariants(f);
        if !(j > 0.0) {
            return None;
        }
        Some(0.5 * self.mu * (j.powf(-2.0 / 3.0) * i1 - 3.0))
    }

    /// Full pure-displacement energy density `W`, or `None` where `J <= 0`.
    pub fn energy(&self, f: &Grad) -> Option<f64> {
        let (_, j, _) = invariants(f);
        let w = self.energy_iso(f)?;
        Some(w + 0.5 * self.bulk * (j - 1.0) * (j - 1.0))
    }

    /// First Piola stress `P = ∂W/∂F` (row-major) and tangent `A = ∂²W/∂F∂F` (4×4 on the row-major
    /// components), with the volumetric part as `vol` says. `None` where `J <= 0`.
    pub(crate) fn stress_tangent(&self, f: &Grad, vol: Volumetric) -> Option<(Grad, [[f64; 4]; 4])> {
        let (i1, j, c) = invariants(f);
        if !(j > 0.0) {
            return None;
        }
        let mu = self.mu;
        let j23 = j.powf(-2.0 / 3.0);
        // derivatives of W(I1, J): W_1, W_J, W_1J, W_JJ (W_11 = 0 for neo-Hookean)
        let w1 = 0.5 * mu * j23;
        let w1j = -mu / 3.0 * j23 / j;
        let (mut wj, mut wjj) = (-mu / 3.0 * i1 * j23 / j, 5.0 / 9.0 * mu * i1 * j23 / (j * j));
        match vol {
            Volumetric::Penalty => {
                wj += self.bulk * (j - 1.0);
                wjj += self.bulk;
            }
            Volumetric::Pressure(p) => wj += p,
        }
        let mut p = [0.0; 4];
        let mut a = [[0.0; 4]; 4];
        for r in 0..4 {
            p[r] = 2.0 * w1 * f[r] + wj * c[r];
            for s in 0..4 {
                a[r][s] = 2.0 * w1j * (f[r] * c[s] + c[r] * f[s]) + wjj * c[r] * c[s];
            }
            a[r][r] += 2.0 * w1;
        }
        // ∂cof/∂F is constant in 2-D: cof = (F22, −F21, −F12, F11)
        a[0][3] += wj;
        a[3][0] += wj;
        a[1][2] -= wj;
        a[2][1] -= wj;
        Some((p, a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (NeoHookean, Grad) {
        (NeoHookean::new(0.1, 0.49).unwrap(), [1.07, 0.13, -0.21, 0.93])
    }

    #[test]
    fn gent_gives_about_a_third_of_a_megapascal_at_shore_a_5() {
        // hand evaluation: 0.0981·94.1168/(0.137505·241.3) = 0.27827
        assert!((gent_young_modulus(5.0) - 0.27827).abs() < 1e-5);
        let m = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
        assert!((m.mu() - 0.27827 / 2.98).abs() < 1e-5);
        // K/μ = 2(1+ν)/(3(1−2ν)) = 49.67 at ν = 0.49
        assert!((m.bulk() / m.mu() - 2.98 / 0.06).abs() < 1e-9);
    }

    #[test]
    fn bad_constants_are_errors() {
        assert!(NeoHookean::new(0.1, 0.5).is_err());
        assert!(NeoHookean::new(0.1, -1.0).is_err());
        assert!(NeoHookean::new(0.0, 0.3).is_err());
        assert!(NeoHookean::new(f64::NAN, 0.3).is_err());
        assert!(NeoHookean::from_shore_a(100.0, 0.49).is_err());
        assert!(NeoHookean::from_shore_a(f64::NAN, 0.49).is_err());
    }

    #[test]
    fn stress_is_the_derivative_of_energy() {
        let (m, f) = sample();
        let (p, _) = m.stress_tangent(&f, Volumetric::Penalty).unwrap();
        for r in 0..4 {
            let h = 1e-6;
            let (mut fp, mut fm) = (f, f);
            fp[r] += h;
            fm[r] -= h;
            let fd = (m.energy(&fp).unwrap() - m.energy(&fm).unwrap()) / (2.0 * h);
            assert!((fd - p[r]).abs() < 1e-8, "component {r}: {fd} vs {}", p[r]);
        }
    }

    #[test]
    fn tangent_is_the_derivative_of_stress() {
        let (m, f) = sample();
        for vol in [Volumetric::Penalty, Volumetric::Pressure(0.37)] {
            let (_, a) = m.stress_tangent(&f, vol).unwrap();
            for s in 0..4 {
                let h = 1e-6;
                let (mut fp, mut fm) = (f, f);
                fp[s] += h;
                fm[s] -= h;
                let pp = m.stress_tangent(&fp, vol).unwrap().0;
                let pm = m.stress_tangent(&fm, vol).unwrap().0;
                for r in 0..4 {
                    let fd = (pp[r] - pm[r]) / (2.0 * h);
                    assert!((fd - a[r][s]).abs() < 1e-7, "{vol:?} A[{r}][{s}]: {fd} vs {}", a[r][s]);
                }
            }
        }
    }

    #[test]
    fn rigid_rotation_is_stress_free_and_inversion_has_no_energy() {
        let m = NeoHookean::new(0.1, 0.49).unwrap();
        let (s, c) = 0.7f64.sin_cos();
        let q = [c, -s, s, c];
        assert!(m.energy(&q).unwrap().abs() < 1e-16);
        let (p, _) = m.stress_tangent(&q, Volumetric::Penalty).unwrap();
        assert!(p.iter().all(|v| v.abs() < 1e-15), "{p:?}");
        assert!(m.energy(&[1.0, 0.0, 0.0, -0.1]).is_none());
        assert!(m.stress_tangent(&[0.0; 4], Volumetric::Penalty).is_none());
    }
}
