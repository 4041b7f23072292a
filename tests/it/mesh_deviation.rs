//! The README's headline claim checked from outside the tessellator: every triangle of
//! `lens-array.stl` and `mold.stl` lies within `mesh.max_deviation` of the exact surface, the exact
//! curved faces lie within it of the triangles (so the bound is a two-sided, Hausdorff one), and
//! `build.json`'s `measured_max_deviation_mm` is the true worst triangle.
//!
//! The exact surfaces come from the spec's numbers alone (README, "The parts, as built"): lens
//! spheres of radius R centred at ((i+½)w, (j+½)w, T − R); the mold's cavity is the part reflected in
//! its base plane and scaled by s, so dimples of radius sR centred at (s(i+½)w, s(j+½)w, floor + sR);
//! relief cylinders of radius `mold.corner_radius` about `Case::relief_centres`, from the field
//! corners' height to the rim. The triangles are read back from the files with stl_io; nothing else
//! comes from lensmold. Every triangle is put on a face of the exact solid: a plane (all three
//! corners on it), a sphere (inside the field's footprint, in the cell holding its centroid) or a
//! relief cylinder (all corners on it); a triangle on none fails the test.
//!
//! Distance from a sphere (or a vertical cylinder) is `|‖p − o‖ − r|`, and `‖p − o‖` is convex over a
//! flat triangle: its maximum is at a corner, its minimum at the triangle's point nearest the centre
//! (the axis). So each triangle is sampled densely (a barycentric grid, which approaches the worst
//! value from below) and that nearest point, found here by its own geometry, is added.

use std::path::Path;

use glam::{DVec2, DVec3};

use crate::cases::{build, Case, DEFAULT};

type Tri = [DVec3; 3];

/// Barycentric subdivisions of each triangle edge in the dense sampling.
const SAMPLES: usize = 24;
/// Sample points per cell edge on the exact caps (the exact-to-mesh direction), and the triangles a
/// bucket of the search that finds the triangles near each holds on average (the buckets per cell
/// edge follow the cell's triangle count, so a fine mesh costs no more per point than a coarse one).
const CAP_SAMPLES: usize = 200;
const PER_BUCKET: usize = 4;
/// How far a stored corner may sit from a plane or cylinder it is on: f32 rounding of coordinates
/// below 100 mm is at most 3.8e-6 mm.
const ON: f64 = 2e-5;
/// How far the sampled worst value may fall short of the reported one (it approaches from below; the
/// deviation is smooth over a triangle, peaking at the point nearest the centre, and the grid's
/// nearest sample is within an edge/24 of it).
const SAMPLING_SHORTFALL: f64 = 0.01;

/// Rows ≠ cols, so an x/y mix-up shows; the paper's cell shape, a thinner part, the default bound.
const GRID: Case = Case { name: "dev-3x2", rows: 3, cols: 2, pitch: 7.0, radius: 7.5, thickness: 5.0, ..DEFAULT };

/// Shrinkage scales the cavity (centres, radius, pocket); a coarser bound and a smaller relief.
const SHRUNK: Case = Case {
    name: "dev-shrunk",
    rows: 2,
    cols: 4,
    pitch: 5.0,
    radius: 4.0,
    thickness: 8.0,
    shrinkage: 0.03,
    tolerance: 0.1,
    wall: 6.0,
    floor: 5.0,
    pour: 2.0,
    corner_radius: 1.5,
    max_dev: 0.01,
    ..DEFAULT
};

/// One lens whose sphere barely covers its cell: steep at the corners, a fine bound.
const STEEP: Case = Case {
    name: "dev-steep",
    rows: 1,
    cols: 1,
    pitch: 5.0,
    radius: 3.6,
    thickness: 6.0,
    shrinkage: 0.01,
    max_dev: 0.001,
    // Ø4 reliefs: the wall end mill (2 x corner_radius) must fit the 5.05 mm pocket.
    corner_radius: 2.0,
    // The one lens's dimple alone (trim rings only repeat it; `GRID` and `SHRUNK` mesh ringed molds), so
    // the fine bound meshes 1 dimple, not 9.
    trim_rings: 0,
    ..DEFAULT
};

/// One lens in a 100 mm wall, at a bound just above the f32 floor the spec computes for this size:
/// the mold's coordinates reach 107 mm (half an f32 ulp 3.8e-6 mm in x and y, 1.9e-6 mm in z at 36 mm),
/// so a stored vertex moves by up to 5.7e-6 mm and the floor is twice that, 1.14e-5 mm.
/// Without trim rings (as `STEEP`): one dimple at this bound is already the costliest mesh of the suite.
pub const F32_FLOOR: Case =
    Case { name: "dev-f32-floor", rows: 1, cols: 1, wall: 100.0, max_dev: 1.2e-5, trim_rings: 0, ..DEFAULT };

