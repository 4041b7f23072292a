//! The glB writer judged by the Khronos glTF validator: 0 errors and 0 warnings on hand-built meshes
//! and on a real (small) mold, with the vertex and triangle counts the validator itself extracts.

use glam::DVec3;
use lensmold::export::gltf::{write_glb, GlbOptions};
use lensmold::geometry::mesh::TriMesh;

use crate::cli_util::Dir;
use crate::interop::{num, run_check_glb};

/// A 10 mm cube: 8 welded corners, 12 triangles wound outward.
fn cube() -> TriMesh {
    let positions = (0..8).map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64) * 10.0).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    TriMesh { positions, triangles: quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect() }
}

/// An octahedron subdivided `levels` times and pushed onto a sphere of radius `r`: a smooth mesh
/// (no crease splits) with 8 * 4^levels triangles and 4^(levels+1) + 2 vertices.
fn sphere(r: f64, levels: u32) -> TriMesh {
    let mut m = TriMesh {
        positions: vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z],
        triangles: [(0, 2), (2, 1), (1, 3), (3, 0)].iter().flat_map(|&(x, y)| [[x, y, 4], [y, x, 5]]).collect(),
    };
    for _ in 0..levels {
        let mut mid = std::collections::BTreeMap::new();
        let mut tris = Vec::new();
        for [a, b, c] in std::mem::take(&mut m.triangles) {
            let mut midpoint = |i: u32, j: u32| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    m.positions.push((m.positions[i as usize] + m.positions[j as usize]).normalize());
                    m.positions.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
            tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        m.triangles = tris;
    }
    m.positions.iter_mut().for_each(|p| *p *= r);
    m
}

fn validate(mesh: &TriMesh, opts: &GlbOptions) -> serde_json::Value {
    let dir = Dir::new();
    let mut bytes = Vec::new();
    write_glb(mesh, opts, &mut bytes).unwrap();
    let r = run_check_glb(&dir.create("m.glb", bytes));
    assert_eq!(r["numErrors"], 0, "{r:#}");
    assert_eq!(r["numWarnings"], 0, "{r:#}");
    r
}

/// Vertices as the validator counted them.
fn vertices(r: &serde_json::Value) -> f64 {
    num(&r["info"], "totalVertexCount")
}

#[test]
fn khronos_validator_accepts_a_cube() {
    let r = validate(&cube(), &GlbOptions { name: "cube".into(), ..Default::default() });
    // Flat shading: each corner split three ways.
    assert_eq!(r["info"]["totalVertexCount"], 24, "{r:#}");
    assert_eq!(r["info"]["totalTriangleCount"], 12, "{r:#}");
    assert_eq!(r["info"]["materialCount"], 1);
    assert_eq!(r["info"]["hasDefaultScene"], true);
}

#[test]
fn khronos_validator_accepts_a_smooth_sphere() {
    let r = validate(&sphere(7.5, 4), &GlbOptions::default());
    // Neighbouring faces are a few degrees apart, far below the 40° crease: nothing is split.
    assert_eq!(vertices(&r), 4f64.powi(5) + 2.0, "{r:#}");
    assert_eq!(r["info"]["totalTriangleCount"], 8 * 4u32.pow(4), "{r:#}");
}

#[test]
fn khronos_validator_accepts_a_small_mold() {
    let spec = lensmold::spec::Spec::from_toml(
        "name = \"glb\"\n[array]\nrows = 2\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n",
    )
    .unwrap();
    let t = lensmold::geometry::tessellate::mold_mesh(&spec.design(), 0.02).unwrap();
    let r = validate(&t.mesh, &GlbOptions { name: "mold".into(), ..Default::default() });
    assert_eq!(r["info"]["totalTriangleCount"], t.mesh.triangles.len(), "{r:#}");
    // Crease splitting only ever adds vertices.
    assert!(vertices(&r) >= t.mesh.positions.len() as f64, "{r:#}");
}
