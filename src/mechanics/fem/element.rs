//! The nine-node quadrilateral: shape functions, Gauss data, and the element energy, residual and
//! tangent for both formulations.
//!
//! Q9 (full 3×3 Gauss integration) uses the material's `K/2 (J − 1)²` pointwise, which locks mildly as
//! `ν → 0.5`. Q9/P1 adds a discontinuous linear pressure `p = π₀ + π₁ξ̂ + π₂ζ̂` per element in
//! undeformed physical coordinates (LBB-stable, and it reproduces a linear pressure on distorted
//! elements, which the reference-coordinate variant does not). Eliminating `p` element by element
//! leaves a pure displacement functional,
//! `Π_e = ∫ W_iso + (K/2) gᵀM⁻¹g`, `g = ∫ N_p (J − 1)`, `M = ∫ N_p N_p`,
//! i.e. the volumetric energy of the L²-projection of `J − 1` onto P1. Being an energy, it gives the
//! Newton line search something to minimise, and its Hessian (derived below) is symmetric.

use glam::DVec2;

use super::super::material::{Grad, NeoHookean, Volumetric};

/// Local node `3·j + i` sits at `(ξ_i, η_j)` with `ξ, η ∈ {−1, 0, 1}`.
pub const NODES: usize = 9;
/// Degrees of freedom of the node positions of one element.
pub const EDOF: usize = 2 * NODES;
const GAUSS: [f64; 3] = [-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4];
const WEIGHT: [f64; 3] = [5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0];
/// Gauss points per element (3×3, exact for the Q9 mass matrix and the P1 projection).
pub const GP: usize = 9;

/// 1-D quadratic Lagrange basis on `{−1, 0, 1}` and its derivative.
pub fn lagrange(t: f64) -> ([f64; 3], [f64; 3]) {
    ([0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)], [t - 0.5, -2.0 * t, t + 0.5])
}

/// Shape function values and reference gradients at `(ξ, η)`.
pub fn shape(xi: f64, eta: f64) -> ([f64; NODES], [DVec2; NODES]) {
    let (lx, dx) = lagrange(xi);
    let (ly, dy) = lagrange(eta);
    let mut n = [0.0; NODES];
    let mut g = [DVec2::ZERO; NODES];
    for j in 0..3 {
        for i in 0..3 {
            n[3 * j + i] = lx[i] * ly[j];
            g[3 * j + i] = DVec2::new(dx[i] * ly[j], lx[i] * dy[j]);
        }
    }
    (n, g)
}

/// Which element formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Q9 displacement element, full integration.
    Q9,
    /// Q9 displacement / discontinuous P1 pressure, pressure condensed per element.
    #[default]
    Q9P1,
}

impl Formulation {
    pub fn name(&self) -> &'static str {
        match self {
            Formulation::Q9 => "q9",
            Formulation::Q9P1 => "q9p1",
        }
    }
}

/// Undeformed-configuration data of one element, computed once per mesh.
#[derive(Debug, Clone)]
pub struct ElementGeometry {
    /// Physical gradients `∇N_a` per Gauss point.
    pub grad: [[DVec2; NODES]; GP],
    /// Gauss weight times `det(∂X/∂ξ)`: the undeformed area each point stands for.
    pub dv: [f64; GP],
    /// Pressure basis at each Gauss point and the inverse of its Gram matrix (Q9/P1 only).
    pub np: [[f64; 3]; GP],
    pub minv: [[f64; 3]; 3],
}

/// Why an element's undeformed geometry is unusable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DegenerateElement;

