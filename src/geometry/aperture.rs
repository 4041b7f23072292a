//! The aperture sheet: the opaque plate glued under the lens array's base, one through-hole under
//! each lens axis. Exact B-rep (planes and cylinders, no booleans) and a welded mesh whose deviation
//! from the exact hole walls is measured.
//!
//! Frame: the lens-array frame. The sheet spans `[0, cols·w] × [0, rows·w]` and `z ∈ [−t, 0]`
//! (glued under the base plane `z = 0`); hole axes at `((i+½)w, (j+½)w)`, the lens axes of the cured
//! part. The cured (post-shrinkage) pitch is the array's `w`: the mold is what carries the scale.
//! Holes here have the finished diameter; kerf compensation belongs to cut files only.

use glam::{DVec2, DVec3};

use super::brep::{Curve, EdgeUse, Face, Solid, Surface};
use super::design::Design;
use super::mesh::TriMesh;
use super::tessellate::Tessellation;

/// Layout of the sheet in the lens-array frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetLayout {
    /// Extent in x and y; the sheet's corner is the origin.
    pub size: DVec2,
    pub thickness: f64,
    /// Finished hole radius (`hole_diameter / 2`).
    pub hole_radius: f64,
    /// Hole centres, row-major from the `(0, 0)` corner (x fastest).
    pub centres: Vec<DVec2>,
}

pub fn sheet_layout(design: &Design) -> SheetLayout {
    let (a, p) = (&design.array, &design.sheet);
    let w = a.cell.pitch();
    let centres = (0..a.rows)
        .flat_map(|j| (0..a.cols).map(move |i| DVec2::new((i as f64 + 0.5) * w, (j as f64 + 0.5) * w)))
        .collect();
    SheetLayout {
        size: DVec2::new(a.cols as f64 * w, a.rows as f64 * w),
        thickness: p.thickness,
        hole_radius: 0.5 * p.hole_diameter,
        centres,
    }
}

/// Exact volume of the plate (mm³): the slab minus the cylinders, `(W·H − n·π·r²)·t`.
pub fn plate_volume(design: &Design) -> f64 {
    let l = sheet_layout(design);
    (l.size.x * l.size.y - l.centres.len() as f64 * std::f64::consts::PI * l.hole_radius.powi(2)) * l.thickness
}

fn fwd(edge: u32) -> EdgeUse {
    EdgeUse { edge, forward: true }
}
fn rev(edge: u32) -> EdgeUse {
    EdgeUse { edge, forward: false }
}

