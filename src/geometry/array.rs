//! The cast lens array and its aluminium mold as exact B-reps, built directly (no booleans) from a
//! [`Field`]: a grid of equal spheres whose caps meet exactly in the grid planes, so every cell face is
//! a spherical patch bounded by four circular arcs shared with its neighbours.
//!
//! Lens-array frame: base plane `z = 0` spanning `[0, cols·w] × [0, rows·w]`, apexes at `z = T`.
//! Mold frame: the block's bottom at `z = 0`, block corner at `(−wall, −wall)`; the pocket spans
//! `[0, s·cols·w] × [0, s·rows·w]` with the cavity scale `s = 1/(1 − shrinkage)`. The cavity is the part
//! reflected in its base plane and scaled by `s`: dimple bottoms at `z = floor`, the fill line (cast
//! base plane) at `z = floor + s·T`, the block top (pocket rim) `pour_margin` above the fill line.

use glam::{DVec2, DVec3};

use super::brep::{EdgeUse, Face, FaceSurface, Solid};
use super::design::{ArrayDesign, Design};

/// A `cols × rows` grid of equal spheres (one per cell) and which cap of them is the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Field {
    pub cols: u32,
    pub rows: u32,
    pub pitch: f64,
    pub radius: f64,
    /// Corner of the field (the `(0, 0)` grid point) in x, y.
    pub origin: DVec2,
    /// Height of every sphere centre.
    pub centre_z: f64,
    /// `true`: the upper caps (convex lenses); `false`: the lower caps (concave mold dimples).
    pub up: bool,
}

impl Field {
    /// x of grid line `i` (`0..=cols`).
    pub fn x(&self, i: u32) -> f64 {
        self.origin.x + i as f64 * self.pitch
    }
    /// y of grid line `j` (`0..=rows`).
    pub fn y(&self, j: u32) -> f64 {
        self.origin.y + j as f64 * self.pitch
    }
    fn sign(&self) -> f64 {
        if self.up {
            1.0
        } else {
            -1.0
        }
    }
    /// Sphere centre of cell `(i, j)`.
    pub fn centre(&self, i: u32, j: u32) -> DVec3 {
        DVec3::new(self.x(i) + 0.5 * self.pitch, self.y(j) + 0.5 * self.pitch, self.centre_z)
    }
    /// Height of cell `(i, j)`'s cap at `(x, y)`.
    pub fn z(&self, i: u32, j: u32, x: f64, y: f64) -> f64 {
        let c = self.centre(i, j);
        let rho2 = (x - c.x).powi(2) + (y - c.y).powi(2);
        self.centre_z + self.sign() * (self.radius * self.radius - rho2).max(0.0).sqrt()
    }
    /// Height of every grid corner (equidistant, `w/√2`, from its adjacent centres).
    pub fn corner_z(&self) -> f64 {
        let h = 0.5 * self.pitch;
        self.centre_z + self.sign() * (self.radius * self.radius - 2.0 * h * h).sqrt()
    }
    /// Height of the caps at the middle of every cell edge (half a pitch from the two centres): the
    /// ends of the arcs a section through a row of centres cuts.
    pub fn edge_z(&self) -> f64 {
        let h = 0.5 * self.pitch;
        self.centre_z + self.sign() * (self.radius * self.radius - h * h).sqrt()
    }
    pub fn extent(&self) -> DVec2 {
        DVec2::new(self.cols as f64 * self.pitch, self.rows as f64 * self.pitch)
    }
}

/// Edge indices of a field built into a solid.
struct FieldEdges {
    /// `h[j][i]`: arc on grid line `y_j` from corner `(i, j)` to `(i+1, j)`.
    h: Vec<Vec<u32>>,
    /// `v[i][j]`: arc on grid line `x_i` from corner `(i, j)` to `(i, j+1)`.
    v: Vec<Vec<u32>>,
    /// `corner[j][i]`: vertex index of grid corner `(i, j)`.
    corner: Vec<Vec<u32>>,
}

