//! Structured Q9 meshes of a domain under a profile: `x_0 <= x <= x_n`, `0 <= z <= h(x)`.
//!
//! Nodes sit on vertical lines at the element breaks `xb` and their midpoints, and at fractions `s`
//! of the local height (`z = s·h(x)`), so the top row of nodes lies exactly on the lens front profile
//! and the element top edges interpolate it quadratically (geometric error `O(Δx³)`). Because every
//! element's `x` is linear in `ξ` and its `z` factors as `S(η)·H(ξ)`, a point is located in the mesh
//! in closed form (no Newton inversion), which [`super::field`] uses to evaluate the displacement field
//! anywhere in the cell.

use glam::DVec2;

use super::element::NODES;

/// A structured mesh of quadratic quadrilaterals.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Element breaks in `x` (strictly increasing).
    pub xb: Vec<f64>,
    /// Element breaks as fractions of the local height (strictly increasing, `0` to `1`).
    pub sb: Vec<f64>,
    /// Profile height at each node column (`2·(xb.len() − 1) + 1` values).
    pub h: Vec<f64>,
    /// Undeformed node positions, column index fastest.
    pub nodes: Vec<DVec2>,
    /// Element connectivity, local node `3·j + i` as in [`super::element`].
    pub elements: Vec<[usize; NODES]>,
    /// `2/(xb[k+1] − xb[k])` and `2/(sb[k+1] − sb[k])`: [`Mesh::locate`] multiplies instead of dividing.
    inv_x: Vec<f64>,
    inv_s: Vec<f64>,
}

/// Where [`Mesh::locate`] puts a point: the element, its column, the reference coordinates, and the
/// profile interpolant `H(ξ)` with its `ξ`-derivative there (the field's Jacobian needs them too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Location {
    pub element: usize,
    pub column: usize,
    pub xi: f64,
    pub eta: f64,
    pub h: f64,
    pub dh: f64,
}

impl Mesh {
    pub fn new(xb: Vec<f64>, sb: Vec<f64>, profile: impl Fn(f64) -> f64) -> Self {
        let ncol = 2 * (xb.len() - 1) + 1;
        let nrow = 2 * (sb.len() - 1) + 1;
        let node_x: Vec<f64> =
            (0..ncol).map(|i| if i % 2 == 0 { xb[i / 2] } else { 0.5 * (xb[i / 2] + xb[i / 2 + 1]) }).collect();
        let node_s: Vec<f64> =
            (0..nrow).map(|j| if j % 2 == 0 { sb[j / 2] } else { 0.5 * (sb[j / 2] + sb[j / 2 + 1]) }).collect();
        let h: Vec<f64> = node_x.iter().map(|&x| profile(x)).collect();
        let mut nodes = Vec::with_capacity(ncol * nrow);
        for &s in &node_s {
            for (i, &x) in node_x.iter().enumerate() {
                nodes.push(DVec2::new(x, s * h[i]));
            }
        }
        let mut elements = Vec::with_capacity((xb.len() - 1) * (sb.len() - 1));
        for ez in 0..sb.len() - 1 {
            for ex in 0..xb.len() - 1 {
                let mut e = [0; NODES];
                for j in 0..3 {
                    for i in 0..3 {
                        e[3 * j + i] = (2 * ez + j) * ncol + 2 * ex + i;
                    }
                }
                elements.push(e);
            }
        }
        let inv = |b: &[f64]| b.windows(2).map(|p| 2.0 / (p[1] - p[0])).collect();
        let (inv_x, inv_s) = (inv(&xb), inv(&sb));
        Self { xb, sb, h, nodes, elements, inv_x, inv_s }
    }

    /// Node columns and rows.
    pub fn grid(&self) -> (usize, usize) {
        (2 * (self.xb.len() - 1) + 1, 2 * (self.sb.len() - 1) + 1)
    }

    /// Index of node at column `i`, row `j`.
    pub fn node(&self, i: usize, j: usize) -> usize {
        j * self.grid().0 + i
    }

    /// Element containing `p` and the reference coordinates of `p` in it, from the closed-form inverse
    /// of the structured map. Points outside the mesh get the nearest element and reference
    /// coordinates outside `[−1, 1]` (the field is then extrapolated, never undefined).
    pub fn locate(&self, p: DVec2) -> Location {
        let nex = self.xb.len() - 1;
        let ex = match self.xb.partition_point(|&b| b <= p.x) {
            0 => 0,
            k => (k - 1).min(nex - 1),
        };
        let xi = (p.x - self.xb[ex]) * self.inv_x[ex] - 1.0;
        let (h, dh) = self.h_interp_d(ex, xi);
        let s = p.y / h;
        let nez = self.sb.len() - 1;
        let ez = match self.sb.partition_point(|&b| b <= s) {
            0 => 0,
            k => (k - 1).min(nez - 1),
        };
        let eta = (s - self.sb[ez]) * self.inv_s[ez] - 1.0;
        Location { element: ez * nex + ex, column: ex, xi, eta, h, dh }
    }

    /// Quadratic interpolant `H(ξ)` of the profile over element column `ex`, and its `ξ`-derivative.
    pub fn h_interp_d(&self, ex: usize, xi: f64) -> (f64, f64) {
        let (l, d) = super::element::lagrange(xi);
        let hs = &self.h[2 * ex..2 * ex + 3];
        (l[0] * hs[0] + l[1] * hs[1] + l[2] * hs[2], d[0] * hs[0] + d[1] * hs[1] + d[2] * hs[2])
    }
}

/// `n` equal intervals of `[a, b]`.
pub fn uniform(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| if k == n { b } else { a + (b - a) * k as f64 / n as f64 }).collect()
}

/// `n` intervals of `[a, b]` refined toward both ends by the power `g >= 1`: with `t` uniform in
/// `[−1, 1]`, `x = m + ½(b − a)·sign(t)(1 − (1 − |t|)^g)`. Refines the lens-valley corners, where the
/// free surfaces of neighbouring lenses meet at a re-entrant angle and the strain is singular.
pub fn graded_both(a: f64, b: f64, n: usize, g: f64) -> Vec<f64> {
    let (m, half) = (0.5 * (a + b), 0.5 * (b - a));
    (0..=n)
        .map(|k| {
            if k == 0 {
                return a;
            }
            if k == n {
                return b;
            }
            let t = 2.0 * k as f64 / n as f64 - 1.0;
            m + half * t.signum() * (1.0 - (1.0 - t.abs()).powf(g))
        })
        .collect()
}

/// `n` intervals of `[0, 1]` refined toward `1` by the power `g >= 1`: `s = 1 − (1 − t)^g`.
pub fn graded_top(n: usize, g: f64) -> Vec<f64> {
    (0..=n).map(|k| if k == n { 1.0 } else { 1.0 - (1.0 - k as f64 / n as f64).powf(g) }).collect()
}
