//! glTF 2.0 binary (`.glb`) preview writer: one mesh, one node, one scene, one metallic PBR material.
//!
//! Conventions. glTF is metres and +Y up; [`TriMesh`] is mm and +Z up. Positions are converted to
//! metres *in the data* (so accessor bounds and a viewer's measuring tool read true metres), and the
//! node carries a −90° rotation about X that stands the Z-up part upright without touching the data.
//! Normals are per vertex, area-weighted, and split where neighbouring faces meet at more than the
//! crease angle, so the block's edges and the ridges between dimples stay sharp in a preview.
//!
//! Layout of the binary chunk: positions (f32 × 3), normals (f32 × 3), indices (u32), each tightly
//! packed, every section a multiple of 4 bytes. The JSON chunk is padded with spaces, the binary chunk
//! with zeros (GLB §4.4). Same mesh and options → same bytes: no timestamps, ordered maps only.

use std::io::{self, Write};

use glam::DVec3;
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};

use crate::geometry::mesh::TriMesh;

/// Why a mesh could not be written as GLB.
#[derive(Debug, thiserror::Error)]
pub enum GlbError {
    #[error("writing glb")]
    Io(#[from] io::Error),
    #[error("mesh has no triangles; a glTF accessor cannot be empty")]
    Empty,
    #[error("triangle {triangle} refers to vertex {index}, but the mesh has {len} positions")]
    BadIndex { triangle: usize, index: u32, len: usize },
    #[error("vertex {index} is not finite: {position}")]
    NonFinite { index: usize, position: DVec3 },
    #[error("glb would be {bytes} bytes, over the format's 4 GiB limit")]
    TooLarge { bytes: u64 },
}

/// Appearance and shading of the preview.
#[derive(Debug, Clone, PartialEq)]
pub struct GlbOptions {
    /// Name of the mesh, node and scene (shown in viewers' outlines).
    pub name: String,
    /// Linear RGBA base colour.
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// Faces meeting at more than this angle (degrees) get separate vertex normals.
    pub crease_angle_deg: f64,
}

impl Default for GlbOptions {
    /// Machined aluminium: light grey, fully metallic, moderately rough; 40° creases.
    fn default() -> Self {
        GlbOptions {
            name: "mesh".into(),
            base_color: [0.91, 0.92, 0.92, 1.0],
            metallic: 1.0,
            roughness: 0.35,
            crease_angle_deg: 40.0,
        }
    }
}

const MM_TO_M: f64 = 1e-3;
const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";

/// Writes `mesh` (mm, Z up, CCW from outside) as a self-contained GLB.
pub fn write_glb(mesh: &TriMesh, opts: &GlbOptions, w: &mut impl Write) -> Result<(), GlbError> {
    check(mesh)?;
    let shaded = shade(mesh, opts.crease_angle_deg);
    let n = shaded.positions.len();
    let bin_len = (n * 24 + shaded.indices.len() * 4) as u64; // every section is a multiple of 4

    let root = document(&shaded, opts, bin_len);
    let mut json = serde_json::to_vec(&root).map_err(io::Error::from)?;
    json.resize(json.len().next_multiple_of(4), b' ');

    let total = 12 + 8 + json.len() as u64 + 8 + bin_len;
    let total = u32::try_from(total).map_err(|_| GlbError::TooLarge { bytes: total })?;
    // Streamed rather than assembled: the mold's binary chunk is ~20 MB.
    let mut w = io::BufWriter::with_capacity(1 << 16, w);
    w.write_all(GLB_MAGIC)?;
    w.write_all(&2u32.to_le_bytes())?;
    w.write_all(&total.to_le_bytes())?;
    w.write_all(&(json.len() as u32).to_le_bytes())?;
    w.write_all(CHUNK_JSON)?;
    w.write_all(&json)?;
    w.write_all(&(bin_len as u32).to_le_bytes())?;
    w.write_all(CHUNK_BIN)?;
    for v in shaded.positions.iter().chain(&shaded.normals) {
        for c in v {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for i in &shaded.indices {
        w.write_all(&i.to_le_bytes())?;
    }
    w.flush()?;
    Ok(())
}

fn check(mesh: &TriMesh) -> Result<(), GlbError> {
    if mesh.triangles.is_empty() {
        return Err(GlbError::Empty);
    }
    let len = mesh.positions.len();
    for (triangle, t) in mesh.triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&i| i as usize >= len) {
            return Err(GlbError::BadIndex { triangle, index, len });
        }
    }
    if let Some((index, &position)) = mesh.positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(GlbError::NonFinite { index, position });
    }
    // 24 bytes per vertex at most 3 per triangle, 12 per triangle: reject before allocating.
    let bytes = mesh.triangles.len() as u64 * (3 * 24 + 12);
    if bytes > u32::MAX as u64 {
        return Err(GlbError::TooLarge { bytes });
    }
    Ok(())
}

