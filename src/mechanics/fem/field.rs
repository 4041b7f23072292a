//! The solved FEM displacement field as a [`PlaneMap`], in one lens's frame, and the fits of its
//! deformed front profile.
//!
//! The map interpolates the Q9 solution with the element shape functions at the point's closed-form
//! reference coordinates ([`Mesh::locate`]), then moves it into the lens frame: origin at the lens
//! axis's foot on the bent base, `x` along the base tangent, `z` along the outward normal, which is the
//! module frame of [`super::super`]. For a unit cell this frame is the global one.

use glam::{DMat2, DVec2};
use std::sync::Arc;

use super::element::{lagrange, NODES};
use super::mesh::Mesh;
use crate::mechanics::{PlaneMap, Q9Cell};

/// A lens's view of the solved field.
#[derive(Debug, Clone)]
pub struct FemField {
    mesh: Arc<Mesh>,
    /// Deformed node positions per element (local node `3·j + i`): one contiguous read per evaluation.
    nodes: Arc<Vec<[DVec2; NODES]>>,
    /// Lens centre in mesh coordinates.
    centre_x: f64,
    /// Foot of the lens axis on the bent base and the base tangent there.
    origin: DVec2,
    tangent: DVec2,
    /// For a unit cell: `(pitch, κ)`, so the field extends periodically to the whole array (the cell
    /// `n` pitches away is this one rotated by `κ·n·w` about the centre of curvature).
    periodic: Option<(f64, f64)>,
}

impl FemField {
    pub(crate) fn new(
        mesh: Arc<Mesh>,
        nodes: Arc<Vec<[DVec2; NODES]>>,
        centre_x: f64,
        origin: DVec2,
        tangent: DVec2,
        periodic: Option<(f64, f64)>,
    ) -> Self {
        Self { mesh, nodes, centre_x, origin, tangent, periodic }
    }

    /// The deformed nodes `x` (mesh order) gathered per element, as [`FemField::new`] takes them.
    pub(crate) fn element_nodes(mesh: &Mesh, x: &[DVec2]) -> Vec<[DVec2; NODES]> {
        mesh.elements.iter().map(|conn| conn.map(|n| x[n])).collect()
    }

    /// Mesh-frame position and gradient, with the periodic extension of a unit cell: reduce `x` into
    /// the cell by `n` pitches, then rotate by `θ = κnw` about `o`, written as `Rq + b(nw)` with the
    /// stable base point `b` so it holds at `κ = 0` too.
    fn extended(&self, p: DVec2) -> (DVec2, DMat2) {
        match self.periodic {
            Some((w, kappa)) if p.x.abs() > 0.5 * w => {
                let n = (p.x / w).round();
                let (q, f) = self.global(DVec2::new(p.x - n * w, p.y));
                let (sin, cos) = (kappa * n * w).sin_cos();
                let rot = DMat2::from_cols(DVec2::new(cos, -sin), DVec2::new(sin, cos));
                (rot * q + super::base_point(kappa, n * w), rot * f)
            }
            _ => self.global(p),
        }
    }

    /// Deformed position and gradient in mesh (global) coordinates at undeformed mesh point `p`.
    ///
    /// The Q9 interpolant in tensor form, `Σ_j L_j(η) Σ_i L_i(ξ) x_ij` (the shape functions are the
    /// products `L_i(ξ)L_j(η)`), and its gradient through the undeformed element map
    /// `x = x0 + (ξ+1)Δx/2`, `z = S(η)·H(ξ)`, whose Jacobian `[[Δx/2, 0], [S·H', S'·H]]` is lower
    /// triangular: its inverse is written out.
    fn global(&self, p: DVec2) -> (DVec2, DMat2) {
        let m = &*self.mesh;
        let at = m.locate(p);
        let x = &self.nodes[at.element];
        let ((lx, dlx), (ly, dly)) = (lagrange(at.xi), lagrange(at.eta));
        let (mut pos, mut dxi, mut deta) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
        for j in 0..3 {
            let (a, b, c) = (x[3 * j], x[3 * j + 1], x[3 * j + 2]);
            let row = a * lx[0] + b * lx[1] + c * lx[2];
            let row_d = a * dlx[0] + b * dlx[1] + c * dlx[2];
            pos += row * ly[j];
            deta += row * dly[j];
            dxi += row_d * ly[j];
        }
        let ex = at.column;
        let ez = at.element / (m.xb.len() - 1);
        let half_dx = 0.5 * (m.xb[ex + 1] - m.xb[ex]);
        let (s0, s1) = (m.sb[ez], m.sb[ez + 1]);
        let s = s0 + 0.5 * (at.eta + 1.0) * (s1 - s0);
        let dz_deta = 0.5 * (s1 - s0) * at.h;
        let f_z = deta / dz_deta;
        let f_x = (dxi - f_z * (s * at.dh)) / half_dx;
        (pos, DMat2::from_cols(f_x, f_z))
    }

