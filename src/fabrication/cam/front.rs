//! The simulated machined cavity as the cast lens's front error: the residual (machined minus exact
//! floor) over one dimple cell, as the tracer's [`FrontField`], so a check can trace the as-machined
//! nominal lens (scallops included) next to the ideal one.
//!
//! Frame: the cell's material coordinates (cell centre at the origin, x along the bend), as
//! [`crate::optics::trace`] takes them. The cast part is the cavity's negative, demolded by a half turn
//! about the x axis (base down, front up) and shrunk by `1/cavity_scale`: a lens point `(x, y)` is the
//! mold point `C + s·(x, −y)`, and material left in the cavity (residual `ρ > 0`) is silicone missing
//! from the lens, `δ(x, y) = −ρ/s`.
//!
//! Between the simulation's nodes the residual is bilinear, so its height is within the simulation's
//! stated error of the true one; its gradient (what refraction sees) is the bilinear patch's, which
//! resolves the scallops only as finely as the node spacing does.

use std::sync::Arc;

use glam::DVec2;

use super::Machined;
use crate::optics::trace::{FieldGrid, FrontField};

/// The residual over one cell of the mold, sampled at the simulation's nodes.
#[derive(Debug, Clone)]
pub struct CellFront {
    /// The cell's centre in the mold frame.
    centre: DVec2,
    scale: f64,
    spacing: f64,
    /// Mold position of node `(0, 0)` of the window.
    origin: DVec2,
    nx: usize,
    ny: usize,
    /// Residual at the window's nodes, row-major (mm, > 0: material left).
    residual: Vec<f64>,
    /// Largest and RMS residual over the nodes inside the cell.
    pub max_residual: f64,
    pub rms_residual: f64,
    /// Largest gradient magnitude of `δ` over the window (the bilinear patches' corners bound it).
    pub max_slope: f64,
}

impl CellFront {
    /// The window of cell `(i, j)` of `m`'s cavity (one node beyond the cell on every side).
    pub fn new(m: &Machined, scale: f64, i: u32, j: u32) -> Self {
        let (f, cav) = (&m.simulation.field, &m.cavity);
        let c = cav.field.centre(i, j);
        let half = 0.5 * cav.field.pitch;
        let node = |v: f64, n: usize| ((v / f.spacing - 0.5).floor().max(0.0) as usize).min(n - 1);
        let (i0, i1) = (node(c.x - half, f.nx).saturating_sub(1), (node(c.x + half, f.nx) + 2).min(f.nx - 1));
        let (j0, j1) = (node(c.y - half, f.ny).saturating_sub(1), (node(c.y + half, f.ny) + 2).min(f.ny - 1));
        let (nx, ny) = (i1 - i0 + 1, j1 - j0 + 1);
        let mut residual = Vec::with_capacity(nx * ny);
        let (mut max, mut sum2, mut n) = (f64::NEG_INFINITY, 0.0, 0usize);
        for jj in j0..=j1 {
            for ii in i0..=i1 {
                let p = f.node(ii, jj);
                let r = f.z[jj * f.nx + ii] - cav.floor_z(p.x, p.y);
                residual.push(r);
                if (p.x - c.x).abs() <= half && (p.y - c.y).abs() <= half {
                    max = max.max(r);
                    sum2 += r * r;
                    n += 1;
                }
            }
        }
        let mut out = Self {
            centre: c.truncate(),
            scale,
            spacing: f.spacing,
            origin: f.node(i0, j0),
            nx,
            ny,
            residual,
            max_residual: max,
            rms_residual: (sum2 / n.max(1) as f64).sqrt(),
            max_slope: 0.0,
        };
        // Each bilinear patch's gradient is largest at a corner of it: its edges' differences.
        let mut slope = 0.0f64;
        for jj in 0..ny - 1 {
            for ii in 0..nx - 1 {
                let r = |a: usize, b: usize| out.residual[b * nx + a];
                for (dx, dy) in [
                    (r(ii + 1, jj) - r(ii, jj), r(ii, jj + 1) - r(ii, jj)),
                    (r(ii + 1, jj) - r(ii, jj), r(ii + 1, jj + 1) - r(ii + 1, jj)),
                    (r(ii + 1, jj + 1) - r(ii, jj + 1), r(ii, jj + 1) - r(ii, jj)),
                    (r(ii + 1, jj + 1) - r(ii, jj + 1), r(ii + 1, jj + 1) - r(ii + 1, jj)),
                ] {
                    slope = slope.max(dx.hypot(dy) / out.spacing);
                }
            }
        }
        out.max_slope = slope;
        out
    }

