//! Structured tessellation of the lens array and the mold, with the deviation from the exact surface
//! measured on every triangle.
//!
//! Each cell's spherical patch is an `n × n` grid over its square, sampled uniformly in the meridian
//! angle (so 3-D edge lengths are nearly equal from centre to rim); the grid is global, so the arcs
//! shared by neighbouring cells are the *same* vertices and the mesh is welded and watertight by
//! construction. Planar faces are triangulated exactly from the boundary polylines.
//!
//! Written by hand rather than with truck-meshalgo: truck's tolerance is a per-parameter sagitta
//! (the real deviation reaches ~2x it), its output is not welded, and it re-tessellates every
//! identical cell; here `n` is the smallest grid whose *measured* worst triangle meets the bound.
//!
//! Deviation of a flat triangle from a sphere is computed exactly, not sampled: over the triangle,
//! `|‖p − c‖ − R|` peaks either at the point nearest the centre or at a vertex.

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use super::array::{lens_field, mold_field, mold_levels, mold_reliefs, pocket_plan, Field};
use super::design::{ArrayDesign, Design};
use super::mesh::TriMesh;

/// A mesh with the accuracy it was built to and the accuracy it achieved.
#[derive(Debug, Clone)]
pub struct Tessellation {
    pub mesh: TriMesh,
    /// Grid divisions per cell side.
    pub divisions: u32,
    /// Requested bound (mm).
    pub max_deviation: f64,
    /// Largest distance of any point of any triangle from the exact surface, measured (mm).
    pub measured_deviation: f64,
}

/// The tessellation could not meet its bound.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TessError {
    #[error("no grid up to {divisions} divisions per cell keeps triangles within {max_deviation} mm of the sphere")]
    Unreachable { divisions: u32, max_deviation: f64 },
    #[error("a bound of {max_deviation} mm is within the f32 rounding of this part's coordinates ({rounding:.2e} mm)")]
    BelowStoredPrecision { max_deviation: f64, rounding: f64 },
}

/// Half the spacing of `f32` values at `|v|`: how far storing `v` in an STL or glB can move it.
fn half_f32_ulp(v: f64) -> f64 {
    let x = v.abs() as f32;
    0.5 * (f32::from_bits(x.to_bits() + 1) - x) as f64
}

/// The farthest a point of a part within the box `[lo, hi]` can move when its vertices are stored as
/// `f32`: half an ulp of the largest `|coordinate|` on each axis, combined (a triangle's points are
/// convex combinations of its corners, so none moves farther than its corners do).
pub fn f32_rounding(lo: DVec3, hi: DVec3) -> f64 {
    let m = lo.abs().max(hi.abs());
    DVec3::new(half_f32_ulp(m.x), half_f32_ulp(m.y), half_f32_ulp(m.z)).length()
}

/// [`f32_rounding`] of the larger part, the mold: its block spans `[−wall, pocket + wall]` in x and y and
/// `[0, top]` in z, and the lens array lies within those coordinates.
pub fn design_f32_rounding(design: &Design) -> f64 {
    let (lv, wall) = (mold_levels(design), design.mold.wall);
    f32_rounding(DVec3::new(-wall, -wall, 0.0), DVec3::new(lv.pocket[0] + wall, lv.pocket[1] + wall, lv.top_z))
}

/// Tessellate at `max_deviation` (`build` takes the bound its divisions and arcs aim at); if rounding
/// to the `f32` the files store moved a triangle out of it (measured on the stored corners), build
/// again aiming at the bound less the part's [`f32_rounding`], which the stored mesh then meets by
/// construction. The spec keeps `max_deviation` at least twice the rounding, so that target is positive.
fn within_stored_bound(
    max_deviation: f64,
    build: impl Fn(f64) -> Result<Tessellation, TessError>,
) -> Result<Tessellation, TessError> {
    let first = build(max_deviation)?;
    if first.measured_deviation <= max_deviation {
        return Ok(first);
    }
    let (lo, hi) = first.mesh.bounds().expect("a tessellation has vertices");
    let rounding = f32_rounding(lo, hi);
    if max_deviation <= rounding {
        return Err(TessError::BelowStoredPrecision { max_deviation, rounding });
    }
    let mut t = build(max_deviation - rounding)?;
    t.max_deviation = max_deviation;
    Ok(t)
}

