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

use super::brep::{EdgeUse, Face, Solid, Surface};
use super::cell::LensCell;
use crate::spec::Spec;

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
        if self.up { 1.0 } else { -1.0 }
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

fn plane(origin: DVec3, normal: DVec3) -> Surface {
    let ref_dir = if normal.z.abs() > 0.9 { DVec3::X } else { DVec3::Z };
    Surface::Plane { origin, normal, ref_dir }
}

/// Add the field's corner vertices, arcs and cell faces to `solid`. Loops are counter-clockwise seen
/// from +z, which is outside for both the lens (material below the caps) and the mold (cavity above
/// the dimples).
fn add_field(solid: &mut Solid, f: &Field) -> FieldEdges {
    let zc = f.corner_z();
    let corner: Vec<Vec<u32>> =
        (0..=f.rows).map(|j| (0..=f.cols).map(|i| solid.add_vertex(DVec3::new(f.x(i), f.y(j), zc))).collect()).collect();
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
            let surface = Surface::Sphere { centre, radius: f.radius, axis: DVec3::X, ref_dir: -DVec3::Z * s };
            let lp = vec![fwd(h[j][i]), fwd(v[i + 1][j]), rev(h[j + 1][i]), rev(v[i][j])];
            solid.faces.push(Face { surface, same_sense: f.up, loops: vec![lp] });
        }
    }
    FieldEdges { h, v, corner }
}

/// The field of the cast lens array (part frame).
pub fn lens_field(spec: &Spec) -> Field {
    let a = spec.array();
    Field {
        cols: a.cols,
        rows: a.rows,
        pitch: a.pitch,
        radius: a.lens_radius,
        origin: DVec2::ZERO,
        centre_z: a.thickness - a.lens_radius,
        up: true,
    }
}

/// Heights of the mold's levels (mold frame), for drawings and reports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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

pub fn mold_levels(spec: &Spec) -> MoldLevels {
    let s = spec.cavity_scale();
    let (a, m) = (spec.array(), spec.mold());
    let fill_z = m.floor + s * a.thickness;
    let top_z = fill_z + m.pour_margin;
    let pocket = [s * a.cols as f64 * a.pitch, s * a.rows as f64 * a.pitch];
    MoldLevels {
        cavity_scale: s,
        dimple_bottom_z: m.floor,
        fill_z,
        top_z,
        pocket,
        block: [pocket[0] + 2.0 * m.wall, pocket[1] + 2.0 * m.wall, top_z],
    }
}

/// The dimple field of the mold (mold frame).
pub fn mold_field(spec: &Spec) -> Field {
    let s = spec.cavity_scale();
    let a = spec.array();
    Field {
        cols: a.cols,
        rows: a.rows,
        pitch: s * a.pitch,
        radius: s * a.lens_radius,
        origin: DVec2::ZERO,
        centre_z: spec.mold().floor + s * a.lens_radius,
        up: false,
    }
}