fn fwd(edge: u32) -> EdgeUse {
    EdgeUse { edge, forward: true }
}
fn rev(edge: u32) -> EdgeUse {
    EdgeUse { edge, forward: false }
}

fn plane(origin: DVec3, normal: DVec3) -> FaceSurface {
    let ref_dir = if normal.z.abs() > 0.9 { DVec3::X } else { DVec3::Z };
    FaceSurface::Plane { origin, normal, ref_dir }
}

/// Add the field's corner vertices, arcs and cell faces to `solid`. Loops are counter-clockwise seen
/// from +z, which is outside for both the lens (material below the caps) and the mold (cavity above
/// the dimples).
fn add_field(solid: &mut Solid, f: &Field) -> FieldEdges {
    let zc = f.corner_z();
    let corner: Vec<Vec<u32>> = (0..=f.rows)
        .map(|j| (0..=f.cols).map(|i| solid.add_vertex(DVec3::new(f.x(i), f.y(j), zc))).collect())
        .collect();
    let s = f.sign();
    let half = 0.5 * f.pitch;
    // Arcs run over the cap (top for lenses, bottom for dimples); see `Curve::Circle` for the sense.
    let h: Vec<Vec<u32>> = (0..=f.rows)
        .map(|j| {
            (0..f.cols)
                .map(|i| {
                    let c = DVec3::new(f.x(i) + half, f.y(j), f.centre_z);
                    solid.add_arc(corner[j as usize][i as usize], corner[j as usize][i as usize + 1], c, DVec3::Y * s)
                })
                .collect()
        })
        .collect();
    let v: Vec<Vec<u32>> = (0..=f.cols)
        .map(|i| {
            (0..f.rows)
                .map(|j| {
                    let c = DVec3::new(f.x(i), f.y(j) + half, f.centre_z);
                    solid.add_arc(corner[j as usize][i as usize], corner[j as usize + 1][i as usize], c, -DVec3::X * s)
                })
                .collect()
        })
        .collect();
    for j in 0..f.rows as usize {
        for i in 0..f.cols as usize {
            let centre = f.centre(i as u32, j as u32);
            // Pole axis horizontal and seam meridian pointing away from the cap: both off the patch.
            let surface = FaceSurface::Sphere { centre, radius: f.radius, axis: DVec3::X, ref_dir: -DVec3::Z * s };
            let lp = vec![fwd(h[j][i]), fwd(v[i + 1][j]), rev(h[j + 1][i]), rev(v[i][j])];
            solid.faces.push(Face { surface, same_sense: f.up, loops: vec![lp] });
        }
    }
    FieldEdges { h, v, corner }
}

/// The field of the cast lens array (part frame).
pub fn lens_field(array: &ArrayDesign) -> Field {
    let c = array.cell;
    Field {
        cols: array.cols,
        rows: array.rows,
        pitch: c.pitch(),
        radius: c.radius(),
        origin: DVec2::ZERO,
        centre_z: c.centre_z(),
        up: true,
    }
}

/// Heights of the mold's levels (mold frame), for drawings and reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoldLevels {
    /// Linear scale applied to the cavity, `1/(1 − shrinkage)`.
    pub cavity_scale: f64,
    /// Deepest point of the dimples (= floor thickness).
    pub dimple_bottom_z: f64,
    /// The fill line: the cast part's base plane.
    pub fill_z: f64,
    /// Block top and pocket rim.
    pub top_z: f64,
    /// Pocket size in x and y.
    pub pocket: [f64; 2],
    /// Block size in x, y, z.
    pub block: [f64; 3],
}

pub fn mold_levels(design: &Design) -> MoldLevels {
    let (a, m) = (&design.array, &design.mold);
    let s = m.cavity_scale;
    let fill_z = m.floor + s * a.cell.thickness();
    let top_z = fill_z + m.pour_margin;
    let f = mold_field(design);
    let pocket = [f.cols as f64 * f.pitch, f.rows as f64 * f.pitch];
    MoldLevels {
        cavity_scale: s,
        dimple_bottom_z: m.floor,
        fill_z,
        top_z,
        pocket,
        block: [pocket[0] + 2.0 * m.wall, pocket[1] + 2.0 * m.wall, top_z],
    }
}