impl ElementGeometry {
    pub fn new(x: &[DVec2; NODES]) -> Result<Self, DegenerateElement> {
        let mut geo = ElementGeometry {
            grad: [[DVec2::ZERO; NODES]; GP],
            dv: [0.0; GP],
            np: [[0.0; 3]; GP],
            minv: [[0.0; 3]; 3],
        };
        let centre = x[4];
        let lo = x.iter().fold(DVec2::splat(f64::INFINITY), |a, &b| a.min(b));
        let hi = x.iter().fold(DVec2::splat(f64::NEG_INFINITY), |a, &b| a.max(b));
        let half = (hi - lo) * 0.5;
        if !(half.x > 0.0 && half.y > 0.0) {
            return Err(DegenerateElement);
        }
        let mut m = [[0.0; 3]; 3];
        for gj in 0..3 {
            for gi in 0..3 {
                let g = 3 * gj + gi;
                let (n, dn) = shape(GAUSS[gi], GAUSS[gj]);
                // Jacobian columns ∂X/∂ξ, ∂X/∂η
                let (mut jx, mut je, mut pos) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
                for a in 0..NODES {
                    jx += x[a] * dn[a].x;
                    je += x[a] * dn[a].y;
                    pos += x[a] * n[a];
                }
                let det = jx.x * je.y - je.x * jx.y;
                if !(det > 0.0) {
                    return Err(DegenerateElement);
                }
                for a in 0..NODES {
                    // ∇N = J^{-T} ∇_ξ N with J = [jx je]
                    let (u, v) = (dn[a].x, dn[a].y);
                    geo.grad[g][a] = DVec2::new(je.y * u - jx.y * v, -je.x * u + jx.x * v) / det;
                }
                geo.dv[g] = det * WEIGHT[gi] * WEIGHT[gj];
                let d = (pos - centre) / half;
                geo.np[g] = [1.0, d.x, d.y];
                for r in 0..3 {
                    for s in 0..3 {
                        m[r][s] += geo.np[g][r] * geo.np[g][s] * geo.dv[g];
                    }
                }
            }
        }
        geo.minv = invert3(&m).ok_or(DegenerateElement)?;
        Ok(geo)
    }

    /// Undeformed area.
    pub fn area(&self) -> f64 {
        self.dv.iter().sum()
    }
}

fn invert3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |r: usize, s: usize| {
        let (r1, r2, s1, s2) = ((r + 1) % 3, (r + 2) % 3, (s + 1) % 3, (s + 2) % 3);
        m[r1][s1] * m[r2][s2] - m[r1][s2] * m[r2][s1]
    };
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if !(det.abs() > 0.0) {
        return None;
    }
    let mut inv = [[0.0; 3]; 3];
    for r in 0..3 {
        for s in 0..3 {
            inv[r][s] = c(s, r) / det;
        }
    }
    Some(inv)
}

/// Deformation gradient at Gauss point `g` from deformed node positions.
#[inline]
pub fn deformation_gradient(geo: &ElementGeometry, g: usize, x: &[DVec2; NODES]) -> Grad {
    let mut f = [0.0; 4];
    for a in 0..NODES {
        let d = geo.grad[g][a];
        f[0] += x[a].x * d.x;
        f[1] += x[a].x * d.y;
        f[2] += x[a].y * d.x;
        f[3] += x[a].y * d.y;
    }
    f
}

#[inline]
fn cofactor(f: &Grad) -> Grad {
    [f[3], -f[2], -f[1], f[0]]
}

/// Condensed pressure coefficients `π = K M⁻¹ g` and `g` itself; `None` if a point is inverted.
fn pressure(mat: &NeoHookean, geo: &ElementGeometry, fs: &[Grad; GP]) -> Option<[f64; 3]> {
    let mut g = [0.0; 3];
    for q in 0..GP {
        let j = fs[q][0] * fs[q][3] - fs[q][1] * fs[q][2];
        if !(j > 0.0) {
            return None;
        }
        for r in 0..3 {
            g[r] += geo.np[q][r] * (j - 1.0) * geo.dv[q];
        }
    }
    let mut pi = [0.0; 3];
    for r in 0..3 {
        pi[r] = mat.bulk() * (geo.minv[r][0] * g[0] + geo.minv[r][1] * g[1] + geo.minv[r][2] * g[2]);
    }
    Some(pi)
}

/// Element energy (per unit depth); `None` if any Gauss point has `J <= 0`.
pub fn energy(mat: &NeoHookean, form: Formulation, geo: &ElementGeometry, x: &[DVec2; NODES]) -> Option<f64> {
    let mut fs = [[0.0; 4]; GP];
    for (q, f) in fs.iter_mut().enumerate() {
        *f = deformation_gradient(geo, q, x);
    }
    let mut e = 0.0;
    match form {
        Formulation::Q9 => {
            for q in 0..GP {
                e += mat.energy(&fs[q])? * geo.dv[q];
            }
        }
        Formulation::Q9P1 => {
            for q in 0..GP {
                e += mat.energy_iso(&fs[q])? * geo.dv[q];
            }
            // (K/2) gᵀM⁻¹g = ½ πᵀ g
            let pi = pressure(mat, geo, &fs)?;
            let mut g = [0.0; 3];
            for q in 0..GP {
                let j = fs[q][0] * fs[q][3] - fs[q][1] * fs[q][2];
                for r in 0..3 {
                    g[r] += geo.np[q][r] * (j - 1.0) * geo.dv[q];
                }
            }
            e += 0.5 * (pi[0] * g[0] + pi[1] * g[1] + pi[2] * g[2]);
        }
    }
    Some(e)
}

