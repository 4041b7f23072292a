//! The aperture sheet: the opaque plate glued under the lens array's base, one through-hole under
//! each lens axis. Exact B-rep (planes and cylinders, no booleans) and a welded mesh whose deviation
//! from the exact hole walls is measured.
//!
//! Frame: the lens-array frame. The sheet spans `[0, cols·w] × [0, rows·w]` and `z ∈ [−t, 0]`
//! (glued under the base plane `z = 0`); hole axes at `((i+½)w, (j+½)w)`, the lens axes of the cured
//! part. The cured (post-shrinkage) pitch is the array's `w`: the mold is what carries the scale.
//! Holes here have the finished diameter; kerf compensation belongs to cut files only.

use glam::{DVec2, DVec3};

use super::brep::{Curve, EdgeUse, Face, FaceSurface, Solid};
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

/// Cells along a row that share one face of the plate's top and bottom ([`plate_solid`]). Measured
/// with OpenCASCADE 8.0 (PyPI cadquery-ocp-novtk 8.0.1) reading the 33x33 default's STEP (CPU seconds for read + transfer, on a
/// loaded machine): one face for the whole top 4.4, one per row 2.2, per 11 cells 2.0, per 3 cells 2.0,
/// per cell 3.7 (the reader's cost per face takes over).
pub const CELLS_PER_FACE: usize = 11;