/// The dimple field of the mold (mold frame): the array's cells and `mold.trim_rings` rings of
/// sacrificial cells around them ([`mold_cell`] maps a lens to its dimple).
pub fn mold_field(design: &Design) -> Field {
    let (a, m) = (&design.array, &design.mold);
    let s = m.cavity_scale;
    Field {
        cols: a.cols + 2 * m.trim_rings,
        rows: a.rows + 2 * m.trim_rings,
        pitch: s * a.cell.pitch(),
        radius: s * a.cell.radius(),
        origin: DVec2::ZERO,
        centre_z: m.floor + s * a.cell.radius(),
        up: false,
    }
}

/// The dimple of lens `(i, j)` in the mold's field. The cast part is the cavity's negative demolded by a
/// half turn about the x axis (so lens row `j` is mold row `rows − 1 − j`), inside the trim rings.
pub fn mold_cell(design: &Design, i: u32, j: u32) -> (u32, u32) {
    let (a, n) = (&design.array, design.mold.trim_rings);
    debug_assert!(i < a.cols && j < a.rows, "lens ({i}, {j}) outside the {}x{} array", a.cols, a.rows);
    (i + n, a.rows - 1 - j + n)
}

/// The array's outline in the mold frame (`[lo, hi]` corners): where the casting is trimmed, the trim
/// rings' ridge lines nearest the lenses (the whole pocket when `mold.trim_rings = 0`).
pub fn trim_outline(design: &Design) -> [DVec2; 2] {
    let (f, n) = (mold_field(design), design.mold.trim_rings);
    let lo = DVec2::new(f.x(n), f.y(n));
    [lo, DVec2::new(f.x(f.cols - n), f.y(f.rows - n))]
}

/// The cast lens array as a closed solid: `rows·cols` spherical faces, four planar side walls whose
/// tops are the outer arcs, and the planar base.
pub fn lens_array_solid(array: &ArrayDesign) -> Solid {
    let f = lens_field(array);
    let mut s = Solid::default();
    let fe = add_field(&mut s, &f);
    let (nx, ny) = (f.cols as usize, f.rows as usize);
    let ext = f.extent();
    let b = [
        s.add_vertex(DVec3::new(0.0, 0.0, 0.0)),
        s.add_vertex(DVec3::new(ext.x, 0.0, 0.0)),
        s.add_vertex(DVec3::new(ext.x, ext.y, 0.0)),
        s.add_vertex(DVec3::new(0.0, ext.y, 0.0)),
    ];
    let top = [fe.corner[0][0], fe.corner[0][nx], fe.corner[ny][nx], fe.corner[ny][0]];
    // Vertical corner lines, base up to the field corner.
    let c: Vec<u32> = (0..4).map(|k| s.add_line(b[k], top[k])).collect();
    // Base edges around the rectangle: b0→b1→b2→b3→b0.
    let e: Vec<u32> = (0..4).map(|k| s.add_line(b[k], b[(k + 1) % 4])).collect();

    let mut south = vec![fwd(e[0]), fwd(c[1])];
    south.extend((0..nx).rev().map(|i| rev(fe.h[0][i])));
    south.push(rev(c[0]));
    let mut east = vec![fwd(e[1]), fwd(c[2])];
    east.extend((0..ny).rev().map(|j| rev(fe.v[nx][j])));
    east.push(rev(c[1]));
    let mut north = vec![fwd(e[2]), fwd(c[3])];
    north.extend((0..nx).map(|i| fwd(fe.h[ny][i])));
    north.push(rev(c[2]));
    let mut west = vec![fwd(e[3]), fwd(c[0])];
    west.extend((0..ny).map(|j| fwd(fe.v[0][j])));
    west.push(rev(c[3]));
    let o = DVec3::ZERO;
    let far = DVec3::new(ext.x, ext.y, 0.0);
    for (lp, surface) in [
        (south, plane(o, -DVec3::Y)),
        (east, plane(far, DVec3::X)),
        (north, plane(far, DVec3::Y)),
        (west, plane(o, -DVec3::X)),
        (vec![rev(e[3]), rev(e[2]), rev(e[1]), rev(e[0])], plane(o, -DVec3::Z)),
    ] {
        s.faces.push(Face { surface, same_sense: true, loops: vec![lp] });
    }
    s
}