/// The mesh as written: vertices split at creases, positions in metres.
struct Shaded {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    indices: Vec<u32>,
}

/// Splits each vertex into one output vertex per group of incident faces whose normals are within the
/// crease angle of the group's first face, and gives each the area-weighted normal of its group.
/// Faces are visited in triangle order, so the result is deterministic.
fn shade(mesh: &TriMesh, crease_angle_deg: f64) -> Shaded {
    let cos_crease = crease_angle_deg.to_radians().cos();
    // Cross products: direction is the face normal, length twice the area (the weight).
    let face: Vec<(DVec3, DVec3)> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            (n, n.normalize_or_zero())
        })
        .collect();

    // Corners (triangle * 3 + k) grouped by vertex, in triangle order (CSR).
    let nv = mesh.positions.len();
    let mut start = vec![0usize; nv + 1];
    for t in &mesh.triangles {
        t.iter().for_each(|&i| start[i as usize + 1] += 1);
    }
    for v in 0..nv {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut corners = vec![0usize; start[nv]];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        for (k, &i) in t.iter().enumerate() {
            corners[fill[i as usize]] = ti * 3 + k;
            fill[i as usize] += 1;
        }
    }

    let mut out = Shaded { positions: Vec::new(), normals: Vec::new(), indices: vec![0; mesh.triangles.len() * 3] };
    let mut groups: Vec<(DVec3, DVec3)> = Vec::new(); // (seed unit normal, weighted sum)
    for v in 0..nv {
        groups.clear();
        let base = out.positions.len() as u32;
        for &corner in &corners[start[v]..start[v + 1]] {
            let (n, unit) = face[corner / 3];
            // A zero-area face has no direction: it joins the first group rather than making one.
            let g = match groups.iter().position(|(seed, _)| unit == DVec3::ZERO || seed.dot(unit) >= cos_crease) {
                Some(g) => g,
                None => {
                    groups.push((unit, DVec3::ZERO));
                    groups.len() - 1
                }
            };
            groups[g].1 += n;
            out.indices[corner] = base + g as u32;
        }
        let p = (mesh.positions[v] * MM_TO_M).as_vec3().to_array();
        for &(seed, sum) in &groups {
            // Only degenerate faces here: any unit vector keeps the validator's unit-normal rule.
            let normal = sum.try_normalize().or(seed.try_normalize()).unwrap_or(DVec3::Z);
            out.positions.push(p);
            out.normals.push(normal.as_vec3().to_array());
        }
    }
    out
}

/// Component-wise bounds of f32 triples, as the JSON numbers the validator compares against the data.
fn bounds(values: &[[f32; 3]]) -> (json::Value, json::Value) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for v in values {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    // f32 -> f64 is exact, so the printed numbers parse back to exactly the stored values.
    let arr = |a: [f32; 3]| json::Value::from(a.iter().map(|&x| f64::from(x)).collect::<Vec<_>>());
    (arr(lo), arr(hi))
}