/// A sphere a hair wider than its cell's half-diagonal (5/√2 = 3.5355 mm): a sliver of cap at the
/// corners, whose mesh still meets the bound both ways.
const CORNER_SLIVER: Case = Case { name: "dev-sliver", radius: 3.5356, ..STEEP };

/// A bound far above the sag of a cell (0.87 mm for the paper's cell; `mold.tolerance` has no upper
/// limit): the coarsest grid, two divisions per cell, still meets it and is a valid mesh.
const HUGE_BOUND: Case = Case { name: "dev-huge", tolerance: 5.0, max_dev: 5.0, ..GRID };

/// One part's exact faces, from the spec's numbers.
struct Exact {
    part: &'static str,
    /// The field: `rows × cols` cells of width `cell` over `[0, cols·cell] × [0, rows·cell]`.
    cell: f64,
    rows: u32,
    cols: u32,
    /// Height of the sphere centres above (lens) or below (mold) the field's frame, and the radius.
    centre_z: f64,
    radius: f64,
    /// +1: the caps are the spheres' tops (the lens); −1: their bottoms (the mold's dimples).
    cap: f64,
    /// The planar faces' planes, as (axis, coordinate).
    planes: Vec<(usize, f64)>,
    /// Relief cylinder axes (x, y), their radius and height range; none on the lens.
    reliefs: Vec<DVec2>,
    relief_radius: f64,
    relief_z: [f64; 2],
    /// The pocket (mold) or the base (lens) footprint, `[0, x] × [0, y]`.
    footprint: [f64; 2],
}

impl Exact {
    fn lens(c: &Case) -> Exact {
        let (lx, ly) = (c.cols as f64 * c.pitch, c.rows as f64 * c.pitch);
        Exact {
            part: "lens-array.stl",
            cell: c.pitch,
            rows: c.rows,
            cols: c.cols,
            centre_z: c.thickness - c.radius,
            radius: c.radius,
            cap: 1.0,
            planes: vec![(2, 0.0), (0, 0.0), (0, lx), (1, 0.0), (1, ly)],
            reliefs: Vec::new(),
            relief_radius: 0.0,
            relief_z: [0.0; 2],
            footprint: [lx, ly],
        }
    }

    fn mold(c: &Case) -> Exact {
        let (s, [px, py], top) = (c.scale(), c.pocket(), c.top());
        let w = c.wall;
        Exact {
            part: "mold.stl",
            cell: s * c.pitch,
            rows: c.mold_rows(),
            cols: c.mold_cols(),
            centre_z: c.floor + s * c.radius,
            radius: s * c.radius,
            cap: -1.0,
            planes: vec![
                (2, 0.0),
                (2, top),
                (2, c.field_corner_z()),
                (0, -w),
                (0, 0.0),
                (0, px),
                (0, px + w),
                (1, -w),
                (1, 0.0),
                (1, py),
                (1, py + w),
            ],
            reliefs: c.relief_centres().iter().map(|&a| DVec2::from_array(a)).collect(),
            relief_radius: c.corner_radius,
            relief_z: [c.field_corner_z(), top],
            footprint: [px, py],
        }
    }

    fn centre(&self, i: u32, j: u32) -> DVec3 {
        DVec3::new((i as f64 + 0.5) * self.cell, (j as f64 + 0.5) * self.cell, self.centre_z)
    }
}

/// The triangles of one STL file, corners widened from the f32 the file stores (exactly).
fn read_stl(path: &Path) -> Vec<Tri> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let mut cursor = std::io::Cursor::new(bytes);
    stl_io::create_stl_reader(&mut cursor)
        .unwrap_or_else(|e| panic!("{}: not an STL file: {e}", path.display()))
        .map(|t| t.expect("a whole triangle").vertices.map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)))
        .collect()
}

/// The triangles of one part, put on the faces of its exact solid.
struct Sorted {
    /// Per cell, row-major (`j·cols + i`).
    cells: Vec<Vec<Tri>>,
    /// Per relief cylinder.
    reliefs: Vec<Vec<Tri>>,
    planar: usize,
}