/// Closest point of triangle `abc` to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Exact largest distance of a point of triangle `abc` from the sphere `(centre, radius)`.
pub fn triangle_sphere_deviation(a: DVec3, b: DVec3, c: DVec3, centre: DVec3, radius: f64) -> f64 {
    let near = (closest_on_triangle(centre, a, b, c) - centre).length();
    let far = (a - centre).length().max((b - centre).length()).max((c - centre).length());
    (radius - near).max(far - radius)
}

/// Local sample offsets `t_0 = 0 < … < t_n = pitch` across one cell, uniform in the meridian angle.
fn offsets(f: &Field, n: u32) -> Vec<f64> {
    let a = 0.5 * f.pitch;
    let phi = (a / f.radius).asin();
    (0..=n)
        .map(|k| match k {
            0 => 0.0,
            k if k == n => f.pitch,
            k => a + f.radius * (-phi + 2.0 * phi * k as f64 / n as f64).sin(),
        })
        .collect()
}

/// The diagonal of each local quad (`true`: split along `(k,l)–(k+1,l+1)`), chosen per quad as the
/// split with the smaller deviation, and the resulting worst deviation of one cell. All cells are
/// congruent, so one pattern serves the whole field.
fn cell_pattern(f: &Field, n: u32) -> (Vec<bool>, f64) {
    let t = offsets(f, n);
    let c = f.centre(0, 0);
    let p = |k: usize, l: usize| {
        let (x, y) = (f.x(0) + t[k], f.y(0) + t[l]);
        DVec3::new(x, y, f.z(0, 0, x, y))
    };
    let mut worst = 0.0f64;
    let mut diag = Vec::with_capacity((n * n) as usize);
    for l in 0..n as usize {
        for k in 0..n as usize {
            let (p00, p10, p11, p01) = (p(k, l), p(k + 1, l), p(k + 1, l + 1), p(k, l + 1));
            let dev = |a, b, q| triangle_sphere_deviation(a, b, q, c, f.radius);
            let d_main = dev(p00, p10, p11).max(dev(p00, p11, p01));
            let d_anti = dev(p00, p10, p01).max(dev(p10, p11, p01));
            let main = d_main <= d_anti;
            worst = worst.max(if main { d_main } else { d_anti });
            diag.push(main);
        }
    }
    (diag, worst)
}

/// Smallest `n` (searched from the closed-form estimate) whose measured worst cell deviation meets
/// `max_deviation`.
fn choose_divisions(f: &Field, max_deviation: f64) -> Result<(u32, Vec<bool>), TessError> {
    const LIMIT: u32 = 1 << 12;
    let cell = super::cell::LensCell::new(f.pitch, f.radius, f.radius + 1.0).expect("field cells are valid");
    let mut n = cell.estimated_divisions(max_deviation).clamp(2, LIMIT);
    // Walk down while the coarser grid still meets the bound, then up until it does.
    while n > 2 && cell_pattern(f, n - 1).1 <= max_deviation {
        n -= 1;
    }
    loop {
        let (diag, worst) = cell_pattern(f, n);
        if worst <= max_deviation {
            return Ok((n, diag));
        }
        if n >= LIMIT {
            return Err(TessError::Unreachable { divisions: n, max_deviation });
        }
        n = (n + 1 + n / 16).min(LIMIT);
    }
}

/// The global vertex grid of a field: `(cols·n + 1) × (rows·n + 1)` points, row-major in y.
struct FieldGrid {
    nx: usize,
    ny: usize,
}

impl FieldGrid {
    fn index(&self, gx: usize, gy: usize) -> u32 {
        (gy * (self.nx + 1) + gx) as u32
    }
}