    fn to_local(&self, v: DVec2) -> DVec2 {
        let n = DVec2::new(-self.tangent.y, self.tangent.x);
        DVec2::new(self.tangent.dot(v), n.dot(v))
    }
}

impl PlaneMap for FemField {
    // `extended` evaluates position and gradient together, so the two single queries share it.
    fn map(&self, p: DVec2) -> DVec2 {
        self.map_with_gradient(p).0
    }

    fn gradient(&self, p: DVec2) -> DMat2 {
        self.map_with_gradient(p).1
    }

    fn map_with_gradient(&self, p: DVec2) -> (DVec2, DMat2) {
        let (pos, f) = self.extended(p + DVec2::X * self.centre_x);
        (self.to_local(pos - self.origin), DMat2::from_cols(self.to_local(f.x_axis), self.to_local(f.y_axis)))
    }

    /// The element columns of the mesh that meet the lens's cell (every row), the breaks moved into the
    /// lens's material frame and the nodes into its deformed frame: inside the cell this is the field
    /// [`FemField::global`] evaluates (the periodic extension only acts outside it).
    fn q9_cell(&self, half_width: f64) -> Option<Q9Cell> {
        let m = &*self.mesh;
        let nex = m.xb.len() - 1;
        let (lo, hi) = (self.centre_x - half_width, self.centre_x + half_width);
        let cols: Vec<usize> = (0..nex).filter(|&c| m.xb[c + 1] > lo + 1e-12 && m.xb[c] < hi - 1e-12).collect();
        let (&first, &last) = (cols.first()?, cols.last()?);
        if m.xb[first] > lo + 1e-9 || m.xb[last + 1] < hi - 1e-9 {
            return None;
        }
        let xb = (first..=last + 1).map(|c| m.xb[c] - self.centre_x).collect();
        let h = cols.iter().map(|&c| [m.h[2 * c], m.h[2 * c + 1], m.h[2 * c + 2]]).collect();
        let nodes = (0..m.sb.len() - 1)
            .flat_map(|r| cols.iter().map(move |&c| r * nex + c))
            .map(|e| self.nodes[e].map(|p| self.to_local(p - self.origin)))
            .collect();
        Some(Q9Cell { xb, sb: m.sb.clone(), h, nodes })
    }
}

/// A circle fitted to a deformed front profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleFit {
    pub centre: DVec2,
    pub radius: f64,
    /// Root-mean-square distance of the profile from the circle (mm).
    pub rms: f64,
}