fn sort(e: &Exact, tris: &[Tri]) -> Sorted {
    let mut sorted = Sorted {
        cells: vec![Vec::new(); (e.rows * e.cols) as usize],
        reliefs: vec![Vec::new(); e.reliefs.len()],
        planar: 0,
    };
    let [fx, fy] = e.footprint;
    for t in tris {
        if e.planes.iter().any(|&(k, v)| t.iter().all(|p| (p[k] - v).abs() <= ON)) {
            sorted.planar += 1;
            continue;
        }
        let g = (t[0] + t[1] + t[2]) / 3.0;
        if g.x > 0.0 && g.x < fx && g.y > 0.0 && g.y < fy {
            let i = ((g.x / e.cell) as u32).min(e.cols - 1);
            let j = ((g.y / e.cell) as u32).min(e.rows - 1);
            // The spherical patches meet in the grid planes, so a triangle stays in its cell.
            let (x0, y0) = (i as f64 * e.cell, j as f64 * e.cell);
            assert!(
                t.iter()
                    .all(|p| p.x >= x0 - ON && p.x <= x0 + e.cell + ON && p.y >= y0 - ON && p.y <= y0 + e.cell + ON),
                "{}: triangle {t:?} crosses the edge of cell ({i}, {j})",
                e.part
            );
            sorted.cells[(j * e.cols + i) as usize].push(*t);
            continue;
        }
        let k = (0..e.reliefs.len())
            .min_by(|&a, &b| (g.truncate() - e.reliefs[a]).length().total_cmp(&(g.truncate() - e.reliefs[b]).length()));
        let on_relief = k.is_some_and(|k| {
            t.iter().all(|p| {
                ((p.truncate() - e.reliefs[k]).length() - e.relief_radius).abs() <= ON
                    && p.z >= e.relief_z[0] - ON
                    && p.z <= e.relief_z[1] + ON
            })
        });
        assert!(on_relief, "{}: triangle {t:?} is on no face of the exact solid", e.part);
        sorted.reliefs[k.unwrap()].push(*t);
    }
    assert!(sorted.cells.iter().all(|c| !c.is_empty()), "{}: a cell without triangles", e.part);
    assert!(sorted.reliefs.iter().all(|r| !r.is_empty()), "{}: a relief without triangles", e.part);
    sorted
}

/// The barycentric grid of `SAMPLES` subdivisions per edge, corners included.
fn samples(t: &Tri) -> impl Iterator<Item = DVec3> + '_ {
    let n = SAMPLES as f64;
    (0..=SAMPLES).flat_map(move |a| {
        (0..=SAMPLES - a).map(move |b| t[0] + (t[1] - t[0]) * (a as f64 / n) + (t[2] - t[0]) * (b as f64 / n))
    })
}

fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    a + ab * t
}

/// The point of triangle `t` nearest `p`: the projection onto its plane when that falls inside
/// (on the inner side of all three edges), else the nearest of the three edges' nearest points.
fn closest_point(p: DVec3, t: &Tri) -> DVec3 {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    if n.length_squared() > 0.0 {
        let q = p - n * ((p - t[0]).dot(n) / n.length_squared());
        if (0..3).all(|k| (t[(k + 1) % 3] - t[k]).cross(q - t[k]).dot(n) >= 0.0) {
            return q;
        }
    }
    (0..3)
        .map(|k| closest_on_segment(p, t[k], t[(k + 1) % 3]))
        .min_by(|a, b| (*a - p).length_squared().total_cmp(&(*b - p).length_squared()))
        .unwrap()
}

/// A part's worst triangle-to-surface distances: by the samples alone, and with the nearest points.
#[derive(Clone, Copy, Default)]
struct Worst {
    sampled: f64,
    exact: f64,
}

impl Worst {
    fn max(self, o: Worst) -> Worst {
        Worst { sampled: self.sampled.max(o.sampled), exact: self.exact.max(o.exact) }
    }
}

fn sphere_worst(t: &Tri, o: DVec3, r: f64) -> Worst {
    let dev = |p: DVec3| ((p - o).length() - r).abs();
    let sampled = samples(t).map(dev).fold(0.0, f64::max);
    Worst { sampled, exact: sampled.max(dev(closest_point(o, t))) }
}

/// The same for a vertical cylinder, in the horizontal projection (the triangle's shadow there is a
/// segment or a triangle; the axis is outside it, so its nearest point is on a projected edge).
fn cylinder_worst(t: &Tri, axis: DVec2, r: f64) -> Worst {
    let flat = t.map(|p| (p.truncate() - axis).extend(0.0));
    let dev = |p: DVec3| (p.truncate().length() - r).abs();
    let sampled = samples(&flat).map(dev).fold(0.0, f64::max);
    let near = (0..3).map(|k| closest_on_segment(DVec3::ZERO, flat[k], flat[(k + 1) % 3])).map(dev).fold(0.0, f64::max);
    Worst { sampled, exact: sampled.max(near) }
}