/// Vertices and triangles of the field (always the first triangles of the mesh), CCW from +z.
fn field_mesh(f: &Field, n: u32, diag: &[bool], mesh: &mut TriMesh) -> FieldGrid {
    let t = offsets(f, n);
    let n = n as usize;
    let g = FieldGrid { nx: f.cols as usize * n, ny: f.rows as usize * n };
    let coord = |gi: usize, line: fn(&Field, u32) -> f64| line(f, (gi / n) as u32) + t[gi % n];
    let xs: Vec<f64> = (0..=g.nx).map(|gx| coord(gx, Field::x)).collect();
    let ys: Vec<f64> = (0..=g.ny).map(|gy| coord(gy, Field::y)).collect();
    mesh.positions.reserve((g.nx + 1) * (g.ny + 1));
    for (gy, &y) in ys.iter().enumerate() {
        let j = (gy / n).min(f.rows as usize - 1) as u32;
        for (gx, &x) in xs.iter().enumerate() {
            let i = (gx / n).min(f.cols as usize - 1) as u32;
            mesh.positions.push(DVec3::new(x, y, f.z(i, j, x, y)));
        }
    }
    mesh.triangles.reserve(2 * g.nx * g.ny);
    for gy in 0..g.ny {
        for gx in 0..g.nx {
            let (a, b, c, d) = (g.index(gx, gy), g.index(gx + 1, gy), g.index(gx + 1, gy + 1), g.index(gx, gy + 1));
            if diag[(gy % n) * n + gx % n] {
                mesh.triangles.extend([[a, b, c], [a, c, d]]);
            } else {
                mesh.triangles.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    g
}

/// Push a counter-clockwise quad `a b c d` as two triangles.
fn quad(mesh: &mut TriMesh, a: u32, b: u32, c: u32, d: u32) {
    mesh.triangles.extend([[a, b, c], [a, c, d]]);
}

/// Boundary rings of the field grid: south (x increasing), east (y increasing), north (x increasing),
/// west (y increasing).
fn rings(g: &FieldGrid) -> [Vec<u32>; 4] {
    [
        (0..=g.nx).map(|x| g.index(x, 0)).collect(),
        (0..=g.ny).map(|y| g.index(g.nx, y)).collect(),
        (0..=g.nx).map(|x| g.index(x, g.ny)).collect(),
        (0..=g.ny).map(|y| g.index(0, y)).collect(),
    ]
}

/// A copy of each ring vertex moved to height `z` (corners shared between adjacent rings).
fn lifted(mesh: &mut TriMesh, rings: &[Vec<u32>; 4], z: f64) -> [Vec<u32>; 4] {
    let mut copy = |v: u32| {
        let p = mesh.positions[v as usize];
        mesh.positions.push(p.with_z(z));
        (mesh.positions.len() - 1) as u32
    };
    let south: Vec<u32> = rings[0].iter().map(|&v| copy(v)).collect();
    let mut east: Vec<u32> = vec![*south.last().unwrap()];
    east.extend(rings[1][1..].iter().map(|&v| copy(v)));
    let mut west: Vec<u32> = vec![south[0]];
    west.extend(rings[3][1..].iter().map(|&v| copy(v)));
    let mut north: Vec<u32> = vec![*west.last().unwrap()];
    north.extend(rings[2][1..rings[2].len() - 1].iter().map(|&v| copy(v)));
    north.push(*east.last().unwrap());
    [south, east, north, west]
}

/// Measured worst deviation of the field triangles `0..count` from their cells' spheres.
fn field_deviation(f: &Field, mesh: &TriMesh, count: usize, n: u32) -> f64 {
    let per_row = 2 * f.cols as usize * n as usize;
    mesh.triangles[..count]
        .par_chunks(4096)
        .enumerate()
        .map(|(ci, chunk)| {
            let mut worst = 0.0f64;
            for (k, t) in chunk.iter().enumerate() {
                let ti = ci * 4096 + k;
                let (gy, gx) = (ti / per_row, (ti % per_row) / 2);
                let centre = f.centre((gx / n as usize) as u32, (gy / n as usize) as u32);
                // Measured on the f32 coordinates the STL and glB files actually store.
                let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_vec3().as_dvec3());
                worst = worst.max(triangle_sphere_deviation(a, b, c, centre, f.radius));
            }
            worst
        })
        .reduce(|| 0.0, f64::max)
}

/// The cast lens array as a welded, outward-wound mesh within `max_deviation` of the exact solid, as
/// stored in `f32` ([`within_stored_bound`]).
pub fn lens_array_mesh(array: &ArrayDesign, max_deviation: f64) -> Result<Tessellation, TessError> {
    within_stored_bound(max_deviation, |target| lens_array_attempt(array, target))
}

fn lens_array_attempt(array: &ArrayDesign, max_deviation: f64) -> Result<Tessellation, TessError> {
    let f = lens_field(array);
    let (n, diag) = choose_divisions(&f, max_deviation)?;
    let mut mesh = TriMesh::default();
    let g = field_mesh(&f, n, &diag, &mut mesh);
    let n_field = mesh.triangles.len();
    let top = rings(&g);
    let bot = lifted(&mut mesh, &top, 0.0);
    // Side walls: strips from the base up to the outer arcs, CCW seen from outside.
    for s in 0..4 {
        for k in 0..top[s].len() - 1 {
            let (b0, b1, t0, t1) = (bot[s][k], bot[s][k + 1], top[s][k], top[s][k + 1]);
            match s {
                0 | 1 => quad(&mut mesh, b0, b1, t1, t0),
                _ => quad(&mut mesh, b1, b0, t0, t1),
            }
        }
    }
    // Base: a fan from its centre over the boundary ring, clockwise seen from above.
    let ext = f.extent();
    mesh.positions.push(DVec3::new(0.5 * ext.x, 0.5 * ext.y, 0.0));
    let centre = (mesh.positions.len() - 1) as u32;
    let ring: Vec<u32> = bot[3]
        .iter()
        .copied()
        .chain(bot[2].iter().skip(1).copied())
        .chain(bot[1].iter().rev().skip(1).copied())
        .chain(bot[0].iter().rev().skip(1).copied())
        .collect();
    for w in ring.windows(2) {
        mesh.triangles.push([centre, w[0], w[1]]);
    }
    let measured = field_deviation(&f, &mesh, n_field, n);
    Ok(Tessellation { mesh, divisions: n, max_deviation, measured_deviation: measured })
}

/// Triangulate a planar polygon given as mesh vertex indices (outer loop, then holes) and append the
/// triangles wound counter-clockwise about `normal`. `earcut` keeps every vertex as long as no three
/// consecutive ones are collinear, which holds for every loop it is given here (arcs, notches).
fn planar_polygon(mesh: &mut TriMesh, loops: &[Vec<u32>], normal: DVec3) {
    let u = normal.any_orthonormal_vector();
    let v = normal.cross(u);
    let flat: Vec<u32> = loops.concat();
    let mut holes = Vec::new();
    let mut at = 0u32;
    for lp in &loops[..loops.len() - 1] {
        at += lp.len() as u32;
        holes.push(at);
    }
    let pts: Vec<[f64; 2]> = flat
        .iter()
        .map(|&i| {
            let p = mesh.positions[i as usize];
            [p.dot(u), p.dot(v)]
        })
        .collect();
    let mut out: Vec<u32> = Vec::new();
    earcut::Earcut::new().earcut(pts.iter().copied(), &holes, &mut out);
    for t in out.chunks_exact(3) {
        let [a, b, c] = [flat[t[0] as usize], flat[t[1] as usize], flat[t[2] as usize]];
        let [pa, pb, pc] = [a, b, c].map(|i| mesh.positions[i as usize]);
        if (pb - pa).cross(pc - pa).dot(normal) >= 0.0 {
            mesh.triangles.push([a, b, c]);
        } else {
            mesh.triangles.push([a, c, b]);
        }
    }
}

/// Largest distance of a vertical triangle (all three points on the relief cylinder's facets) from
/// the cylinder about the vertical line through `axis` with `radius`: exact, via the triangle's
/// projection onto the horizontal plane.
fn triangle_cylinder_deviation(p: [DVec3; 3], axis: glam::DVec2, radius: f64) -> f64 {
    let q = p.map(|x| x.truncate() - axis);
    let far = q.iter().map(|x| x.length()).fold(0.0, f64::max);
    let mut near = f64::INFINITY;
    for k in 0..3 {
        let (a, b) = (q[k], q[(k + 1) % 3]);
        let ab = b - a;
        let t = if ab.length_squared() > 0.0 { (-a.dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
        near = near.min((a + ab * t).length());
    }
    (radius - near).max(far - radius)
}

/// Segments per full turn so chords of a circle of `radius` stay within `max_deviation`.
fn arc_segments(radius: f64, sweep: f64, max_deviation: f64) -> usize {
    let step = 2.0 * (1.0 - (max_deviation / radius).min(1.0)).acos();
    ((sweep / step).ceil() as usize).max(2)
}

/// The mold as a welded, outward-wound mesh within `max_deviation` of the exact solid, as stored in
/// `f32` ([`within_stored_bound`]).
pub fn mold_mesh(design: &Design, max_deviation: f64) -> Result<Tessellation, TessError> {
    within_stored_bound(max_deviation, |target| mold_attempt(design, target))
}

fn mold_attempt(design: &Design, max_deviation: f64) -> Result<Tessellation, TessError> {
    let f = mold_field(design);
    let lv = mold_levels(design);
    let rel = mold_reliefs(design);
    let plan = pocket_plan(design);
    let (n, diag) = choose_divisions(&f, max_deviation)?;
    let mut mesh = TriMesh::default();
    let g = field_mesh(&f, n, &diag, &mut mesh);
    let n_field = mesh.triangles.len();
    let low = rings(&g);
    let field_corner = [g.index(0, 0), g.index(g.nx, 0), g.index(g.nx, g.ny), g.index(0, g.ny)];
    let push = |mesh: &mut TriMesh, p: DVec3| {
        mesh.positions.push(p);
        (mesh.positions.len() - 1) as u32
    };
    // Relief arcs (the long way round, counter-clockwise), bottom and top, sharing angles.
    let mut arcs_low: Vec<Vec<u32>> = Vec::new();
    let mut arcs_top: Vec<Vec<u32>> = Vec::new();
    let mut cyl_tris = Vec::new();
    for (k, &corner) in field_corner.iter().enumerate() {
        let (p_in, p_out, c) = (plan.relief_in[k], plan.relief_out[k], plan.relief_centres[k]);
        let a0 = (p_in - c).to_angle();
        let mut a1 = (p_out - c).to_angle();
        while a1 <= a0 {
            a1 += std::f64::consts::TAU;
        }
        let m = arc_segments(rel.radius, a1 - a0, max_deviation);
        let pts: Vec<DVec2> = (0..=m)
            .map(|i| match i {
                0 => p_in,
                i if i == m => p_out,
                i => c + rel.radius * DVec2::from_angle(a0 + (a1 - a0) * i as f64 / m as f64),
            })
            .collect();
        let lo: Vec<u32> = pts.iter().map(|p| push(&mut mesh, p.extend(rel.bottom_z))).collect();
        let hi: Vec<u32> = pts.iter().map(|p| push(&mut mesh, p.extend(rel.top_z))).collect();
        let start = mesh.triangles.len();
        for i in 0..m {
            quad(&mut mesh, lo[i], hi[i], hi[i + 1], lo[i + 1]);
        }
        cyl_tris.push((start..mesh.triangles.len(), c));
        // Relief floor: the arc and the field corner, counter-clockwise from above.
        let mut disc = lo.clone();
        disc.push(corner);
        planar_polygon(&mut mesh, &[disc], DVec3::Z);
        arcs_low.push(lo);
        arcs_top.push(hi);
    }
    // Pocket walls: the arc chain, then the notch up to the rim and down again at the next corner.
    for w in 0..4 {
        let mut lp: Vec<u32> = if w < 2 { low[w].iter().rev().copied().collect() } else { low[w].clone() };
        let next = (w + 1) % 4;
        lp.extend([*arcs_low[w].last().unwrap(), *arcs_top[w].last().unwrap(), arcs_top[next][0], arcs_low[next][0]]);
        planar_polygon(&mut mesh, &[lp], plan.wall_normals[w]);
    }
    let o = plan.block.map(|p| push(&mut mesh, p.extend(lv.top_z)));
    let d = plan.block.map(|p| push(&mut mesh, p.extend(0.0)));
    // Top: the outer rectangle with the rim (relief arcs included) as its hole.
    let hole: Vec<u32> = (0..4).rev().flat_map(|w| arcs_top[w].iter().rev().copied().collect::<Vec<_>>()).collect();
    planar_polygon(&mut mesh, &[o.to_vec(), hole], DVec3::Z);
    for s in 0..4 {
        let (a, b) = (s, (s + 1) % 4);
        quad(&mut mesh, d[a], d[b], o[b], o[a]);
    }
    quad(&mut mesh, d[0], d[3], d[2], d[1]);
    let mut measured = field_deviation(&f, &mesh, n_field, n);
    for (range, c) in cyl_tris {
        for t in &mesh.triangles[range] {
            let p = t.map(|i| mesh.positions[i as usize].as_vec3().as_dvec3());
            measured = measured.max(triangle_cylinder_deviation(p, c, rel.radius));
        }
    }
    Ok(Tessellation { mesh, divisions: n, max_deviation, measured_deviation: measured })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;
    use std::collections::HashMap;

    fn design(extra: &str) -> Design {
        Spec::from_toml(&format!("[array]\nrows = 3\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{extra}"))
            .unwrap()
            .design()
    }

    /// Every undirected edge is shared by exactly two triangles, once in each direction.
    fn assert_closed_manifold(m: &TriMesh) {
        let mut count: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                assert_ne!(a, b, "degenerate triangle");
                *count.entry((a, b)).or_default() += 1;
            }
        }
        for (&(a, b), &c) in &count {
            assert_eq!(c, 1, "directed edge {a}->{b} used {c} times");
            assert_eq!(count.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite");
        }
    }

    #[test]
    fn deviation_of_a_flat_triangle_matches_the_cap_height() {
        // Equilateral triangle on the unit sphere's cap with circumradius ρ: the deepest point is its
        // centroid, at distance √(1 − ρ²) from the centre, so the deviation is 1 − √(1 − ρ²).
        let rho = 0.3f64;
        let h = (1.0 - rho * rho).sqrt();
        let pts: Vec<DVec3> = (0..3)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 3.0;
                DVec3::new(rho * a.cos(), rho * a.sin(), h)
            })
            .collect();
        let dev = triangle_sphere_deviation(pts[0], pts[1], pts[2], DVec3::ZERO, 1.0);
        assert!((dev - (1.0 - h)).abs() < 1e-15);
    }

    #[test]
    fn meshes_are_closed_and_meet_the_bound_over_a_sweep() {
        let d = design("[material]\nlinear_shrinkage = 0.02\n");
        let exact_lens = super::super::array::lens_array_volume(&d.array);
        let exact_mold = super::super::array::mold_volume(&d);
        let mut prev_n = 0;
        for dev in [0.05, 0.01, 0.002] {
            let lens = lens_array_mesh(&d.array, dev).unwrap();
            let mold = mold_mesh(&d, dev).unwrap();
            for t in [&lens, &mold] {
                assert_closed_manifold(&t.mesh);
                assert!(t.measured_deviation <= dev, "{} > {dev}", t.measured_deviation);
                assert!(t.measured_deviation > 0.25 * dev, "grid is far finer than needed: {}", t.measured_deviation);
            }
            assert!(lens.divisions > prev_n);
            prev_n = lens.divisions;
            // The mesh lies inside the exact lens (chords), within deviation × area of the caps.
            let caps_area = 6.0 * 49.0 * 1.6;
            let vl = lens.mesh.volume();
            assert!(vl < exact_lens && exact_lens - vl < dev * caps_area, "lens volume {vl} vs {exact_lens}");
            // The mold mesh encloses more aluminium: chords of the dimples (the lenses' and the trim
            // ring's, 4 x 5 cells) and of the relief walls.
            let rel = mold_reliefs(&d);
            let relief_walls = 4.0 * std::f64::consts::TAU * rel.radius * (rel.top_z - rel.bottom_z);
            let dimples_area = 20.0 * 49.0 * 1.6;
            let vm = mold.mesh.volume();
            assert!(
                vm > exact_mold && vm - exact_mold < dev * (dimples_area * 1.1 + relief_walls),
                "mold volume {vm} vs {exact_mold}"
            );
        }
    }
}
