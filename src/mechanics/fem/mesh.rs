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
    /// [`Mesh::locate`]'s O(1) starts into `xb` and `sb`.
    x_index: BreakIndex,
    s_index: BreakIndex,
}

/// A uniform bucketing of increasing breaks, so that `#{b <= x}` (the `partition_point` that locates a
/// point) starts one bucket back and steps over at most a few breaks instead of bisecting: the
/// tracer's exact path locates a point in the mesh for every map evaluation, and a 33-lens strip has
/// hundreds of element columns. Buckets are as wide as the narrowest interval, so at most two breaks
/// fall in one.
#[derive(Debug, Clone)]
struct BreakIndex {
    x0: f64,
    inv: f64,
    /// Per bucket `i`: `#{b <= x0 + (i − 1)/inv}`, a lower bound of the count anywhere in bucket `i`.
    start: Vec<u32>,
}

impl BreakIndex {
    fn new(b: &[f64]) -> Self {
        let (x0, x1) = (b[0], b[b.len() - 1]);
        let narrowest = b.windows(2).map(|p| p[1] - p[0]).fold(f64::INFINITY, f64::min);
        // At most 2^16 buckets: a mesh graded below (span / 65536) steps over more breaks, still exact.
        let n = ((x1 - x0) / narrowest).ceil().clamp(1.0, 65536.0) as usize;
        let inv = n as f64 / (x1 - x0);
        let start = (0..=n + 1)
            .map(|i| {
                let at = x0 + (i as f64 - 1.0) / inv;
                b.partition_point(|&v| v <= at) as u32
            })
            .collect();
        Self { x0, inv, start }
    }

    /// `b.partition_point(|&v| v <= x)`, exactly.
    #[inline]
    fn count_le(&self, b: &[f64], x: f64) -> usize {
        let f = (x - self.x0) * self.inv;
        if !(f >= 0.0 && f < (self.start.len() - 1) as f64) {
            return b.partition_point(|&v| v <= x);
        }
        let mut k = self.start[f as usize] as usize;
        while k < b.len() && b[k] <= x {
            k += 1;
        }
        k
    }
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
        let (x_index, s_index) = (BreakIndex::new(&xb), BreakIndex::new(&sb));
        Self { xb, sb, h, nodes, elements, inv_x, inv_s, x_index, s_index }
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
        let ex = match self.x_index.count_le(&self.xb, p.x) {
            0 => 0,
            k => (k - 1).min(nex - 1),
        };
        let xi = (p.x - self.xb[ex]) * self.inv_x[ex] - 1.0;
        let (h, dh) = self.h_interp_d(ex, xi);
        let s = p.y / h;
        let nez = self.sb.len() - 1;
        let ez = match self.s_index.count_le(&self.sb, s) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The bucketed count is `partition_point` exactly: at every break, a hair either side of it, at
    /// seeded random points over and past the range, and at the non-finite values.
    #[test]
    fn break_index_counts_as_partition_point() {
        for b in [graded_both(-115.5, 115.5, 396, 2.0), graded_top(12, 1.6), uniform(0.0, 1.0, 1)] {
            let index = BreakIndex::new(&b);
            let mut xs = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, b[0] - 1.0, b[b.len() - 1] + 1.0];
            for &v in &b {
                xs.extend([v, v.next_up(), v.next_down()]);
            }
            // A Weyl sequence: every part of the range, deterministic.
            let span = b[b.len() - 1] - b[0];
            let golden = 0.5 * (5f64.sqrt() - 1.0);
            xs.extend((0..20_000).map(|i| b[0] - 0.1 * span + 1.2 * span * (i as f64 * golden).fract()));
            for x in xs {
                assert_eq!(index.count_le(&b, x), b.partition_point(|&v| v <= x), "x = {x}");
            }
        }
    }
}