/// Mesh to exact surface: the field's and the reliefs' worst triangles.
fn mesh_to_exact(e: &Exact, s: &Sorted) -> (Worst, Worst) {
    let mut field = Worst::default();
    for j in 0..e.rows {
        for i in 0..e.cols {
            let o = e.centre(i, j);
            for t in &s.cells[(j * e.cols + i) as usize] {
                field = field.max(sphere_worst(t, o, e.radius));
            }
        }
    }
    let mut relief = Worst::default();
    for (k, tris) in s.reliefs.iter().enumerate() {
        for t in tris {
            relief = relief.max(cylinder_worst(t, e.reliefs[k], e.relief_radius));
        }
    }
    (field, relief)
}

fn distance_to(p: DVec3, tris: &[Tri]) -> f64 {
    tris.iter().map(|t| (closest_point(p, t) - p).length()).fold(f64::INFINITY, f64::min)
}

/// One cell's triangles bucketed by their horizontal extent (`n²` squares over the cell), so
/// the triangles near a point are found without a scan of the cell.
struct Buckets<'a> {
    corner: DVec2,
    /// Buckets per cell edge, and their width.
    n: usize,
    size: f64,
    tris: &'a [Tri],
    lists: Vec<Vec<usize>>,
}

impl<'a> Buckets<'a> {
    /// `bound`: the mesh's deviation bound. A bucket is wider than it, so the nearest point of a mesh
    /// within the bound lies in the 3 x 3 buckets around a point.
    fn new(tris: &'a [Tri], corner: DVec2, cell: f64, bound: f64) -> Buckets<'a> {
        let n = ((tris.len() / PER_BUCKET) as f64).sqrt().ceil().max(1.0) as usize;
        let n = n.min((cell / bound).floor() as usize).max(1);
        let mut b = Buckets { corner, n, size: cell / n as f64, tris, lists: vec![Vec::new(); n * n] };
        for (k, t) in tris.iter().enumerate() {
            let lo = b.bucket(t.iter().map(|p| p.truncate()).reduce(DVec2::min).unwrap());
            let hi = b.bucket(t.iter().map(|p| p.truncate()).reduce(DVec2::max).unwrap());
            for j in lo[1]..=hi[1] {
                for i in lo[0]..=hi[0] {
                    b.lists[j * b.n + i].push(k);
                }
            }
        }
        b
    }

    fn bucket(&self, q: DVec2) -> [usize; 2] {
        ((q - self.corner) / self.size).to_array().map(|u| (u.floor().max(0.0) as usize).min(self.n - 1))
    }

    /// Distance from `p` to the triangles of its bucket and the eight around it: never less than the
    /// distance to the mesh, and equal to it when the mesh's nearest point is less than a bucket away
    /// horizontally (as every point within the bound is).
    fn distance(&self, p: DVec3) -> f64 {
        let [i, j] = self.bucket(p.truncate());
        let mut d = f64::INFINITY;
        for bj in j.saturating_sub(1)..=(j + 1).min(self.n - 1) {
            for bi in i.saturating_sub(1)..=(i + 1).min(self.n - 1) {
                for &k in &self.lists[bj * self.n + bi] {
                    d = d.min((closest_point(p, &self.tris[k]) - p).length());
                }
            }
        }
        d
    }
}

/// Exact surface to mesh: the farthest of a grid of points on each exact cap (its edges included)
/// from its cell's triangles, and of points on each relief wall (the circle outside the pocket, over
/// its height) from that relief's triangles. Each distance bounds the one to the whole mesh from
/// above; the grid's maximum approaches the true one from below. The cap grid is uniform in the
/// angle from the centre along x and along y, so the steep edges are sampled as densely as the top.
fn exact_to_mesh(e: &Exact, s: &Sorted, bound: f64) -> f64 {
    let mut worst = 0.0f64;
    let half = (0.5 * e.cell / e.radius).asin();
    let offsets: Vec<f64> = (0..=CAP_SAMPLES)
        .map(|u| match u {
            0 => -0.5 * e.cell,
            u if u == CAP_SAMPLES => 0.5 * e.cell,
            u => e.radius * (half * (2.0 * u as f64 / CAP_SAMPLES as f64 - 1.0)).sin(),
        })
        .collect();
    for j in 0..e.rows {
        for i in 0..e.cols {
            let o = e.centre(i, j);
            let near = Buckets::new(&s.cells[(j * e.cols + i) as usize], o.truncate() - 0.5 * e.cell, e.cell, bound);
            for dx in &offsets {
                for dy in &offsets {
                    let h = (e.radius.powi(2) - dx * dx - dy * dy).sqrt();
                    worst = worst.max(near.distance(DVec3::new(o.x + dx, o.y + dy, o.z + e.cap * h)));
                }
            }
        }
    }
    let [fx, fy] = e.footprint;
    for (axis, tris) in e.reliefs.iter().zip(&s.reliefs) {
        for a in 0..720 {
            let q = *axis + e.relief_radius * DVec2::from_angle(a as f64 * std::f64::consts::TAU / 720.0);
            if q.x > 0.0 && q.x < fx && q.y > 0.0 && q.y < fy {
                continue; // inside the pocket: no wall there
            }
            for h in 0..=10 {
                let z = e.relief_z[0] + (e.relief_z[1] - e.relief_z[0]) * h as f64 / 10.0;
                worst = worst.max(distance_to(q.extend(z), tris));
            }
        }
    }
    worst
}

fn check(c: &Case) {
    let b = build(c);
    for (e, key) in [(Exact::lens(c), "lens_array"), (Exact::mold(c), "mold")] {
        let tris = read_stl(&b.out(e.part));
        assert_eq!(tris.len() as u64, b.manifest[key]["triangles"].as_u64().unwrap(), "{}", e.part);
        let s = sort(&e, &tris);
        let (field, relief) = mesh_to_exact(&e, &s);
        let worst = field.max(relief);
        let back = exact_to_mesh(&e, &s, c.max_dev);
        let reported = b.manifest[key]["measured_max_deviation_mm"].as_f64().unwrap();
        eprintln!(
            "{} {}: {} triangles ({} planar); mesh to exact: sampled {:.6e}, with nearest points {:.6e} \
             (field {:.6e}, reliefs {:.6e}); build.json {reported:.6e} ({:.1e} apart); exact to mesh {back:.6e}; bound {}",
            c.name,
            e.part,
            tris.len(),
            s.planar,
            worst.sampled,
            worst.exact,
            field.exact,
            relief.exact,
            (worst.exact - reported).abs(),
            c.max_dev
        );
        // The files store f32, and lensmold keeps the stored triangles within the bound (no slack); the
        // exact surface's sampled points may sit half an ulp of the largest coordinate beyond a stored one.
        assert!(worst.exact <= c.max_dev, "{} {}: a triangle {} from the surface", c.name, e.part, worst.exact);
        let max_coord = tris.iter().flatten().map(|p| p.abs().max_element()).fold(0.0, f64::max);
        let slack = max_coord * f32::EPSILON as f64;
        assert!(back <= c.max_dev + slack, "{} {}: the exact surface {back} from the mesh", c.name, e.part);
        // lensmold measures on the same f32 corners, so its figure is this one, not merely a bound; the
        // tolerance covers only the order of the arithmetic.
        assert!(
            (worst.exact - reported).abs() <= 1e-9,
            "{} {}: worst {} vs build.json {reported}",
            c.name,
            e.part,
            worst.exact
        );
        assert!(
            worst.sampled <= reported + 1e-9 && worst.sampled >= (1.0 - SAMPLING_SHORTFALL) * reported,
            "{} {}: sampled {} vs build.json {reported}",
            c.name,
            e.part,
            worst.sampled
        );
    }
}

#[test]
fn three_by_two_meshes_are_within_the_bound_both_ways() {
    check(&GRID);
}

#[test]
fn shrunk_cavity_mesh_is_within_the_bound_both_ways() {
    check(&SHRUNK);
}

#[test]
fn steep_single_lens_meshes_are_within_the_bound_both_ways() {
    check(&STEEP);
}

#[test]
fn a_bound_just_above_the_f32_floor_is_met_as_stored() {
    check(&F32_FLOOR);
}

#[test]
fn a_radius_just_above_the_half_diagonal_meshes_within_the_bound() {
    check(&CORNER_SLIVER);
}

#[test]
fn a_bound_above_the_sag_gives_the_coarsest_valid_mesh() {
    check(&HUGE_BOUND);
    // two divisions per cell side: 2·2² triangles per cell on the lens field
    let b = build(&HUGE_BOUND);
    let field = read_stl(&b.out("lens-array.stl")).iter().filter(|t| t.iter().all(|p| p.z > 1.0)).count();
    assert_eq!(field, 8 * HUGE_BOUND.cells(), "{field} field triangles");
}