/// The plate as one closed solid: top and bottom planes (each with one inner loop per hole), four
/// side planes, and one cylindrical face per hole.
///
/// Each hole wall is a single face bounded by its full top circle, a vertical seam line, its full
/// bottom circle and the seam again in the other direction — the seam-edge form OpenCASCADE itself
/// uses for a closed cylinder, which also satisfies [`Solid::check`] (every edge once each way).
/// The circles start and end at one vertex at angle 0 (`+x` from the axis).
pub fn plate_solid(design: &Design) -> Solid {
    let l = sheet_layout(design);
    let (w, h, t, r) = (l.size.x, l.size.y, l.thickness, l.hole_radius);
    let mut s = Solid::default();
    let rect = |s: &mut Solid, z: f64| -> [u32; 4] {
        [
            s.add_vertex(DVec3::new(0.0, 0.0, z)),
            s.add_vertex(DVec3::new(w, 0.0, z)),
            s.add_vertex(DVec3::new(w, h, z)),
            s.add_vertex(DVec3::new(0.0, h, z)),
        ]
    };
    let o = rect(&mut s, 0.0);
    let d = rect(&mut s, -t);
    let top: Vec<u32> = (0..4).map(|i| s.add_line(o[i], o[(i + 1) % 4])).collect();
    let up: Vec<u32> = (0..4).map(|i| s.add_line(d[i], o[i])).collect();
    let bot: Vec<u32> = (0..4).map(|i| s.add_line(d[i], d[(i + 1) % 4])).collect();

    let mut top_loops = vec![vec![fwd(top[0]), fwd(top[1]), fwd(top[2]), fwd(top[3])]];
    let mut bot_loops = vec![vec![rev(bot[3]), rev(bot[2]), rev(bot[1]), rev(bot[0])]];
    let mut walls = Vec::with_capacity(l.centres.len());
    for c in &l.centres {
        let vt = s.add_vertex(DVec3::new(c.x + r, c.y, 0.0));
        let vb = s.add_vertex(DVec3::new(c.x + r, c.y, -t));
        // Both circles counter-clockwise about +z, so each edge is one full turn from its vertex.
        let circle =
            |z: f64| Curve::Circle { centre: DVec3::new(c.x, c.y, z), axis: DVec3::Z, ref_dir: DVec3::X, radius: r };
        let ct = s.add_edge(vt, vt, circle(0.0));
        let cb = s.add_edge(vb, vb, circle(-t));
        let seam = s.add_edge(vb, vt, Curve::Line { origin: DVec3::new(c.x + r, c.y, -t), dir: DVec3::Z });
        // Seen from outside (from the hole's axis) the wall's interior lies below the top circle
        // walked counter-clockwise about +z, and above the bottom circle walked clockwise.
        walls.push(Face {
            surface: Surface::Cylinder {
                origin: DVec3::new(c.x, c.y, -t),
                axis: DVec3::Z,
                ref_dir: DVec3::X,
                radius: r,
            },
            // Material is outside the cylinder: the solid's outward normal points at the axis.
            same_sense: false,
            loops: vec![vec![fwd(ct), rev(seam), rev(cb), fwd(seam)]],
        });
        // A hole in the top face runs clockwise seen from +z; in the bottom face, clockwise seen from −z.
        top_loops.push(vec![rev(ct)]);
        bot_loops.push(vec![fwd(cb)]);
    }
    let plane = |origin: DVec3, normal: DVec3| {
        let ref_dir = if normal.z.abs() > 0.9 { DVec3::X } else { DVec3::Z };
        Surface::Plane { origin, normal, ref_dir }
    };
    let (o0, o2) = (DVec3::new(0.0, 0.0, -t), DVec3::new(w, h, -t));
    s.faces.push(Face { surface: plane(DVec3::ZERO, DVec3::Z), same_sense: true, loops: top_loops });
    s.faces.push(Face { surface: plane(o0, -DVec3::Z), same_sense: true, loops: bot_loops });
    for (k, normal) in [(0usize, -DVec3::Y), (1, DVec3::X), (2, DVec3::Y), (3, -DVec3::X)] {
        let origin = if (1..=2).contains(&k) { o2 } else { o0 };
        let lp = vec![fwd(bot[k]), fwd(up[(k + 1) % 4]), rev(top[k]), rev(up[k])];
        s.faces.push(Face { surface: plane(origin, normal), same_sense: true, loops: vec![lp] });
    }
    s.faces.extend(walls);
    s
}

/// Count of faces whose surface is a cylinder.
pub fn cylinder_faces(solid: &Solid) -> usize {
    solid.faces.iter().filter(|f| matches!(f.surface, Surface::Cylinder { .. })).count()
}

/// Segments of an inscribed polygon whose chord sagitta `r·(1 − cos(π/m))` is at most
/// `max_deviation`: the smallest multiple of 4 (so the polygon keeps the grid's mirror symmetries),
/// at least 8.
pub fn hole_segments(radius: f64, max_deviation: f64) -> u32 {
    let half_angle = (1.0 - (max_deviation / radius).min(1.0)).acos();
    let m = (std::f64::consts::PI / half_angle).ceil().max(8.0) as u32;
    m.div_ceil(4) * 4
}