/// Element energy, residual `∂Π/∂x` (local dof `2a + i`) and tangent `∂²Π/∂x²` (row-major `EDOF²`).
/// `None` if any Gauss point has `J <= 0`.
pub fn residual_tangent(
    mat: &NeoHookean,
    form: Formulation,
    geo: &ElementGeometry,
    x: &[DVec2; NODES],
    r: &mut [f64; EDOF],
    k: &mut [f64; EDOF * EDOF],
) -> Option<f64> {
    r.fill(0.0);
    k.fill(0.0);
    let mut fs = [[0.0; 4]; GP];
    for (q, f) in fs.iter_mut().enumerate() {
        *f = deformation_gradient(geo, q, x);
    }
    let pi = match form {
        Formulation::Q9 => None,
        Formulation::Q9P1 => Some(pressure(mat, geo, &fs)?),
    };
    let mut e = 0.0;
    // G_r,(a,i) = ∫ N_p,r cof(F)_iL ∇N_a,L  (Q9/P1 only)
    let mut gmat = [[0.0; EDOF]; 3];
    for q in 0..GP {
        let f = &fs[q];
        let vol = match pi {
            None => Volumetric::Penalty,
            Some(pi) => Volumetric::Pressure(pi[0] * geo.np[q][0] + pi[1] * geo.np[q][1] + pi[2] * geo.np[q][2]),
        };
        let (p, a) = mat.stress_tangent(f, vol)?;
        let dv = geo.dv[q];
        e += dv
            * match pi {
                None => mat.energy(f)?,
                Some(_) => mat.energy_iso(f)?,
            };
        let dn = &geo.grad[q];
        // B_a maps node displacement (i) to F components (iJ): F_iJ += x_a,i ∇N_a,J
        // residual: r_ai = Σ_J P_iJ ∇N_a,J
        // tangent:  k_ai,bk = Σ_JL ∇N_a,J A_(iJ)(kL) ∇N_b,L
        let mut ga = [[[0.0; 4]; 2]; NODES]; // ga[a][i][kL] = Σ_J ∇N_a,J A_(iJ)(kL)
        for aa in 0..NODES {
            let d = dn[aa];
            for i in 0..2 {
                r[2 * aa + i] += dv * (p[2 * i] * d.x + p[2 * i + 1] * d.y);
                for c in 0..4 {
                    ga[aa][i][c] = d.x * a[2 * i][c] + d.y * a[2 * i + 1][c];
                }
            }
        }
        for aa in 0..NODES {
            for i in 0..2 {
                let row = (2 * aa + i) * EDOF;
                let g = &ga[aa][i];
                for bb in 0..NODES {
                    let d = dn[bb];
                    k[row + 2 * bb] += dv * (g[0] * d.x + g[1] * d.y);
                    k[row + 2 * bb + 1] += dv * (g[2] * d.x + g[3] * d.y);
                }
            }
        }
        if pi.is_some() {
            let c = cofactor(f);
            for aa in 0..NODES {
                let d = dn[aa];
                for i in 0..2 {
                    let t = (c[2 * i] * d.x + c[2 * i + 1] * d.y) * dv;
                    for (rr, gr) in gmat.iter_mut().enumerate() {
                        gr[2 * aa + i] += geo.np[q][rr] * t;
                    }
                }
            }
        }
    }
    if let Some(pi) = pi {
        // energy term ½ πᵀg with g = M π / K ; Hessian term K Gᵀ M⁻¹ G
        let mut g = [0.0; 3];
        for q in 0..GP {
            let j = fs[q][0] * fs[q][3] - fs[q][1] * fs[q][2];
            for rr in 0..3 {
                g[rr] += geo.np[q][rr] * (j - 1.0) * geo.dv[q];
            }
        }
        e += 0.5 * (pi[0] * g[0] + pi[1] * g[1] + pi[2] * g[2]);
        let mut mg = [[0.0; EDOF]; 3]; // K M⁻¹ G
        for rr in 0..3 {
            for c in 0..EDOF {
                mg[rr][c] = mat.bulk()
                    * (geo.minv[rr][0] * gmat[0][c] + geo.minv[rr][1] * gmat[1][c] + geo.minv[rr][2] * gmat[2][c]);
            }
        }
        for m in 0..EDOF {
            for n in 0..EDOF {
                k[m * EDOF + n] += gmat[0][m] * mg[0][n] + gmat[1][m] * mg[1][n] + gmat[2][m] * mg[2][n];
            }
        }
    }
    Some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distorted() -> [DVec2; NODES] {
        // a curved-edged, non-affine element: corners, mid-sides pushed off the chords
        let mut x = [DVec2::ZERO; NODES];
        for j in 0..3 {
            for i in 0..3 {
                let (s, t) = (i as f64 - 1.0, j as f64 - 1.0);
                x[3 * j + i] = DVec2::new(1.3 * s + 0.2 * t + 0.05 * s * t, 0.9 * t + 0.1 * s * s - 0.07 * t * t * s);
            }
        }
        x
    }

    fn deformed(x: &[DVec2; NODES]) -> [DVec2; NODES] {
        let mut y = *x;
        for (k, p) in y.iter_mut().enumerate() {
            *p = DVec2::new(
                p.x * 1.04 + 0.06 * p.y + 0.01 * (k as f64).sin(),
                p.y * 0.95 - 0.03 * p.x * p.x + 0.02 * (k as f64).cos(),
            );
        }
        y
    }

    #[test]
    fn shape_functions_partition_unity_and_reproduce_linear_fields() {
        let x = distorted();
        let geo = ElementGeometry::new(&x).unwrap();
        for q in 0..GP {
            let s: DVec2 = geo.grad[q].iter().copied().sum();
            assert!(s.length() < 1e-13);
            // gradient of the field X itself is the identity
            let f = deformation_gradient(&geo, q, &x);
            assert!(
                (f[0] - 1.0).abs() < 1e-13 && f[1].abs() < 1e-13 && f[2].abs() < 1e-13 && (f[3] - 1.0).abs() < 1e-13
            );
        }
    }

    #[test]
    fn residual_and_tangent_match_finite_differences() {
        let mat = NeoHookean::new(0.1, 0.49).unwrap();
        let x0 = distorted();
        let geo = ElementGeometry::new(&x0).unwrap();
        let x = deformed(&x0);
        for form in [Formulation::Q9, Formulation::Q9P1] {
            let (mut r, mut k) = ([0.0; EDOF], [0.0; EDOF * EDOF]);
            let e = residual_tangent(&mat, form, &geo, &x, &mut r, &mut k).unwrap();
            assert!((e - energy(&mat, form, &geo, &x).unwrap()).abs() < 1e-15);
            let h = 1e-6;
            for d in 0..EDOF {
                let (mut xp, mut xm) = (x, x);
                let comp = |p: &mut DVec2, v: f64| if d % 2 == 0 { p.x += v } else { p.y += v };
                comp(&mut xp[d / 2], h);
                comp(&mut xm[d / 2], -h);
                let fd = (energy(&mat, form, &geo, &xp).unwrap() - energy(&mat, form, &geo, &xm).unwrap()) / (2.0 * h);
                assert!((fd - r[d]).abs() < 1e-8, "{form:?} r[{d}]: {fd} vs {}", r[d]);
                let (mut rp, mut rm, mut kk) = ([0.0; EDOF], [0.0; EDOF], [0.0; EDOF * EDOF]);
                residual_tangent(&mat, form, &geo, &xp, &mut rp, &mut kk).unwrap();
                residual_tangent(&mat, form, &geo, &xm, &mut rm, &mut kk).unwrap();
                for m in 0..EDOF {
                    let fd = (rp[m] - rm[m]) / (2.0 * h);
                    let an = k[m * EDOF + d];
                    assert!((fd - an).abs() < 1e-6 * (1.0 + an.abs()), "{form:?} k[{m}][{d}]: {fd} vs {an}");
                }
            }
            // symmetric
            for m in 0..EDOF {
                for n in 0..EDOF {
                    assert!((k[m * EDOF + n] - k[n * EDOF + m]).abs() < 1e-12 * (1.0 + k[m * EDOF + n].abs()));
                }
            }
        }
    }

    #[test]
    fn inverted_element_has_no_energy() {
        let mat = NeoHookean::new(0.1, 0.49).unwrap();
        let x0 = distorted();
        let geo = ElementGeometry::new(&x0).unwrap();
        let mut x = x0;
        for p in x.iter_mut() {
            p.y = -p.y; // mirror: J < 0 everywhere
        }
        assert!(energy(&mat, Formulation::Q9P1, &geo, &x).is_none());
        let (mut r, mut k) = ([0.0; EDOF], [0.0; EDOF * EDOF]);
        assert!(residual_tangent(&mat, Formulation::Q9, &geo, &x, &mut r, &mut k).is_none());
    }
}