/// How far from a pocket corner each relief circle cuts the two walls: a quarter of its radius.
pub fn relief_overlap(radius: f64) -> f64 {
    0.25 * radius
}

/// Offset (per axis, outward) of a relief centre from its pocket corner, such that the circle of
/// `radius` cuts both walls [`relief_overlap`] from the corner.
pub fn relief_offset(radius: f64) -> f64 {
    let d = relief_overlap(radius);
    0.5 * (-d + (2.0 * radius * radius - d * d).sqrt())
}

/// How far a relief reaches into the wall beyond the pocket, per axis.
pub fn relief_reach(radius: f64) -> f64 {
    relief_offset(radius) + radius
}

/// The four dog-bone reliefs: vertical holes of the corner end mill's radius, one per pocket corner,
/// from the rim down to the field corner height, so the cast part's square corners can be milled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reliefs {
    pub radius: f64,
    /// Distance from the corner at which the circle cuts each wall.
    pub overlap: f64,
    /// Centres, counter-clockwise from the `(0, 0)` corner.
    pub centres: [[f64; 2]; 4],
    /// Flat bottom (the height of the field's corner points).
    pub bottom_z: f64,
    pub top_z: f64,
}

/// The pocket in plan (mold frame, x–y) with its dog-bone reliefs and the block around it: the one
/// description of the outline that the B-rep ([`mold_solid`]), the mesh
/// ([`super::tessellate::mold_mesh`]) and the shop drawing all walk, so a change to the reliefs is one
/// edit. Corners run counter-clockwise from the origin; wall `k` leaves corner `k` for corner `k + 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PocketPlan {
    pub corners: [DVec2; 4],
    /// Normal of wall `k` out of the aluminium, into the pocket.
    pub wall_normals: [DVec3; 4],
    /// Where relief `k` cuts the arriving wall (`k − 1`) and the leaving wall (`k`), each
    /// [`relief_overlap`] from the corner.
    pub relief_in: [DVec2; 4],
    pub relief_out: [DVec2; 4],
    /// Relief centres, [`relief_offset`] outward along both axes from their corners.
    pub relief_centres: [DVec2; 4],
    /// The block's outline, counter-clockwise from `(−wall, −wall)`.
    pub block: [DVec2; 4],
}

pub fn pocket_plan(design: &Design) -> PocketPlan {
    let [px, py] = mold_levels(design).pocket;
    let (wall, r) = (design.mold.wall, design.mold.corner_radius);
    let corners = [DVec2::ZERO, DVec2::new(px, 0.0), DVec2::new(px, py), DVec2::new(0.0, py)];
    let leaving = [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y];
    let arriving = |k: usize| leaving[(k + 3) % 4];
    let (overlap, offset) = (relief_overlap(r), relief_offset(r));
    PocketPlan {
        corners,
        wall_normals: [DVec3::Y, -DVec3::X, -DVec3::Y, DVec3::X],
        relief_in: std::array::from_fn(|k| corners[k] - overlap * arriving(k)),
        relief_out: std::array::from_fn(|k| corners[k] + overlap * leaving[k]),
        // Outward diagonal of corner k: minus the leaving and plus the arriving wall direction.
        relief_centres: std::array::from_fn(|k| corners[k] + offset * (-leaving[k] + arriving(k))),
        block: [
            DVec2::new(-wall, -wall),
            DVec2::new(px + wall, -wall),
            DVec2::new(px + wall, py + wall),
            DVec2::new(-wall, py + wall),
        ],
    }
}