/// The plate as one closed solid: the top and bottom planes split into rectangles of up to
/// [`CELLS_PER_FACE`] cells along each row (each with its holes' loops; neighbouring faces share their
/// edges), four side planes (each bounded by the faces' edges along it), and one cylindrical face per
/// hole.
///
/// Why split: OpenCASCADE's STEP import of one planar face with 1089 inner loops is superlinear in the
/// loops; split, the same solid (volume, validity) reads in less than half the time (figures at
/// [`CELLS_PER_FACE`]).
///
/// Each hole wall is a single face bounded by its full top circle, a vertical seam line, its full
/// bottom circle and the seam again in the other direction — the seam-edge form OpenCASCADE itself
/// uses for a closed cylinder, which also satisfies [`Solid::check`] (every edge once each way).
/// The circles start and end at one vertex at angle 0 (`+x` from the axis).
pub fn plate_solid(design: &Design) -> Solid {
    let l = sheet_layout(design);
    let (t, r) = (l.thickness, l.hole_radius);
    let (cols, rows) = (design.array.cols as usize, design.array.rows as usize);
    let pitch = design.array.cell.pitch();
    let mut s = Solid::default();
    // Grid corners, their edges along x (`h[j][i]`: corner (i, j) to (i+1, j)) and along y (`v[i][j]`:
    // (i, j) to (i, j+1)), on the top (z = 0) and the bottom (z = −t).
    struct Grid {
        corner: Vec<Vec<u32>>,
        h: Vec<Vec<u32>>,
        v: Vec<Vec<u32>>,
    }
    let grid = |s: &mut Solid, z: f64| {
        let corner: Vec<Vec<u32>> = (0..=rows)
            .map(|j| (0..=cols).map(|i| s.add_vertex(DVec3::new(i as f64 * pitch, j as f64 * pitch, z))).collect())
            .collect();
        let h = (0..=rows).map(|j| (0..cols).map(|i| s.add_line(corner[j][i], corner[j][i + 1])).collect()).collect();
        // Only on the face boundaries: every `CELLS_PER_FACE` cells and at the far side.
        let v = (0..=cols)
            .map(|i| {
                if i % CELLS_PER_FACE == 0 || i == cols {
                    (0..rows).map(|j| s.add_line(corner[j][i], corner[j + 1][i])).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        Grid { corner, h, v }
    };
    let top = grid(&mut s, 0.0);
    let bot = grid(&mut s, -t);
    let plane = |origin: DVec3, normal: DVec3| {
        let ref_dir = if normal.z.abs() > 0.9 { DVec3::X } else { DVec3::Z };
        FaceSurface::Plane { origin, normal, ref_dir }
    };
    let mut walls = Vec::with_capacity(l.centres.len());
    let mut circles = Vec::with_capacity(l.centres.len());
    for j in 0..rows {
        for i in 0..cols {
            let c = l.centres[j * cols + i];
            let vt = s.add_vertex(DVec3::new(c.x + r, c.y, 0.0));
            let vb = s.add_vertex(DVec3::new(c.x + r, c.y, -t));
            // Both circles counter-clockwise about +z, so each edge is one full turn from its vertex.
            let circle = |z: f64| Curve::Circle {
                centre: DVec3::new(c.x, c.y, z),
                axis: DVec3::Z,
                ref_dir: DVec3::X,
                radius: r,
            };
            let ct = s.add_edge(vt, vt, circle(0.0));
            let cb = s.add_edge(vb, vb, circle(-t));
            let seam = s.add_edge(vb, vt, Curve::Line { origin: DVec3::new(c.x + r, c.y, -t), dir: DVec3::Z });
            // Seen from outside (from the hole's axis) the wall's interior lies below the top circle
            // walked counter-clockwise about +z, and above the bottom circle walked clockwise.
            walls.push(Face {
                surface: FaceSurface::Cylinder {
                    origin: DVec3::new(c.x, c.y, -t),
                    axis: DVec3::Z,
                    ref_dir: DVec3::X,
                    radius: r,
                },
                // Material is outside the cylinder: the solid's outward normal points at the axis.
                same_sense: false,
                loops: vec![vec![fwd(ct), rev(seam), rev(cb), fwd(seam)]],
            });
            circles.push((ct, cb));
        }
    }
    // The faces of the top and bottom: runs of up to CELLS_PER_FACE cells along each row, counter-
    // clockwise seen from +z on top and seen from −z at the bottom, the holes clockwise seen from
    // outside in both.
    for j in 0..rows {
        for i0 in (0..cols).step_by(CELLS_PER_FACE) {
            let i1 = (i0 + CELLS_PER_FACE).min(cols);
            let mut top_loops = vec![(i0..i1)
                .map(|i| fwd(top.h[j][i]))
                .chain([fwd(top.v[i1][j])])
                .chain((i0..i1).rev().map(|i| rev(top.h[j + 1][i])))
                .chain([rev(top.v[i0][j])])
                .collect::<Vec<_>>()];
            let mut bot_loops = vec![std::iter::once(fwd(bot.v[i0][j]))
                .chain((i0..i1).map(|i| fwd(bot.h[j + 1][i])))
                .chain([rev(bot.v[i1][j])])
                .chain((i0..i1).rev().map(|i| rev(bot.h[j][i])))
                .collect::<Vec<_>>()];
            for i in i0..i1 {
                let (ct, cb) = circles[j * cols + i];
                top_loops.push(vec![rev(ct)]);
                bot_loops.push(vec![fwd(cb)]);
            }
            s.faces.push(Face { surface: plane(DVec3::ZERO, DVec3::Z), same_sense: true, loops: top_loops });
            s.faces.push(Face {
                surface: plane(DVec3::new(0.0, 0.0, -t), -DVec3::Z),
                same_sense: true,
                loops: bot_loops,
            });
        }
    }
    // Vertical edges at the four corners, bottom to top, counter-clockwise from the origin.
    let corners = [(0, 0), (cols, 0), (cols, rows), (0, rows)];
    let up: Vec<u32> = corners.iter().map(|&(i, j)| s.add_line(bot.corner[j][i], top.corner[j][i])).collect();
    let (o0, o2) = (DVec3::new(0.0, 0.0, -t), DVec3::new(l.size.x, l.size.y, -t));
    // Each side: along the bottom in the side's direction (counter-clockwise about +z), up, back along
    // the top, down.
    let along = |g: &Grid, k: usize| -> Vec<EdgeUse> {
        match k {
            0 => (0..cols).map(|i| fwd(g.h[0][i])).collect(),
            1 => (0..rows).map(|j| fwd(g.v[cols][j])).collect(),
            2 => (0..cols).rev().map(|i| rev(g.h[rows][i])).collect(),
            _ => (0..rows).rev().map(|j| rev(g.v[0][j])).collect(),
        }
    };
    for (k, normal) in [(0usize, -DVec3::Y), (1, DVec3::X), (2, DVec3::Y), (3, -DVec3::X)] {
        let origin = if (1..=2).contains(&k) { o2 } else { o0 };
        let mut lp = along(&bot, k);
        lp.push(fwd(up[(k + 1) % 4]));
        lp.extend(along(&top, k).into_iter().rev().map(|e| EdgeUse { edge: e.edge, forward: !e.forward }));
        lp.push(rev(up[k]));
        s.faces.push(Face { surface: plane(origin, normal), same_sense: true, loops: vec![lp] });
    }
    s.faces.extend(walls);
    s
}

/// Count of faces whose surface is a cylinder.
pub fn cylinder_faces(solid: &Solid) -> usize {
    solid.faces.iter().filter(|f| matches!(f.surface, FaceSurface::Cylinder { .. })).count()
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
        // Per row (4 cells, fewer than CELLS_PER_FACE) a top and a bottom face, four sides, one wall per hole.
        assert_eq!(s.faces.len(), 2 * 3 + 4 + 12);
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
