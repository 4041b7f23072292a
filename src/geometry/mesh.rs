//! Indexed triangle meshes: the tessellated form of a B-rep, welded (one index per distinct point),
//! triangles wound counter-clockwise seen from outside the solid.

use glam::DVec3;

/// A welded, indexed triangle mesh in mm.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub positions: Vec<DVec3>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Axis-aligned bounds `(min, max)`; `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
    }

    /// Enclosed volume by the divergence theorem (exact for the mesh; positive for outward winding).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Area-weighted vertex normals (unit length), for previews.
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let fnorm = (b - a).cross(c - a);
            for &i in t {
                n[i as usize] += fnorm;
            }
        }
        n.into_iter().map(|v| v.normalize_or_zero()).collect()
    }
}