pub fn mold_reliefs(design: &Design) -> Reliefs {
    let r = design.mold.corner_radius;
    Reliefs {
        radius: r,
        overlap: relief_overlap(r),
        centres: pocket_plan(design).relief_centres.map(|c| c.to_array()),
        bottom_z: mold_field(design).corner_z(),
        top_z: mold_levels(design).top_z,
    }
}

/// Cavity volume one relief adds outside the pocket: the disc minus its cap inside the pocket
/// quadrant (triangle corner–A–B plus the circular segment over chord AB), times its depth.
pub fn relief_volume(rel: &Reliefs) -> f64 {
    let (r, d) = (rel.radius, rel.overlap);
    let theta = 2.0 * (d / (std::f64::consts::SQRT_2 * r)).asin();
    let inside = 0.5 * d * d + 0.5 * r * r * (theta - theta.sin());
    (std::f64::consts::PI * r * r - inside) * (rel.top_z - rel.bottom_z)
}

/// The mold: an aluminium block with a pocket whose floor carries the concave dimples, and a
/// dog-bone relief in each pocket corner.
pub fn mold_solid(design: &Design) -> Solid {
    let f = mold_field(design);
    let lv = mold_levels(design);
    let rel = mold_reliefs(design);
    let plan = pocket_plan(design);
    let mut s = Solid::default();
    let fe = add_field(&mut s, &f);
    let (nx, ny) = (f.cols as usize, f.rows as usize);
    let zt = lv.top_z;
    let zb = rel.bottom_z;
    let o = plan.block.map(|p| s.add_vertex(p.extend(zt)));
    let d = plan.block.map(|p| s.add_vertex(p.extend(0.0)));
    let low = [fe.corner[0][0], fe.corner[0][nx], fe.corner[ny][nx], fe.corner[ny][0]];
    // Per corner k: where the relief cuts the arriving wall (in) and the leaving wall (out), at the
    // relief bottom and at the rim; the floor segments from the field corner; the verticals; the arcs.
    struct Corner {
        s_in: u32,
        s_out: u32,
        v_in: u32,
        v_out: u32,
        arc_low: u32,
        arc_top: u32,
    }
    let corners: Vec<Corner> = (0..4)
        .map(|k| {
            let (p_in, p_out, c) = (plan.relief_in[k], plan.relief_out[k], plan.relief_centres[k]);
            let l_in = s.add_vertex(p_in.extend(zb));
            let l_out = s.add_vertex(p_out.extend(zb));
            let u_in = s.add_vertex(p_in.extend(zt));
            let u_out = s.add_vertex(p_out.extend(zt));
            Corner {
                s_in: s.add_line(low[k], l_in),
                s_out: s.add_line(low[k], l_out),
                v_in: s.add_line(l_in, u_in),
                v_out: s.add_line(l_out, u_out),
                // The long way round, outside the pocket: counter-clockwise about +z.
                arc_low: s.add_arc(l_in, l_out, c.extend(zb), DVec3::Z),
                arc_top: s.add_arc(u_in, u_out, c.extend(zt), DVec3::Z),
            }
        })
        .collect();
    // Rim segments between the reliefs, outer top, outer verticals, bottom.
    let rim: Vec<u32> = (0..4)
        .map(|w| s.add_line(s.edges[corners[w].v_out as usize].end, s.edges[corners[(w + 1) % 4].v_in as usize].end))
        .collect();
    let t: Vec<u32> = (0..4).map(|i| s.add_line(o[i], o[(i + 1) % 4])).collect();
    let u: Vec<u32> = (0..4).map(|i| s.add_line(d[i], o[i])).collect();
    let b: Vec<u32> = (0..4).map(|i| s.add_line(d[i], d[(i + 1) % 4])).collect();

    // Pocket walls: the arc chain from corner w+1 back to corner w, then up through the relief notch
    // at corner w, along the rim, and down the notch at corner w+1.
    let chains: [Vec<EdgeUse>; 4] = [
        (0..nx).rev().map(|i| rev(fe.h[0][i])).collect(),
        (0..ny).rev().map(|j| rev(fe.v[nx][j])).collect(),
        (0..nx).map(|i| fwd(fe.h[ny][i])).collect(),
        (0..ny).map(|j| fwd(fe.v[0][j])).collect(),
    ];
    for w in 0..4 {
        let (cw, cn) = (&corners[w], &corners[(w + 1) % 4]);
        let mut lp = chains[w].clone();
        lp.extend([fwd(cw.s_out), fwd(cw.v_out), fwd(rim[w]), rev(cn.v_in), rev(cn.s_in)]);
        let surface = plane(plan.corners[w].extend(zt), plan.wall_normals[w]);
        s.faces.push(Face { surface, same_sense: true, loops: vec![lp] });
    }
    for (k, c) in corners.iter().enumerate() {
        let centre = plan.relief_centres[k];
        // Relief wall: aluminium outside the cylinder, so the solid's normal points to the axis.
        let ref_dir = (plan.corners[k] - centre).normalize().extend(0.0);
        s.faces.push(Face {
            surface: FaceSurface::Cylinder { origin: centre.extend(zb), axis: DVec3::Z, ref_dir, radius: rel.radius },
            same_sense: false,
            loops: vec![vec![fwd(c.v_in), fwd(c.arc_top), rev(c.v_out), rev(c.arc_low)]],
        });
        // Relief floor: the disc outside the pocket, at the field corner height.
        s.faces.push(Face {
            surface: plane(centre.extend(zb), DVec3::Z),
            same_sense: true,
            loops: vec![vec![fwd(c.arc_low), rev(c.s_out), fwd(c.s_in)]],
        });
    }
    // Top: outer boundary counter-clockwise from above; the rim with its relief arcs as the hole.
    let mut hole = Vec::new();
    for w in (0..4).rev() {
        hole.push(rev(rim[w]));
        hole.push(rev(corners[w].arc_top));
    }
    let p0 = DVec3::new(0.0, 0.0, zt);
    let (o0, o2) = (plan.block[0].extend(0.0), plan.block[2].extend(0.0));
    let faces: Vec<(Vec<Vec<EdgeUse>>, FaceSurface)> = vec![
        (vec![vec![fwd(t[0]), fwd(t[1]), fwd(t[2]), fwd(t[3])], hole], plane(p0, DVec3::Z)),
        (vec![vec![fwd(b[0]), fwd(u[1]), rev(t[0]), rev(u[0])]], plane(o0, -DVec3::Y)),
        (vec![vec![fwd(b[1]), fwd(u[2]), rev(t[1]), rev(u[1])]], plane(o2, DVec3::X)),
        (vec![vec![fwd(b[2]), fwd(u[3]), rev(t[2]), rev(u[2])]], plane(o2, DVec3::Y)),
        (vec![vec![fwd(b[3]), fwd(u[0]), rev(t[3]), rev(u[3])]], plane(o0, -DVec3::X)),
        (vec![vec![rev(b[3]), rev(b[2]), rev(b[1]), rev(b[0])]], plane(o0, -DVec3::Z)),
    ];
    for (loops, surface) in faces {
        s.faces.push(Face { surface, same_sense: true, loops });
    }
    s
}