    /// The residual and its mold-frame gradient at mold point `p` (bilinear in the window).
    fn sample(&self, p: DVec2) -> (f64, f64, f64) {
        let fx = ((p.x - self.origin.x) / self.spacing).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((p.y - self.origin.y) / self.spacing).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = ((fx as usize).min(self.nx - 2), (fy as usize).min(self.ny - 2));
        let (u, v) = (fx - i as f64, fy - j as f64);
        let r = |a: usize, b: usize| self.residual[b * self.nx + a];
        let (r00, r10, r01, r11) = (r(i, j), r(i + 1, j), r(i, j + 1), r(i + 1, j + 1));
        let h = (1.0 - v) * ((1.0 - u) * r00 + u * r10) + v * ((1.0 - u) * r01 + u * r11);
        let gx = ((1.0 - v) * (r10 - r00) + v * (r11 - r01)) / self.spacing;
        let gy = ((1.0 - u) * (r01 - r00) + u * (r11 - r10)) / self.spacing;
        (h, gx, gy)
    }

    fn mold_point(&self, x: f64, y: f64) -> DVec2 {
        self.centre + self.scale * DVec2::new(x, -y)
    }

    /// As the tracer's field.
    pub fn field(self) -> Arc<dyn FrontField> {
        Arc::new(self)
    }
}

impl FrontField for CellFront {
    fn height(&self, x: f64, y: f64) -> f64 {
        -self.sample(self.mold_point(x, y)).0 / self.scale
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        // δ(x, y) = −ρ(C + s·(x, −y))/s: ∂δ/∂x = −∂ρ/∂X, ∂δ/∂y = +∂ρ/∂Y.
        let (_, gx, gy) = self.sample(self.mold_point(x, y));
        (-gx, gy)
    }
    /// `sample`'s grid in material coordinates: `f = (mold_point(x, y) − origin)/spacing`, the values
    /// `−ρ/s` (so `∂δ/∂x = −∂ρ/∂X` and `∂δ/∂y = ∂ρ/∂Y`, as `gradient`).
    fn grid(&self) -> Option<FieldGrid> {
        let a = (self.centre - self.origin) / self.spacing;
        let b = DVec2::new(self.scale, -self.scale) / self.spacing;
        let values = self.residual.iter().map(|r| -r / self.scale).collect();
        Some(FieldGrid { a, b, nx: self.nx, ny: self.ny, values })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fabrication::cam::simulate::{HeightField, Roughing, Simulation};
    use crate::fabrication::cam::{cavity::Cavity, CamConfig};
    use crate::spec::Spec;
    use glam::DVec2;

    /// A simulation whose field is the exact floor plus a known plane `a·X + b·Y + c`: the front must
    /// give back `−(a·X + b·Y + c)/s` at the mapped point and the gradient `(−a, b)`.
    #[test]
    fn front_of_a_planar_residual_is_its_mirrored_negative() {
        let spec = Spec::from_toml(
            "[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[material]\nlinear_shrinkage = 0.02\n",
        )
        .unwrap();
        let cavity = Cavity::new(&spec.design());
        let config = CamConfig::new(&spec.job()).unwrap();
        let spacing = 0.05;
        let (nx, ny) = ((cavity.pocket.x / spacing) as usize, (cavity.pocket.y / spacing) as usize);
        let (a, b, c) = (1e-3, -2e-3, 5e-3);
        let mut z = vec![0.0; nx * ny];
        let field0 = HeightField { spacing, nx, ny, z: Vec::new() };
        for j in 0..ny {
            for i in 0..nx {
                let p = field0.node(i, j);
                z[j * nx + i] = cavity.floor_z(p.x, p.y) + a * p.x + b * p.y + c;
            }
        }
        let rough = Roughing { min_left: 0.0, min_left_at: DVec2::ZERO, max_left: 0.0, max_left_at: DVec2::ZERO };
        let simulation = Simulation {
            field: HeightField { z, ..field0 },
            error: 0.0,
            max_gouge: 0.0,
            max_gouge_at: DVec2::ZERO,
            max_residual: 0.0,
            max_residual_at: DVec2::ZERO,
            rms_residual: 0.0,
            max_residual_optical: 0.0,
            max_residual_optical_at: DVec2::ZERO,
            field_band: 0.0,
            max_wall_gouge: 0.0,
            moves: 0,
            roughing: rough,
        };
        let m = Machined { config, cavity, programs: Vec::new(), simulation, chord_gouge: 0.0 };
        let s = spec.cavity_scale();
        let f = CellFront::new(&m, s, 1, 1);
        let centre = cavity.field.centre(1, 1);
        for (x, y) in [(0.0, 0.0), (1.3, -2.1), (-3.0, 2.9)] {
            let (mx, my) = (centre.x + s * x, centre.y - s * y);
            let want = -(a * mx + b * my + c) / s;
            assert!((f.height(x, y) - want).abs() < 1e-12, "({x}, {y}): {} vs {want}", f.height(x, y));
            let (gx, gy) = f.gradient(x, y);
            assert!((gx + a).abs() < 1e-9 && (gy - b).abs() < 1e-9, "({x}, {y}): ({gx}, {gy})");
        }
        assert!((f.max_slope - a.hypot(b)).abs() < 1e-9);
    }
}
