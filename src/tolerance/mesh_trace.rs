//! Does the exported `lens-array.stl` trace like the exact lens? The STL's facets over the centre cell
//! become a [`FrontField`] (the facet plane's height minus the sphere's, and its gradient: flat facet
//! normals, which is what an STL is), carried by the tracer's exact front (Newton on the mapped
//! surface) next to the same front without it, on one support with one seed (common random numbers).
//! The bent facets are the flat ones' material points mapped by the deformation (a facet's image is
//! then slightly curved; the STL has no bent state to compare with).
//!
//! The bound the mesh deviation implies: a facet whose chord leaves the sphere by at most `δ` spans
//! `L = √(8Rδ)` and tilts from the sphere's normal by up to `L/(2R) = √(2δ/R)` at its edge; refraction
//! into index `η` turns that into an object-side ray-direction error of up to `(η − 1)·√(2δ/R)`, which
//! bounds how far a footprint edge can move at infinity (and, as an angle from `o`, by eq 1's factor at
//! a finite distance) — a worst case over every ray; the 85 % width moves far less.

use std::sync::Arc;

use glam::DVec3;

use crate::geometry::cell::LensCell;
use crate::optics::trace::FrontField;

/// The front facets of one cell of a triangle soup, as a height field over the cell (local
/// coordinates, the cell centre at the origin) minus the sphere.
#[derive(Debug)]
pub struct FacetField {
    cell: LensCell,
    /// Triangles projected on the cell: vertices (x, y, z) local.
    tris: Vec<[DVec3; 3]>,
    /// Uniform buckets over the cell: triangle indices touching each.
    buckets: Vec<Vec<u32>>,
    n: usize,
}

/// Buckets per side of the lookup grid.
const BUCKETS: usize = 64;

impl FacetField {
    /// From STL triangles (mm, lens-array frame) the front facets over the cell centred at
    /// `(cx, cy)`: upward-facing triangles whose centroid lies in the cell.
    pub fn new(triangles: &[[DVec3; 3]], cell: LensCell, cx: f64, cy: f64) -> Self {
        let w = cell.pitch();
        let half = 0.5 * w;
        let mut tris = Vec::new();
        for t in triangles {
            let [a, b, c] = t.map(|p| p - DVec3::new(cx, cy, 0.0));
            let n = (b - a).cross(c - a);
            let g = (a + b + c) / 3.0;
            if n.z > 1e-3 * n.length() && g.x.abs() <= half && g.y.abs() <= half && g.z > 0.5 * cell.thickness() {
                tris.push([a, b, c]);
            }
        }
        let n = BUCKETS;
        let mut buckets = vec![Vec::new(); n * n];
        let cellof = |v: f64| (((v + half) / w * n as f64).floor() as isize).clamp(0, n as isize - 1) as usize;
        for (k, t) in tris.iter().enumerate() {
            let (x0, x1) = (
                t.iter().map(|p| p.x).fold(f64::INFINITY, f64::min),
                t.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max),
            );
            let (y0, y1) = (
                t.iter().map(|p| p.y).fold(f64::INFINITY, f64::min),
                t.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max),
            );
            for i in cellof(x0)..=cellof(x1) {
                for j in cellof(y0)..=cellof(y1) {
                    buckets[j * n + i].push(k as u32);
                }
            }
        }
        Self { cell, tris, buckets, n }
    }

    /// Number of front facets found over the cell.
    pub fn facets(&self) -> usize {
        self.tris.len()
    }

    /// The facet plane over `(x, y)`: height and gradient, or `None` off every facet.
    fn facet(&self, x: f64, y: f64) -> Option<(f64, f64, f64)> {
        let w = self.cell.pitch();
        let half = 0.5 * w;
        let idx = |v: f64| (((v + half) / w * self.n as f64).floor() as isize).clamp(0, self.n as isize - 1) as usize;
        for &k in &self.buckets[idx(y) * self.n + idx(x)] {
            let [a, b, c] = self.tris[k as usize];
            let (v0, v1) = (b - a, c - a);
            let det = v0.x * v1.y - v0.y * v1.x;
            if det.abs() < 1e-300 {
                continue;
            }
            let (px, py) = (x - a.x, y - a.y);
            let u = (px * v1.y - py * v1.x) / det;
            let v = (v0.x * py - v0.y * px) / det;
            if u >= -1e-12 && v >= -1e-12 && u + v <= 1.0 + 1e-12 {
                let z = a.z + u * v0.z + v * v1.z;
                // The plane's gradient from its normal.
                let nrm = v0.cross(v1);
                return Some((z, -nrm.x / nrm.z, -nrm.y / nrm.z));
            }
        }
        None
    }
}

impl FrontField for FacetField {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.facet(x, y).map_or(0.0, |(z, _, _)| z - self.cell.front_z(x, y))
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let Some((_, gx, gy)) = self.facet(x, y) else { return (0.0, 0.0) };
        let r = self.cell.radius();
        let root = (r * r - x * x - y * y).max(1e-300).sqrt();
        // ∇front_z = −(x, y)/√(R² − ρ²).
        (gx + x / root, gy + y / root)
    }
}

/// The largest object-side ray-direction error (rad) facets within `deviation` of a sphere of radius
/// `radius` can cause through a surface of index `eta` (module doc).
pub fn facet_direction_bound(deviation: f64, radius: f64, eta: f64) -> f64 {
    (eta - 1.0) * (2.0 * deviation / radius).sqrt()
}

/// The facet field as the tracer's `Arc<dyn FrontField>`.
pub fn field(f: FacetField) -> Arc<dyn FrontField> {
    Arc::new(f)
}