/// Exact volume of the cast lens array (mm³): `rows · cols` cells, each by [`super::cell::LensCell::volume`].
pub fn lens_array_volume(array: &ArrayDesign) -> f64 {
    (array.rows as f64) * (array.cols as f64) * array.cell.volume()
}

/// Exact volume of the mold (mm³): block minus pocket above the fill line minus the scaled cast, whose
/// cells are the lenses' and the trim rings' ([`mold_field`]).
pub fn mold_volume(design: &Design) -> f64 {
    let lv = mold_levels(design);
    let s = lv.cavity_scale;
    let block = lv.block.iter().product::<f64>();
    let headroom = lv.pocket[0] * lv.pocket[1] * design.mold.pour_margin;
    let f = mold_field(design);
    let cast = (f.rows as f64) * (f.cols as f64) * design.array.cell.volume();
    block - headroom - s * s * s * cast - 4.0 * relief_volume(&mold_reliefs(design))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;

    fn design(extra: &str) -> Design {
        Spec::from_toml(&format!("[array]\nrows = 3\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{extra}"))
            .unwrap()
            .design()
    }

    #[test]
    fn lens_array_is_closed_and_counts_faces() {
        let s = lens_array_solid(&design("").array);
        s.check(1e-9).unwrap();
        assert_eq!(s.sphere_faces(), 12);
        assert_eq!(s.faces.len(), 12 + 5);
        // Euler: V − E + F = 2 for a genus-0 shell with simply connected faces.
        assert_eq!(s.vertices.len() as i64 - s.edges.len() as i64 + s.faces.len() as i64, 2);
    }

    #[test]
    fn mold_is_closed_with_a_pocket_and_shrinkage() {
        let d = design("[material]\nlinear_shrinkage = 0.02\n");
        let s = mold_solid(&d);
        s.check(1e-9).unwrap();
        // The 3x4 lenses and one ring of trim cells (the default) around them.
        assert_eq!(s.sphere_faces(), 5 * 6);
        assert_eq!(mold_solid(&design("[mold]\ntrim_rings = 0\n")).sphere_faces(), 12);
        // One face (the top) has two loops: V − E + F − (L − F) = 2.
        let loops: usize = s.faces.iter().map(|f| f.loops.len()).sum();
        let chi = s.vertices.len() as i64 - s.edges.len() as i64 + 2 * s.faces.len() as i64 - loops as i64;
        assert_eq!(chi, 2);
        let lv = mold_levels(&d);
        assert!((lv.cavity_scale - 1.0 / 0.98).abs() < 1e-15);
        assert!((lv.fill_z - (10.0 + 23.0 / 0.98)).abs() < 1e-12);
        assert!((lv.pocket[0] - 6.0 * 7.0 / 0.98).abs() < 1e-12 && (lv.pocket[1] - 5.0 * 7.0 / 0.98).abs() < 1e-12);
    }

    /// A lens's dimple by the demolding transform: the cast part is the cavity turned over about the x
    /// axis, so its lens centre `(x, y)` (lens frame, `y` from the base's first row) sits in the mold at
    /// `(n·p + s·x, n·p + s·(rows·w − y))`, `p = s·w` the mold pitch and `n` the trim rings.
    #[test]
    fn a_lens_maps_to_its_dimple_inside_the_trim_rings() {
        for rings in 0..=2u32 {
            let d = design(&format!("[material]\nlinear_shrinkage = 0.02\n[mold]\ntrim_rings = {rings}\n"));
            let f = mold_field(&d);
            let (s, w, n) = (1.0 / 0.98, 7.0, rings as f64);
            let p = s * w;
            for (i, j) in [(0, 0), (3, 0), (1, 2), (3, 2)] {
                let (x, y) = ((i as f64 + 0.5) * w, (j as f64 + 0.5) * w);
                let (di, dj) = mold_cell(&d, i, j);
                let c = f.centre(di, dj);
                let want = DVec2::new(n * p + s * x, n * p + s * (3.0 * w - y));
                assert!((c.truncate() - want).length() < 1e-12, "rings {rings}, lens ({i}, {j}): {c} vs {want}");
            }
            // The trim outline is the lenses' cells: n pitches in from the pocket, 4 x 3 lenses wide.
            let [lo, hi] = trim_outline(&d);
            assert!((lo - DVec2::splat(n * p)).length() < 1e-12, "rings {rings}: {lo}");
            assert!((hi - lo - DVec2::new(4.0 * p, 3.0 * p)).length() < 1e-12, "rings {rings}: {hi}");
        }
    }
}