/// Least-squares circle through weighted points: minimises `Σ w (|p − c| − ρ)²` by Gauss–Newton from
/// the algebraic (Kåsa) fit. Three unknowns; written out because a dependency for a 3×3 solve is not
/// worth it. `None` for degenerate (collinear) input.
pub fn fit_circle(points: &[(DVec2, f64)]) -> Option<CircleFit> {
    let wsum: f64 = points.iter().map(|p| p.1).sum();
    let mean = points.iter().fold(DVec2::ZERO, |a, p| a + p.0 * p.1) / wsum;
    // Kåsa: |p − m|² = 2 c·(p − m) + k, linear in (c, k)
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for &(p, w) in points {
        let d = p - mean;
        let row = [2.0 * d.x, 2.0 * d.y, 1.0];
        for r in 0..3 {
            for s in 0..3 {
                a[r][s] += w * row[r] * row[s];
            }
            b[r] += w * row[r] * d.length_squared();
        }
    }
    let sol = solve3(a, b)?;
    let mut c = DVec2::new(sol[0], sol[1]);
    let mut rho = (sol[2] + c.length_squared()).sqrt();
    for _ in 0..50 {
        let mut a = [[0.0; 3]; 3];
        let mut b = [0.0; 3];
        for &(p, w) in points {
            let d = p - mean - c;
            let l = d.length();
            let res = l - rho;
            let jrow = [-d.x / l, -d.y / l, -1.0];
            for r in 0..3 {
                for s in 0..3 {
                    a[r][s] += w * jrow[r] * jrow[s];
                }
                b[r] -= w * jrow[r] * res;
            }
        }
        let step = solve3(a, b)?;
        c += DVec2::new(step[0], step[1]);
        rho += step[2];
        if step.iter().fold(0.0f64, |m, v| m.max(v.abs())) < 1e-14 * rho {
            break;
        }
    }
    let rms = (points.iter().map(|&(p, w)| w * ((p - mean - c).length() - rho).powi(2)).sum::<f64>() / wsum).sqrt();
    (rho.is_finite() && rho > 0.0).then_some(CircleFit { centre: c + mean, radius: rho, rms })
}

/// Least-squares circle through the point `apex` with its centre on the line `apex − ρ·axis` (`axis` a
/// unit vector): the one-parameter fit, which is the sphere the tracer rebuilds from `(apex, R')`.
/// Scalar Gauss–Newton from `start`.
pub fn fit_circle_through(points: &[(DVec2, f64)], apex: DVec2, axis: DVec2, start: f64) -> Option<CircleFit> {
    let mut rho = start;
    for _ in 0..100 {
        let (mut jj, mut jr) = (0.0, 0.0);
        for &(p, w) in points {
            let d = p - apex + axis * rho;
            let l = d.length();
            let j = d.dot(axis) / l - 1.0;
            jj += w * j * j;
            jr += w * j * (l - rho);
        }
        if !(jj > 0.0) {
            return None;
        }
        let step = -jr / jj;
        rho += step;
        if step.abs() < 1e-14 * rho.abs() {
            break;
        }
    }
    let wsum: f64 = points.iter().map(|p| p.1).sum();
    let centre = apex - axis * rho;
    let rms = (points.iter().map(|&(p, w)| w * ((p - centre).length() - rho).powi(2)).sum::<f64>() / wsum).sqrt();
    (rho.is_finite() && rho > 0.0).then_some(CircleFit { centre, radius: rho, rms })
}

fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for k in 0..3 {
        let p = (k..3).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        a.swap(k, p);
        b.swap(k, p);
        if !(a[k][k].abs() > 0.0) {
            return None;
        }
        for i in k + 1..3 {
            let f = a[i][k] / a[k][k];
            for j in k..3 {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..3).rev() {
        x[k] = (b[k] - (k + 1..3).map(|j| a[k][j] * x[j]).sum::<f64>()) / a[k][k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_fit_recovers_an_exact_arc() {
        let (c, r) = (DVec2::new(0.3, -7.1), 8.7);
        let pts: Vec<_> = (0..21).map(|k| (c + r * DVec2::from_angle(1.2 + 0.03 * k as f64), 1.0)).collect();
        let f = fit_circle(&pts).unwrap();
        assert!((f.radius - r).abs() < 1e-10 && (f.centre - c).length() < 1e-10 && f.rms < 1e-10);
        let through = fit_circle_through(&pts, c + r * DVec2::from_angle(1.5), DVec2::from_angle(1.5), 5.0).unwrap();
        assert!((through.radius - r).abs() < 1e-10 && (through.centre - c).length() < 1e-9);
        let line: Vec<_> = (0..5).map(|k| (DVec2::new(k as f64, 2.0 * k as f64), 1.0)).collect();
        assert!(fit_circle(&line).is_none_or(|f| f.radius > 1e6));
    }
}