/// The exact enclosed volume of the mesh [`plate_mesh`] builds with `m` segments per hole: the
/// slab minus `n` regular `m`-gons of circumradius `r`, `(W·H − n·(m/2)·r²·sin(2π/m))·t`.
pub fn plate_mesh_volume(design: &Design, m: u32) -> f64 {
    let l = sheet_layout(design);
    let polygon = 0.5 * m as f64 * l.hole_radius.powi(2) * (std::f64::consts::TAU / m as f64).sin();
    (l.size.x * l.size.y - l.centres.len() as f64 * polygon) * l.thickness
}

/// Why the plate could not be meshed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlateMeshError {
    #[error("earcut returned {triangles} triangles for a cell with a {segments}-gon hole; expected {expected}")]
    Triangulation { segments: u32, triangles: usize, expected: usize },
    #[error(
        "no hole polygon up to {segments} segments keeps the walls within {max_deviation} mm (measured {measured} mm)"
    )]
    Unreachable { segments: u32, max_deviation: f64, measured: f64 },
}

/// Triangulation of one cell's top face — the square `[0, w]²` minus the hole polygon — by earcut, as
/// index triples into `[corner0..corner3, hole0..hole(m−1)]`, each counter-clockwise seen from +z.
/// All cells are congruent, so one template serves the whole sheet.
fn cell_template(w: f64, r: f64, m: u32) -> Result<Vec<[usize; 3]>, PlateMeshError> {
    let mut pts: Vec<[f64; 2]> = vec![[0.0, 0.0], [w, 0.0], [w, w], [0.0, w]];
    pts.extend(hole_ring(DVec2::splat(0.5 * w), r, m).map(|p| p.to_array()));
    let mut tris: Vec<u32> = Vec::new();
    earcut::Earcut::new().earcut(pts.iter().copied(), &[4u32], &mut tris);
    // A polygon of n vertices with h holes triangulates into n + 2h − 2 triangles: here m + 4.
    let expected = m as usize + 4;
    if tris.len() != 3 * expected {
        return Err(PlateMeshError::Triangulation { segments: m, triangles: tris.len() / 3, expected });
    }
    Ok(tris
        .chunks(3)
        .map(|c| {
            let [a, b, q] = [c[0] as usize, c[1] as usize, c[2] as usize];
            let (pa, pb, pq) = (DVec2::from(pts[a]), DVec2::from(pts[b]), DVec2::from(pts[q]));
            // earcut does not promise a winding: orient each triangle counter-clockwise.
            if (pb - pa).perp_dot(pq - pa) >= 0.0 {
                [a, b, q]
            } else {
                [a, q, b]
            }
        })
        .collect())
}

/// Vertices of the inscribed `m`-gon of a hole, counter-clockwise from angle 0.
fn hole_ring(c: DVec2, r: f64, m: u32) -> impl Iterator<Item = DVec2> {
    (0..m).map(move |k| {
        let a = std::f64::consts::TAU * k as f64 / m as f64;
        c + r * DVec2::new(a.cos(), a.sin())
    })
}