/// The cast lens array as a closed solid: `rows·cols` spherical faces, four planar side walls whose
/// tops are the outer arcs, and the planar base.
pub fn lens_array_solid(spec: &Spec) -> Solid {
    let f = lens_field(spec);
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

/// The mold: an aluminium block with a pocket whose floor carries the concave dimples.
pub fn mold_solid(spec: &Spec) -> Solid {
    let f = mold_field(spec);
    let lv = mold_levels(spec);
    let wall = spec.mold().wall;
    let mut s = Solid::default();
    let fe = add_field(&mut s, &f);
    let (nx, ny) = (f.cols as usize, f.rows as usize);
    let [px, py] = lv.pocket;
    let zt = lv.top_z;
    let rect = |s: &mut Solid, x0: f64, y0: f64, x1: f64, y1: f64, z: f64| -> [u32; 4] {
        [
            s.add_vertex(DVec3::new(x0, y0, z)),
            s.add_vertex(DVec3::new(x1, y0, z)),
            s.add_vertex(DVec3::new(x1, y1, z)),
            s.add_vertex(DVec3::new(x0, y1, z)),
        ]
    };
    let q = rect(&mut s, 0.0, 0.0, px, py, zt);
    let o = rect(&mut s, -wall, -wall, px + wall, py + wall, zt);
    let d = rect(&mut s, -wall, -wall, px + wall, py + wall, 0.0);
    let low = [fe.corner[0][0], fe.corner[0][nx], fe.corner[ny][nx], fe.corner[ny][0]];
    // Pocket corner lines (field corner up to the rim), rim, outer top, outer verticals, bottom.
    let k: Vec<u32> = (0..4).map(|i| s.add_line(low[i], q[i])).collect();
    let r: Vec<u32> = (0..4).map(|i| s.add_line(q[i], q[(i + 1) % 4])).collect();
    let t: Vec<u32> = (0..4).map(|i| s.add_line(o[i], o[(i + 1) % 4])).collect();
    let u: Vec<u32> = (0..4).map(|i| s.add_line(d[i], o[i])).collect();
    let b: Vec<u32> = (0..4).map(|i| s.add_line(d[i], d[(i + 1) % 4])).collect();

    // Pocket walls, outward normals pointing into the pocket.
    let mut south: Vec<EdgeUse> = (0..nx).rev().map(|i| rev(fe.h[0][i])).collect();
    south.extend([fwd(k[0]), fwd(r[0]), rev(k[1])]);
    let mut east: Vec<EdgeUse> = (0..ny).rev().map(|j| rev(fe.v[nx][j])).collect();
    east.extend([fwd(k[1]), fwd(r[1]), rev(k[2])]);
    let mut north: Vec<EdgeUse> = (0..nx).map(|i| fwd(fe.h[ny][i])).collect();
    north.extend([fwd(k[2]), fwd(r[2]), rev(k[3])]);
    let mut west: Vec<EdgeUse> = (0..ny).map(|j| fwd(fe.v[0][j])).collect();
    west.extend([fwd(k[3]), fwd(r[3]), rev(k[0])]);
    let p0 = DVec3::new(0.0, 0.0, zt);
    let p2 = DVec3::new(px, py, zt);
    let (o0, o2) = (DVec3::new(-wall, -wall, 0.0), DVec3::new(px + wall, py + wall, 0.0));
    let faces: Vec<(Vec<Vec<EdgeUse>>, Surface)> = vec![
        (vec![south], plane(p0, DVec3::Y)),
        (vec![east], plane(p2, -DVec3::X)),
        (vec![north], plane(p2, -DVec3::Y)),
        (vec![west], plane(p0, DVec3::X)),
        // Top: outer boundary counter-clockwise from above, the rim as its hole (clockwise).
        (
            vec![vec![fwd(t[0]), fwd(t[1]), fwd(t[2]), fwd(t[3])], vec![rev(r[3]), rev(r[2]), rev(r[1]), rev(r[0])]],
            plane(p0, DVec3::Z),
        ),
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

/// Exact volume of the cast lens array (mm³): `rows · cols` cells, each by [`LensCell::volume`].
pub fn lens_array_volume(spec: &Spec) -> f64 {
    let a = spec.array();
    (a.rows as f64) * (a.cols as f64) * spec.cell().volume()
}

/// Exact volume of the mold (mm³): block minus pocket above the fill line minus the scaled part.
pub fn mold_volume(spec: &Spec) -> f64 {
    let lv = mold_levels(spec);
    let s = lv.cavity_scale;
    let block = lv.block.iter().product::<f64>();
    let headroom = lv.pocket[0] * lv.pocket[1] * spec.mold().pour_margin;
    block - headroom - s * s * s * lens_array_volume(spec)
}

/// The cell of the cavity (scaled), used where the mold's own closed forms are needed.
pub fn cavity_cell(spec: &Spec) -> LensCell {
    let s = spec.cavity_scale();
    let a = spec.array();
    LensCell::new(s * a.pitch, s * a.lens_radius, s * a.thickness).expect("scaling keeps the cell valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: &str) -> Spec {
        Spec::from_toml(&format!("[array]\nrows = 3\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{extra}")).unwrap()
    }

    #[test]
    fn lens_array_is_closed_and_counts_faces() {
        let sp = spec("");
        let s = lens_array_solid(&sp);
        s.check(1e-9).unwrap();
        assert_eq!(s.sphere_faces(), 12);
        assert_eq!(s.faces.len(), 12 + 5);
        // Euler: V − E + F = 2 for a genus-0 shell with simply connected faces.
        assert_eq!(s.vertices.len() as i64 - s.edges.len() as i64 + s.faces.len() as i64, 2);
    }

    #[test]
    fn mold_is_closed_with_a_pocket_and_shrinkage() {
        let sp = spec("[material]\nlinear_shrinkage = 0.02\n");
        let s = mold_solid(&sp);
        s.check(1e-9).unwrap();
        assert_eq!(s.sphere_faces(), 12);
        // One face (the top) has two loops: V − E + F − (L − F) = 2.
        let loops: usize = s.faces.iter().map(|f| f.loops.len()).sum();
        let chi = s.vertices.len() as i64 - s.edges.len() as i64 + 2 * s.faces.len() as i64 - loops as i64;
        assert_eq!(chi, 2);
        let lv = mold_levels(&sp);
        assert!((lv.cavity_scale - 1.0 / 0.98).abs() < 1e-15);
        assert!((lv.fill_z - (10.0 + 23.0 / 0.98)).abs() < 1e-12);
    }

    #[test]
    fn mold_volume_is_block_minus_cavity() {
        // Closed-form cross-check with an independent route: the cavity cell scaled by s has s³ volume.
        let sp = spec("[material]\nlinear_shrinkage = 0.03\n");
        let cav = cavity_cell(&sp);
        let lv = mold_levels(&sp);
        let expect = lv.block[0] * lv.block[1] * lv.block[2]
            - lv.pocket[0] * lv.pocket[1] * 3.0
            - 12.0 * cav.volume();
        assert!((mold_volume(&sp) - expect).abs() / expect < 1e-13);
    }
}