fn document(s: &Shaded, opts: &GlbOptions, bin_len: u64) -> json::Root {
    let asset =
        json::Asset { generator: Some(format!("lensmold {}", env!("CARGO_PKG_VERSION"))), ..json::Asset::default() };
    let mut root = json::Root { asset, ..json::Root::default() };
    let buffer = root.push(json::Buffer {
        byte_length: USize64(bin_len),
        name: None,
        uri: None, // GLB: the binary chunk
        extensions: None,
        extras: Default::default(),
    });
    let n = s.positions.len() as u64;
    let mut view = |offset: u64, len: u64, target| {
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64(len),
            byte_offset: Some(USize64(offset)),
            byte_stride: None, // tightly packed
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: Default::default(),
        })
    };
    let positions_view = view(0, n * 12, json::buffer::Target::ArrayBuffer);
    let normals_view = view(n * 12, n * 12, json::buffer::Target::ArrayBuffer);
    let indices_view = view(n * 24, s.indices.len() as u64 * 4, json::buffer::Target::ElementArrayBuffer);

    let accessor = |view, count, component, type_, min_max: Option<(json::Value, json::Value)>| {
        let (min, max) = min_max.unzip();
        json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        }
    };
    use json::accessor::{ComponentType::*, Type::*};
    // The spec requires min/max on POSITION accessors.
    let positions = root.push(accessor(positions_view, n, F32, Vec3, Some(bounds(&s.positions))));
    let normals = root.push(accessor(normals_view, n, F32, Vec3, None));
    let indices = root.push(accessor(indices_view, s.indices.len() as u64, U32, Scalar, None));

    let material = root.push(json::Material {
        name: Some(format!("{} material", opts.name)),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(opts.base_color),
            metallic_factor: json::material::StrengthFactor(opts.metallic),
            roughness_factor: json::material::StrengthFactor(opts.roughness),
            ..Default::default()
        },
        ..Default::default()
    });
    let primitive = json::mesh::Primitive {
        attributes: [
            (Valid(json::mesh::Semantic::Positions), positions),
            (Valid(json::mesh::Semantic::Normals), normals),
        ]
        .into(),
        extensions: None,
        extras: Default::default(),
        indices: Some(indices),
        material: Some(material),
        mode: Valid(json::mesh::Mode::Triangles),
        targets: None,
    };
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some(opts.name.clone()),
        primitives: vec![primitive],
        weights: None,
    });
    let half = std::f32::consts::FRAC_1_SQRT_2;
    let node = root.push(json::Node {
        mesh: Some(mesh),
        name: Some(opts.name.clone()),
        // −90° about X: (x, y, z) -> (x, z, −y), CAD's +Z up becomes glTF's +Y up.
        rotation: Some(json::scene::UnitQuaternion([-half, 0.0, 0.0, half])),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(opts.name.clone()),
        nodes: vec![node],
    });
    root.scene = Some(scene);
    root
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis-aligned cube of side `s` mm, 8 welded corners, 12 triangles wound outward.
    fn cube(s: f64) -> TriMesh {
        let positions = (0..8).map(|i| DVec3::new((i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2) as f64) * s).collect();
        // Each face as a quad (CCW from outside), split along its first diagonal.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
        TriMesh { positions, triangles }
    }

    /// A regular octahedron with vertices at distance `r` on the axes, wound outward.
    fn octahedron(r: f64) -> TriMesh {
        let positions =
            vec![DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z].into_iter().map(|v| v * r).collect();
        let mut triangles = Vec::new();
        for (x, y) in [(0, 2), (2, 1), (1, 3), (3, 0)] {
            triangles.push([x, y, 4]);
            triangles.push([y, x, 5]);
        }
        TriMesh { positions, triangles }
    }

    struct Parsed {
        root: json::Root,
        bin: Vec<u8>,
        total: usize,
    }

    fn parse(bytes: &[u8]) -> Parsed {
        let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
        assert_eq!(&bytes[0..4], GLB_MAGIC);
        assert_eq!(u32_at(4), 2);
        assert_eq!(u32_at(8), bytes.len(), "declared length");
        let jlen = u32_at(12);
        assert_eq!(&bytes[16..20], CHUNK_JSON);
        assert_eq!(jlen % 4, 0, "JSON chunk aligned");
        let json_bytes = &bytes[20..20 + jlen];
        let root = json::Root::from_slice(json_bytes).expect("JSON chunk parses as glTF");
        let b = 20 + jlen;
        let blen = u32_at(b);
        assert_eq!(&bytes[b + 4..b + 8], CHUNK_BIN);
        assert_eq!(blen % 4, 0, "BIN chunk aligned");
        assert_eq!(b + 8 + blen, bytes.len(), "nothing after the BIN chunk");
        Parsed { root, bin: bytes[b + 8..].to_vec(), total: bytes.len() }
    }

    fn glb(mesh: &TriMesh, opts: &GlbOptions) -> Vec<u8> {
        let mut out = Vec::new();
        write_glb(mesh, opts, &mut out).unwrap();
        out
    }

    fn f32s(bin: &[u8], offset: usize, count: usize) -> Vec<f32> {
        (0..count).map(|i| f32::from_le_bytes(bin[offset + 4 * i..offset + 4 * i + 4].try_into().unwrap())).collect()
    }

    #[test]
    fn cube_splits_every_corner_into_three_flat_vertices() {
        let p = parse(&glb(&cube(10.0), &GlbOptions::default()));
        let r = &p.root;
        assert_eq!((r.meshes.len(), r.nodes.len(), r.scenes.len(), r.materials.len()), (1, 1, 1, 1));
        assert_eq!(r.accessors.len(), 3);
        // 8 corners x 3 faces meeting at 90° > 40°: 24 vertices, 12 triangles.
        assert_eq!(r.accessors[0].count.0, 24);
        assert_eq!(r.accessors[1].count.0, 24);
        assert_eq!(r.accessors[2].count.0, 36);
        assert_eq!(p.bin.len(), 24 * 24 + 36 * 4);
        assert_eq!(r.buffers[0].byte_length.0 as usize, p.bin.len());
        // Positions in metres: 10 mm is 0.01 m.
        let f = |x: f64| json::Value::from(vec![x; 3]);
        assert_eq!(r.accessors[0].min, Some(f(0.0)));
        assert_eq!(r.accessors[0].max, Some(f(f64::from(0.01f32))));
        // Every normal is one of the six axis directions.
        let normals = f32s(&p.bin, 24 * 12, 24 * 3);
        for n in normals.chunks(3) {
            assert_eq!(n.iter().filter(|c| c.abs() == 1.0).count(), 1, "{n:?}");
            assert_eq!(n.iter().filter(|c| **c == 0.0).count(), 2, "{n:?}");
        }
    }

    #[test]
    fn smooth_normals_of_an_octahedron_are_radial() {
        // At a vertex, neighbouring face normals are 70.53° apart and opposite ones 109.47°: with a 120°
        // crease every vertex stays one vertex, and by symmetry its normal is the direction to it.
        let mesh = octahedron(5.0);
        let opts = GlbOptions { crease_angle_deg: 120.0, ..Default::default() };
        let p = parse(&glb(&mesh, &opts));
        assert_eq!(p.root.accessors[0].count.0, 6);
        let pos = f32s(&p.bin, 0, 18);
        let nor = f32s(&p.bin, 6 * 12, 18);
        for (v, n) in pos.chunks(3).zip(nor.chunks(3)) {
            for k in 0..3 {
                assert!((n[k] - v[k] / 0.005).abs() < 1e-6, "normal {n:?} at {v:?}");
            }
        }
        // At 40° the same mesh is faceted: 4 faces meet at each of the 6 vertices.
        let flat = parse(&glb(&mesh, &GlbOptions::default()));
        assert_eq!(flat.root.accessors[0].count.0, 24);
    }

    #[test]
    fn indices_reproduce_the_input_triangles() {
        let mesh = cube(10.0);
        let p = parse(&glb(&mesh, &GlbOptions::default()));
        let n = p.root.accessors[0].count.0 as usize;
        let pos = f32s(&p.bin, 0, n * 3);
        let idx: Vec<u32> = p.bin[n * 24..].chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
        for (t, out) in mesh.triangles.iter().zip(idx.chunks(3)) {
            for (&i, &o) in t.iter().zip(out) {
                let want = mesh.positions[i as usize] * MM_TO_M;
                let got = DVec3::new(
                    pos[3 * o as usize] as f64,
                    pos[3 * o as usize + 1] as f64,
                    pos[3 * o as usize + 2] as f64,
                );
                assert!((got - want).length() < 1e-9, "corner of {t:?}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn document_passes_gltf_json_validation() {
        let p = parse(&glb(&octahedron(3.0), &GlbOptions { name: "mold".into(), ..Default::default() }));
        let mut errors = Vec::new();
        json::validation::Validate::validate(&p.root, &p.root, json::Path::new, &mut |path, err| {
            errors.push(format!("{}: {err:?}", path()))
        });
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(p.root.nodes[0].name.as_deref(), Some("mold"));
        assert_eq!(p.root.scene.map(|s| s.value()), Some(0));
        assert!(p.total.is_multiple_of(4));
    }

    #[test]
    fn same_mesh_same_bytes() {
        let mesh = octahedron(2.0);
        assert_eq!(glb(&mesh, &GlbOptions::default()), glb(&mesh, &GlbOptions::default()));
    }

    #[test]
    fn degenerate_faces_still_get_unit_normals() {
        let mut mesh = cube(1.0);
        mesh.positions.push(DVec3::new(2.0, 0.0, 0.0));
        mesh.triangles.push([8, 8, 8]); // zero area, a vertex of its own
        let p = parse(&glb(&mesh, &GlbOptions::default()));
        let n = p.root.accessors[1].count.0 as usize;
        for v in f32s(&p.bin, n * 12, n * 3).chunks(3) {
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!((len - 1.0).abs() < 1e-6, "{v:?}");
        }
    }

    #[test]
    fn rejects_what_glb_cannot_hold() {
        let mut out = Vec::new();
        assert!(matches!(write_glb(&TriMesh::default(), &GlbOptions::default(), &mut out), Err(GlbError::Empty)));
        let mut bad = cube(1.0);
        bad.triangles[3] = [0, 1, 9];
        let err = write_glb(&bad, &GlbOptions::default(), &mut out).unwrap_err();
        assert!(matches!(err, GlbError::BadIndex { triangle: 3, index: 9, len: 8 }), "{err}");
        let mut nan = cube(1.0);
        nan.positions[5].y = f64::NAN;
        assert!(matches!(write_glb(&nan, &GlbOptions::default(), &mut out), Err(GlbError::NonFinite { index: 5, .. })));
        assert!(out.is_empty(), "nothing written on error");
    }
}