/// Exact largest distance of the vertical wall triangles (`walls`, a range of `mesh.triangles`) from
/// their holes' cylinders, on the f32 coordinates STL stores. A vertical triangle's distance from a
/// vertical cylinder depends only on its projection, a chord: nearest the axis at the point of the
/// chord closest to it, farthest at an end.
fn wall_deviation(mesh: &TriMesh, walls: std::ops::Range<usize>, m: usize, l: &SheetLayout) -> f64 {
    let r = l.hole_radius;
    let mut worst = 0.0f64;
    for (k, t) in mesh.triangles[walls].iter().enumerate() {
        let c = l.centres[k / (2 * m)];
        let p = t.map(|i| mesh.positions[i as usize].as_vec3().as_dvec3().truncate() - c);
        for (a, b) in [(p[0], p[1]), (p[1], p[2]), (p[2], p[0])] {
            let ab = b - a;
            let s = if ab.length_squared() > 0.0 { (-a.dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
            let near = (a + s * ab).length();
            worst = worst.max(r - near).max(a.length() - r).max(b.length() - r);
        }
    }
    worst
}

/// The plate as a welded, outward-wound triangle mesh whose hole walls are within `max_deviation`
/// of the exact cylinders (measured). `divisions` in the result is the segment count per hole.
///
/// Vertices: the `(cols+1)(rows+1)` grid corners and every hole's `m`-gon, once at `z = 0` and once
/// at `z = −t`. Each cell's top and bottom are the earcut template; the side walls are strips over
/// the grid points on the outline, so no T-junctions arise where cells meet.
pub fn plate_mesh(design: &Design, max_deviation: f64) -> Result<Tessellation, PlateMeshError> {
    let l = sheet_layout(design);
    let mut m = hole_segments(l.hole_radius, max_deviation);
    loop {
        let mesh = plate_mesh_with(design, &l, m)?;
        let walls_start = mesh.triangles.len() - 2 * m as usize * l.centres.len();
        let measured = wall_deviation(&mesh, walls_start..mesh.triangles.len(), m as usize, &l);
        if measured <= max_deviation {
            return Ok(Tessellation { mesh, divisions: m, max_deviation, measured_deviation: measured });
        }
        // Only f32 rounding can push a sagitta-sized polygon over the bound; refine and re-measure.
        if m >= 1 << 16 {
            return Err(PlateMeshError::Unreachable { segments: m, max_deviation, measured });
        }
        m += 4;
    }
}

fn plate_mesh_with(design: &Design, l: &SheetLayout, m: u32) -> Result<TriMesh, PlateMeshError> {
    let (a, t, r) = (&design.array, l.thickness, l.hole_radius);
    let w = a.cell.pitch();
    let (nx, ny) = (a.cols as usize, a.rows as usize);
    let template = cell_template(w, r, m)?;
    let mu = m as usize;
    let grid = (nx + 1) * (ny + 1);
    let per_level = grid + l.centres.len() * mu;
    let mut mesh = TriMesh::default();
    mesh.positions.reserve(2 * per_level);
    for z in [0.0, -t] {
        for j in 0..=ny {
            for i in 0..=nx {
                mesh.positions.push(DVec3::new(i as f64 * w, j as f64 * w, z));
            }
        }
        for c in &l.centres {
            mesh.positions.extend(hole_ring(*c, r, m).map(|p| p.extend(z)));
        }
    }
    let corner = |i: usize, j: usize, level: usize| (level * per_level + j * (nx + 1) + i) as u32;
    let hole = |cell: usize, k: usize, level: usize| (level * per_level + grid + cell * mu + k % mu) as u32;
    mesh.triangles.reserve(2 * l.centres.len() * (mu + 4) + 4 * (nx + ny) + 2 * l.centres.len() * mu);
    for j in 0..ny {
        for i in 0..nx {
            let cell = j * nx + i;
            let corners = [corner(i, j, 0), corner(i + 1, j, 0), corner(i + 1, j + 1, 0), corner(i, j + 1, 0)];
            for level in 0..2 {
                let idx =
                    |v: usize| if v < 4 { corners[v] + (level * per_level) as u32 } else { hole(cell, v - 4, level) };
                for &[p, q, s] in &template {
                    // Top faces up (+z), bottom faces down: the same triangles, reversed.
                    mesh.triangles.push(if level == 0 { [idx(p), idx(q), idx(s)] } else { [idx(p), idx(s), idx(q)] });
                }
            }
        }
    }
    // Side walls: south and north run along x, east and west along y.
    let strip = |mesh: &mut TriMesh, pts: &[(usize, usize)], outward_ccw: bool| {
        for k in 0..pts.len() - 1 {
            let ((i0, j0), (i1, j1)) = (pts[k], pts[k + 1]);
            let (b0, b1, t0, t1) = (corner(i0, j0, 1), corner(i1, j1, 1), corner(i0, j0, 0), corner(i1, j1, 0));
            if outward_ccw {
                mesh.triangles.extend([[b0, b1, t1], [b0, t1, t0]]);
            } else {
                mesh.triangles.extend([[b1, b0, t0], [b1, t0, t1]]);
            }
        }
    };
    let south: Vec<(usize, usize)> = (0..=nx).map(|i| (i, 0)).collect();
    let north: Vec<(usize, usize)> = (0..=nx).map(|i| (i, ny)).collect();
    let east: Vec<(usize, usize)> = (0..=ny).map(|j| (nx, j)).collect();
    let west: Vec<(usize, usize)> = (0..=ny).map(|j| (0, j)).collect();
    strip(&mut mesh, &south, true);
    strip(&mut mesh, &east, true);
    strip(&mut mesh, &north, false);
    strip(&mut mesh, &west, false);
    // Hole walls last (wall_deviation reads them as the final 2·m·n triangles): normals toward the axis.
    for cell in 0..l.centres.len() {
        for k in 0..mu {
            let (t0, t1, b0, b1) = (hole(cell, k, 0), hole(cell, k + 1, 0), hole(cell, k, 1), hole(cell, k + 1, 1));
            mesh.triangles.extend([[t0, t1, b1], [t0, b1, b0]]);
        }
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;
    use std::collections::HashMap;

    fn design(extra: &str) -> Design {
        Spec::from_toml(&format!("[array]\nrows = 3\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{extra}"))
            .unwrap()
            .design()
    }

    #[test]
    fn plate_is_closed_with_genus_n() {
        let s = plate_solid(&design(""));
        s.check(1e-12).unwrap();
        assert_eq!(cylinder_faces(&s), 12);
        assert_eq!(s.faces.len(), 6 + 12);
        // Euler–Poincaré with inner loops: V − E + F − (L − F) = 2(1 − genus), genus = holes.
        let loops: usize = s.faces.iter().map(|f| f.loops.len()).sum();
        let chi = s.vertices.len() as i64 - s.edges.len() as i64 + 2 * s.faces.len() as i64 - loops as i64;
        assert_eq!(chi, 2 * (1 - 12));
    }

    #[test]
    fn segments_meet_the_sagitta_bound_and_no_fewer() {
        for (r, dev) in [(0.25, 0.005), (0.25, 0.0005), (1.0, 0.01), (3.0, 0.002)] {
            let m = hole_segments(r, dev);
            let sag = |m: u32| r * (1.0 - (std::f64::consts::PI / m as f64).cos());
            assert!(m.is_multiple_of(4) && m >= 8);
            assert!(sag(m) <= dev, "r {r} dev {dev}: m {m} sagitta {}", sag(m));
            assert!(m == 8 || sag(m - 4) > dev, "r {r} dev {dev}: {} would do", m - 4);
        }
    }

    #[test]
    fn mesh_is_closed_with_polygon_volume_and_measured_sagitta() {
        let d = design("[aperture]\nhole_diameter = 1.2\nsheet_thickness = 1.5\n");
        for dev in [0.02, 0.005, 0.001] {
            let t = plate_mesh(&d, dev).unwrap();
            let mut count: HashMap<(u32, u32), i32> = HashMap::new();
            for tri in &t.mesh.triangles {
                for k in 0..3 {
                    *count.entry((tri[k], tri[(k + 1) % 3])).or_default() += 1;
                }
            }
            for (&(a, b), &c) in &count {
                assert_eq!(c, 1, "directed edge {a}->{b} used {c} times");
                assert_eq!(count.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite");
            }
            let m = t.divisions;
            let v = t.mesh.volume();
            let expect = plate_mesh_volume(&d, m);
            assert!((v - expect).abs() < 1e-9 * expect, "{v} vs {expect}");
            assert!(v > plate_volume(&d), "inscribed polygons leave more material than the cylinders");
            let sag = 0.6 * (1.0 - (std::f64::consts::PI / m as f64).cos());
            assert!((t.measured_deviation - sag).abs() < 1e-5, "measured {} vs sagitta {sag}", t.measured_deviation);
            assert!(t.measured_deviation <= dev);
        }
    }
}
