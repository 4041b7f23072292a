//! Binary STL writer (via `stl_io`): one facet per triangle, f32 coordinates in mm, facet normals
//! from the winding (outward for our meshes), the 80-byte header left zero so files are reproducible.

use std::io::{self, Write};

use crate::geometry::mesh::TriMesh;

pub fn write_stl(mesh: &TriMesh, w: &mut impl Write) -> io::Result<()> {
    let tris = mesh.triangles.iter().map(|t| {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_vec3());
        let n = (b - a).cross(c - a).normalize_or_zero();
        stl_io::Triangle {
            normal: stl_io::Normal::new(n.to_array()),
            vertices: [a, b, c].map(|p| stl_io::Vertex::new(p.to_array())),
        }
    });
    stl_io::write_stl(w, tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn round_trips_through_stl_io_reader() {
        let mesh = TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let mut buf = Vec::new();
        write_stl(&mesh, &mut buf).unwrap();
        assert_eq!(buf.len(), 84 + 50 * 4);
        let back = stl_io::read_stl(&mut std::io::Cursor::new(&buf)).unwrap();
        assert_eq!(back.faces.len(), 4);
        assert_eq!(back.vertices.len(), 4, "reader welds shared corners");
        // Facet normal of the base triangle points down (outward).
        let mut r = std::io::Cursor::new(&buf);
        let tris: Vec<_> = stl_io::create_stl_reader(&mut r).unwrap().map(|t| t.unwrap()).collect();
        assert_eq!(tris[0].normal.0, [0.0, 0.0, -1.0]);
        assert!((mesh.volume() - 1.0 / 6.0).abs() < 1e-15);
    }
}
