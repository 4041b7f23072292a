//! The mold's shop drawing as a [`Drawing`] (written as `mold-drawing.dxf` and `.svg`): a top view, a
//! section A–A through the middle row of dimples with the exact arcs, an enlarged detail B of the
//! first two dimples, key dimensions, the ISO 1101 surface-profile tolerance and a title block.
//!
//! All values are as machined (the cavity already scaled for shrinkage) and in the mold frame of
//! `mold.step`: block bottom at `z = 0`, pocket corner at the origin. The top view is drawn at its
//! own x, y; the section and the detail are placed below it (section x = mold x, y = section
//! origin plus z). Dimensions are drawn as lines, arrow heads and text (not associative DIMENSION entities, which
//! need per-dimension anonymous blocks that every reader renders differently).

use glam::DVec2;

use super::machining::MachiningAids;
use super::Job;
use crate::export::drawing::{bulge, Align, Drawing, LineType, Shape, Vertex};
use crate::geometry::array::{
    mold_field, mold_levels, mold_reliefs, pocket_plan, trim_outline, Field, MoldLevels, PocketPlan, Reliefs,
};
use crate::geometry::design::Design;
use crate::num::{fmt_dim, trimmed};

/// Layer names of the shop drawing.
pub const TOP_VIEW: &str = "TOP_VIEW";
pub const RIDGES: &str = "RIDGES";
pub const CENTRES: &str = "CENTRES";
pub const SECTION_LINE: &str = "SECTION_LINE";
pub const SECTION_A: &str = "SECTION_A";
pub const DETAIL_B: &str = "DETAIL_B";
pub const FILL_LINE: &str = "FILL_LINE";
pub const DIMENSIONS: &str = "DIMENSIONS";
pub const TOLERANCE: &str = "TOLERANCE";
pub const NOTES: &str = "NOTES";
/// The array's outline inside the trim rings, where the casting is cut (only with `mold.trim_rings > 0`).
pub const TRIM_LINE: &str = "TRIM_LINE";

/// Text height (mm) of dimensions and notes, ISO 3098's 3.5 mm for titles and 2.5 mm otherwise.
const TEXT: f64 = 2.5;
const ARROW: f64 = 2.5;

/// Where the views sit and what they show; the drawing is built from it, and tests read it.
#[derive(Debug, Clone, PartialEq)]
pub struct ShopLayout {
    /// Drawing y of the section view's `z = 0` (section x = mold x).
    pub section_origin_y: f64,
    /// Grid row the section cuts through (its dimple centres), and that row's y in the mold frame.
    pub section_row: u32,
    pub section_y: f64,
    /// Detail B: scale, the section-frame point `(x, z)` that maps to `detail_origin`.
    pub detail_scale: f64,
    pub detail_anchor: DVec2,
    pub detail_origin: DVec2,
}

impl ShopLayout {
    /// Section point `(x, z)` in drawing coordinates.
    pub fn section(&self, x: f64, z: f64) -> DVec2 {
        DVec2::new(x, self.section_origin_y + z)
    }
    /// Section point `(x, z)` in the enlarged detail.
    pub fn detail(&self, x: f64, z: f64) -> DVec2 {
        self.detail_origin + self.detail_scale * (DVec2::new(x, z) - self.detail_anchor)
    }
}

/// Standard enlargement for the detail view: the largest of 1, 2, 5, 10, 20, 50 that keeps two and a
/// half dimples within ~90 mm.
fn detail_scale(pitch: f64) -> f64 {
    let target = 90.0 / (2.5 * pitch);
    [50.0, 20.0, 10.0, 5.0, 2.0, 1.0].into_iter().find(|&k| k <= target).unwrap_or(1.0)
}

pub fn shop_layout(design: &Design) -> ShopLayout {
    let lv = mold_levels(design);
    let f = mold_field(design);
    let wall = design.mold.wall;
    let row = f.rows / 2;
    let section_origin_y = -wall - 40.0 - lv.top_z;
    let k = detail_scale(f.pitch);
    let anchor = DVec2::new(-0.3 * f.pitch, lv.dimple_bottom_z - 0.2 * f.pitch);
    let top = lv.dimple_bottom_z + f.radius + 0.15 * f.pitch;
    let origin = DVec2::new(-wall, section_origin_y - 45.0 - k * (top - anchor.y));
    ShopLayout {
        section_origin_y,
        section_row: row,
        section_y: f.y(row) + 0.5 * f.pitch,
        detail_scale: k,
        detail_anchor: anchor,
        detail_origin: origin,
    }
}

/// Which way a linear dimension measures.
#[derive(Clone, Copy, PartialEq)]
enum Axis {
    X,
    Y,
}

/// A filled arrow head with its tip at `tip`, pointing along unit `dir`.
fn arrow(d: &mut Drawing, layer: usize, tip: DVec2, dir: DVec2) {
    let back = tip - ARROW * dir;
    let side = dir.perp() * (ARROW / 6.0);
    d.add(layer, Shape::Triangle([tip, back + side, back - side]));
}

/// A linear dimension between feature points `p1` and `p2` measured along `axis`, its dimension line
/// `at` (a y for X, an x for Y), with extension lines, arrow heads and `text` (the true value, which
/// differs from the drawn distance in a scaled detail).
fn dim(d: &mut Drawing, layer: usize, p1: DVec2, p2: DVec2, axis: Axis, at: f64, text: &str) {
    let (gap, over) = (1.0, 2.0);
    let (a, b, u) = match axis {
        Axis::X => (DVec2::new(p1.x.min(p2.x), at), DVec2::new(p1.x.max(p2.x), at), DVec2::X),
        Axis::Y => (DVec2::new(at, p1.y.min(p2.y)), DVec2::new(at, p1.y.max(p2.y)), DVec2::Y),
    };
    for (p, q) in [
        (p1, if (p1 - a).dot(u).abs() < (p1 - b).dot(u).abs() { a } else { b }),
        (p2, if (p2 - a).dot(u).abs() < (p2 - b).dot(u).abs() { a } else { b }),
    ] {
        let dir = (q - p).normalize_or_zero();
        if dir != DVec2::ZERO {
            d.line(layer, p + gap * dir, q + over * dir);
        }
    }
    let len = (b - a).length();
    let text_len = 0.7 * TEXT * text.chars().count() as f64;
    let inside = len > 2.0 * ARROW + 1.0;
    if inside {
        d.line(layer, a, b);
        arrow(d, layer, a, -u);
        arrow(d, layer, b, u);
    } else {
        // Too short for arrows inside: arrows outside pointing in, with short tails.
        d.line(layer, a - (ARROW + 2.0) * u, b + (ARROW + 2.0) * u);
        arrow(d, layer, a, u);
        arrow(d, layer, b, -u);
    }
    let fits = len > text_len + 2.0;
    let (pos, align) = if fits { (0.5 * (a + b), Align::Centre) } else { (b + (ARROW + 3.0) * u, Align::Left) };
    let lift = u.perp() * 0.8;
    let angle = if axis == Axis::Y { std::f64::consts::FRAC_PI_2 } else { 0.0 };
    d.add(layer, Shape::Text { at: pos + lift, height: TEXT, text: text.to_string(), align, angle });
}

/// An ISO 1101 feature control frame (symbol cell, tolerance cell) with its lower-left corner at `at`.
fn control_frame(d: &mut Drawing, layer: usize, at: DVec2, symbol: &str, value: &str) -> DVec2 {
    let h = 2.4 * TEXT;
    let w2 = 0.9 * TEXT * value.chars().count() as f64 + 2.0;
    d.polygon(layer, &[at, at + DVec2::new(h + w2, 0.0), at + DVec2::new(h + w2, h), at + DVec2::new(0.0, h)]);
    d.line(layer, at + DVec2::new(h, 0.0), at + DVec2::new(h, h));
    d.text(layer, at + DVec2::new(0.5 * h, 0.5 * (h - TEXT)), TEXT, symbol, Align::Centre);
    d.text(layer, at + DVec2::new(h + 0.5 * w2, 0.5 * (h - TEXT)), TEXT, value, Align::Centre);
    // Where a leader attaches: the middle of the frame's left side.
    at + DVec2::new(0.0, 0.5 * h)
}

/// The section profile through a row of dimple centres, in section coordinates `(x, z)`: the closed
/// boundary of the cut block, counter-clockwise, with each dimple an exact arc of radius `s·R` (a
/// bulged vertex). The section plane contains the sphere centres, so the arcs are great circles.
pub fn section_profile(design: &Design) -> Vec<Vertex> {
    let lv = mold_levels(design);
    let f = mold_field(design);
    let wall = design.mold.wall;
    let [px, _] = lv.pocket;
    let top = lv.top_z;
    let half = 0.5 * f.pitch;
    // Height of the arcs' ends: the cell edges, half a pitch from the sphere centres.
    let z_edge = f.edge_z();
    let v = |x: f64, z: f64, bulge: f64| Vertex { p: DVec2::new(x, z), bulge };
    let mut out = vec![v(-wall, 0.0, 0.0), v(px + wall, 0.0, 0.0), v(px + wall, top, 0.0), v(px, top, 0.0)];
    // Right to left along the dimples: each arc runs clockwise about its centre, below it.
    for i in (0..f.cols).rev() {
        let (a, b) = (DVec2::new(f.x(i + 1), z_edge), DVec2::new(f.x(i), z_edge));
        let c = DVec2::new(f.x(i) + half, f.centre_z);
        out.push(Vertex { p: a, bulge: bulge(a, b, c, false) });
    }
    out.extend([v(0.0, z_edge, 0.0), v(0.0, top, 0.0), v(-wall, top, 0.0)]);
    out
}

/// The pocket's outline in the top view, counter-clockwise: the four walls, each corner replaced by
/// its dog-bone relief — an arc of the corner radius the long way round, outside the pocket, from
/// where it cuts the arriving wall to where it cuts the leaving one.
pub fn pocket_outline(design: &Design) -> Vec<Vertex> {
    let plan = pocket_plan(design);
    (0..4)
        .flat_map(|k| {
            let (p_in, p_out) = (plan.relief_in[k], plan.relief_out[k]);
            let arc = bulge(p_in, p_out, plan.relief_centres[k], true);
            [Vertex { p: p_in, bulge: arc }, Vertex { p: p_out, bulge: 0.0 }]
        })
        .collect()
}

/// Layer indices of the shop drawing.
struct Layers {
    top_view: usize,
    ridges: usize,
    centres: usize,
    section_line: usize,
    section: usize,
    detail: usize,
    fill: usize,
    dims: usize,
    tolerance: usize,
    notes: usize,
    trim: usize,
}

impl Layers {
    fn declare(d: &mut Drawing) -> Self {
        Self {
            top_view: d.layer(TOP_VIEW, 7, LineType::Continuous, 50),
            ridges: d.layer(RIDGES, 8, LineType::Continuous, 18),
            centres: d.layer(CENTRES, 4, LineType::Center, 18),
            section_line: d.layer(SECTION_LINE, 1, LineType::Center, 35),
            section: d.layer(SECTION_A, 7, LineType::Continuous, 50),
            detail: d.layer(DETAIL_B, 7, LineType::Continuous, 50),
            fill: d.layer(FILL_LINE, 6, LineType::Phantom, 18),
            dims: d.layer(DIMENSIONS, 3, LineType::Continuous, 18),
            tolerance: d.layer(TOLERANCE, 1, LineType::Continuous, 25),
            notes: d.layer(NOTES, 7, LineType::Continuous, 25),
            trim: d.layer(TRIM_LINE, 1, LineType::Phantom, 35),
        }
    }
}

/// What every view of the shop drawing reads: the mold as designed, where the views sit, the layers.
struct Views<'a> {
    job: &'a Job,
    lv: MoldLevels,
    /// The dimple field.
    f: Field,
    plan: PocketPlan,
    rel: Reliefs,
    lay: ShopLayout,
    wall: f64,
    /// Height of the ridges between dimples at mid-edge: the ends of the section's arcs.
    z_edge: f64,
    layers: Layers,
}

/// Build the shop drawing; `fab` supplies the tolerance zone and the tool notes.
pub fn shop_drawing(job: &Job, fab: &MachiningAids) -> Drawing {
    let design = job.design;
    let lv = mold_levels(&design);
    let f = mold_field(&design);
    let mut d = Drawing::new(format!("lensmold {}: {} mold shop drawing", env!("CARGO_PKG_VERSION"), job.name));
    d.notes = vec![
        "units mm; mold frame of mold.step (block bottom z = 0, pocket corner at the origin); all values as machined"
            .to_string(),
        format!("cavity scaled x{} for material.linear_shrinkage = {}", lv.cavity_scale, job.linear_shrinkage),
    ];
    let v = Views {
        job,
        lv,
        f,
        plan: pocket_plan(&design),
        rel: mold_reliefs(&design),
        lay: shop_layout(&design),
        wall: design.mold.wall,
        z_edge: f.edge_z(),
        layers: Layers::declare(&mut d),
    };
    top_view(&mut d, &v);
    section_view(&mut d, &v);
    detail_view(&mut d, &v, fab);
    title_block(&mut d, &v, fab);
    d
}

/// Top view: the block, the pocket with its reliefs, the ridges and dimple centres, the section plane
/// A–A, the plan dimensions and the caption.
fn top_view(d: &mut Drawing, v: &Views) {
    let (f, l, wall) = (&v.f, &v.layers, v.wall);
    let [px, py] = v.lv.pocket;
    d.polygon(l.top_view, &v.plan.block);
    d.add(l.top_view, Shape::Polyline { vertices: pocket_outline(&v.job.design), closed: true });
    relief_leader(d, v);
    for i in 1..f.cols {
        d.line(l.ridges, DVec2::new(f.x(i), 0.0), DVec2::new(f.x(i), py));
    }
    for j in 1..f.rows {
        d.line(l.ridges, DVec2::new(0.0, f.y(j)), DVec2::new(px, f.y(j)));
    }
    let mark = 0.15 * f.pitch;
    for j in 0..f.rows {
        for i in 0..f.cols {
            let c = f.centre(i, j).truncate();
            d.line(l.centres, c - DVec2::X * mark, c + DVec2::X * mark);
            d.line(l.centres, c - DVec2::Y * mark, c + DVec2::Y * mark);
        }
    }
    // Section plane A–A through the middle row, arrows toward +y (the direction of viewing).
    let y = v.lay.section_y;
    let (xa, xb) = (-wall - 5.0, px + wall + 5.0);
    d.line(l.section_line, DVec2::new(xa, y), DVec2::new(xb, y));
    for x in [xa + 2.0, xb - 2.0] {
        let base = DVec2::new(x, y);
        d.line(l.section_line, base, base + DVec2::new(0.0, 6.0));
        arrow(d, l.section_line, base + DVec2::new(0.0, 6.0 + ARROW), DVec2::Y);
        d.text(l.section_line, base + DVec2::new(0.0, 6.0 + ARROW + 1.5), 3.5, "A", Align::Centre);
    }
    top_dimensions(d, v);
    let a = &v.job.design.array;
    let rings = v.job.design.mold.trim_rings;
    let caption = if rings == 0 {
        format!("TOP VIEW - {} x {} DIMPLES SR{} ON {} GRID", a.cols, a.rows, fmt_dim(f.radius), fmt_dim(f.pitch))
    } else {
        // The outline the casting is trimmed to, between the lenses and the sacrificial ring(s).
        let [lo, hi] = trim_outline(&v.job.design);
        d.polygon(l.trim, &[lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)]);
        format!(
            "TOP VIEW - {} x {} DIMPLES SR{} ON {} GRID: {} x {} LENSES INSIDE {} TRIM RING{} (PHANTOM: TRIM LINE)",
            f.cols,
            f.rows,
            fmt_dim(f.radius),
            fmt_dim(f.pitch),
            a.cols,
            a.rows,
            rings,
            if rings == 1 { "" } else { "S" }
        )
    };
    d.text(l.notes, DVec2::new(-wall, py + wall + 26.0), 3.5, caption, Align::Left);
}

/// The corner reliefs' callout: a leader from inside the wall band above the pocket to the relief of
/// corner 2, its text ending left of it.
fn relief_leader(d: &mut Drawing, v: &Views) {
    let (rel, dims) = (&v.rel, v.layers.dims);
    let tip = v.plan.relief_centres[2] + rel.radius * DVec2::from_angle(0.75 * std::f64::consts::PI);
    let from = tip + DVec2::new(-5.0, 0.4 * v.wall);
    d.line(dims, from, tip);
    arrow(d, dims, tip, (tip - from).normalize());
    d.line(dims, from, from - DVec2::new(4.0, 0.0));
    d.text(
        dims,
        from - DVec2::new(5.0, 0.5 * TEXT),
        TEXT,
        format!("4x R{} CORNER RELIEF, DEPTH {}", fmt_dim(rel.radius), fmt_dim(rel.top_z - rel.bottom_z)),
        Align::Right,
    );
}

/// Plan dimensions: block and pocket along x above, along y to the right; pitch, first centre and
/// wall along the bottom.
fn top_dimensions(d: &mut Drawing, v: &Views) {
    let (f, dims, wall) = (&v.f, v.layers.dims, v.wall);
    let [px, py] = v.lv.pocket;
    let (ytop, xr) = (py + wall, px + wall);
    let block_x = fmt_dim(px + 2.0 * wall);
    dim(d, dims, DVec2::new(-wall, ytop), DVec2::new(px + wall, ytop), Axis::X, ytop + 18.0, &block_x);
    dim(d, dims, DVec2::new(0.0, py), DVec2::new(px, py), Axis::X, ytop + 9.0, &fmt_dim(px));
    dim(d, dims, DVec2::new(xr, -wall), DVec2::new(xr, py + wall), Axis::Y, xr + 22.0, &fmt_dim(py + 2.0 * wall));
    dim(d, dims, DVec2::new(px, 0.0), DVec2::new(px, py), Axis::Y, xr + 13.0, &fmt_dim(py));
    let c00 = f.centre(0, 0).truncate();
    if f.cols >= 2 {
        dim(d, dims, c00, f.centre(1, 0).truncate(), Axis::X, -0.5 * wall, &fmt_dim(f.pitch));
    }
    dim(d, dims, DVec2::new(0.0, 0.0), c00, Axis::X, -0.75 * wall, &fmt_dim(0.5 * f.pitch));
    dim(d, dims, DVec2::new(-wall, 0.0), DVec2::ZERO, Axis::X, -wall - 6.0, &format!("{} WALL", fmt_dim(wall)));
}

/// Section A–A: the cut profile with its exact arcs, the fill line, the heights, the caption and the
/// circle marking where detail B is taken.
fn section_view(d: &mut Drawing, v: &Views) {
    let (lv, f, lay, l, wall, z_edge) = (&v.lv, &v.f, &v.lay, &v.layers, v.wall, v.z_edge);
    let [px, _] = lv.pocket;
    let prof = section_profile(&v.job.design);
    let mapped: Vec<Vertex> = prof.iter().map(|p| Vertex { p: lay.section(p.p.x, p.p.y), bulge: p.bulge }).collect();
    d.add(l.section, Shape::Polyline { vertices: mapped, closed: true });
    d.line(l.fill, lay.section(0.0, lv.fill_z), lay.section(px, lv.fill_z));
    d.text(l.fill, lay.section(px - 2.0, lv.fill_z + 1.0), TEXT, "FILL LINE (cast base plane)", Align::Right);
    // Feature points (x, z) in the section, the measuring axis, the dimension line's position, the text.
    let s0 = lay.section(0.0, 0.0).y;
    let (xl, xr) = (-wall, px + wall);
    let (bottom, fill, top) = (lv.dimple_bottom_z, lv.fill_z, lv.top_z);
    let table = [
        ((xl, 0.0), (xr, 0.0), Axis::X, s0 - 10.0, fmt_dim(px + 2.0 * wall)),
        ((0.0, z_edge), (px, z_edge), Axis::X, s0 - 18.0, fmt_dim(px)),
        ((xl, 0.0), (xl, bottom), Axis::Y, xl - 8.0, format!("{} FLOOR", fmt_dim(bottom))),
        ((xl, 0.0), (xl, top), Axis::Y, xl - 16.0, fmt_dim(top)),
        ((px, bottom), (px, top), Axis::Y, xr + 8.0, format!("{} DEPTH", fmt_dim(top - bottom))),
        ((px, fill), (px, top), Axis::Y, xr + 16.0, format!("{} POUR", fmt_dim(top - fill))),
    ];
    for ((x1, z1), (x2, z2), axis, at, text) in table {
        dim(d, l.dims, lay.section(x1, z1), lay.section(x2, z2), axis, at, &text);
    }
    d.text(
        l.notes,
        lay.section(-wall, lv.top_z + 6.0),
        3.5,
        format!("SECTION A-A (dimple row {} of {}, through the dimple centres)", lay.section_row + 1, f.rows),
        Align::Left,
    );
    // Where detail B is taken: a circle around the first dimples at the wall.
    let b_centre = lay.section(f.x(f.cols.min(2)) * 0.5, z_edge);
    let b_radius = 0.8 * f.pitch * f64::from(f.cols.min(2)) + 2.0;
    d.circle(l.notes, b_centre, b_radius);
    d.text(l.notes, b_centre + DVec2::new(0.75, 0.75) * b_radius, 3.5, "B", Align::Left);
}

/// Detail B: the first two dimples at the pocket wall, enlarged, with their centre lines, pitch,
/// radius, ridge depth, the profile tolerance and the caption.
fn detail_view(d: &mut Drawing, v: &Views, fab: &MachiningAids) {
    let (lv, f, lay, l, z_edge) = (&v.lv, &v.f, &v.lay, &v.layers, v.z_edge);
    let half = 0.5 * f.pitch;
    let ncells = f.cols.min(2);
    let wall_top = z_edge + 0.6 * f.pitch;
    // The pocket wall's face (x = 0) down to the first arc, then the arcs.
    let mut det = vec![Vertex { p: lay.detail(0.0, wall_top), bulge: 0.0 }];
    for i in 0..ncells {
        let (pa, pb) = (DVec2::new(f.x(i), z_edge), DVec2::new(f.x(i + 1), z_edge));
        let c = DVec2::new(f.x(i) + half, f.centre_z);
        det.push(Vertex { p: lay.detail(pa.x, pa.y), bulge: bulge(pa, pb, c, true) });
    }
    let end = f.x(ncells);
    det.push(Vertex { p: lay.detail(end, z_edge), bulge: 0.0 });
    d.add(l.detail, Shape::Polyline { vertices: det, closed: false });
    // A break line across the wall where the detail stops (the wall goes on up and outward).
    let zz = 0.04 * f.pitch;
    let brk: Vec<DVec2> = [(-0.3, 0.0), (-0.2, zz), (-0.1, -zz), (0.0, 0.0)]
        .iter()
        .map(|&(x, dz)| lay.detail(x * f.pitch, wall_top + dz))
        .collect();
    d.add(
        l.detail,
        Shape::Polyline { vertices: brk.iter().map(|&p| Vertex { p, bulge: 0.0 }).collect(), closed: false },
    );
    for i in 0..ncells {
        let cx = f.x(i) + half;
        d.line(
            l.centres,
            lay.detail(cx, lv.dimple_bottom_z - 0.15 * f.pitch),
            lay.detail(cx, f.centre_z + 0.1 * f.pitch),
        );
        d.line(l.centres, lay.detail(cx - 0.1 * f.pitch, f.centre_z), lay.detail(cx + 0.1 * f.pitch, f.centre_z));
    }
    let cz = f.centre_z;
    if ncells >= 2 {
        let (c0, c1) = (lay.detail(half, cz), lay.detail(f.x(1) + half, cz));
        dim(d, l.dims, c0, c1, Axis::X, c0.y + 6.0, &fmt_dim(f.pitch));
    }
    // Radius: from the second (or only) dimple's centre down-right to its arc.
    let ci = ncells - 1;
    let cc = DVec2::new(f.x(ci) + half, cz);
    let ang = -std::f64::consts::FRAC_PI_2 + 0.5 * (half / f.radius).asin();
    let on_arc = cc + f.radius * DVec2::from_angle(ang);
    d.line(l.dims, lay.detail(cc.x, cc.y), lay.detail(on_arc.x, on_arc.y));
    arrow(d, l.dims, lay.detail(on_arc.x, on_arc.y), (on_arc - cc).normalize());
    let mid = lay.detail(cc.x, cc.y) + 0.5 * lay.detail_scale * (on_arc - cc);
    d.text(l.dims, mid + DVec2::new(2.0, 0.0), TEXT, format!("SR{}", fmt_dim(f.radius)), Align::Left);
    // Depths of the ridges above the dimple bottom: at the cell edges (in this section) and corners.
    let xd = lay.detail(-0.3 * f.pitch, 0.0).x - 4.0;
    dim(
        d,
        l.dims,
        lay.detail(half, lv.dimple_bottom_z),
        lay.detail(0.0, z_edge),
        Axis::Y,
        xd,
        &fmt_dim(z_edge - lv.dimple_bottom_z),
    );
    profile_frame(d, v, fab);
    d.text(
        l.notes,
        lay.detail(-0.3 * f.pitch, f.centre_z) + DVec2::new(0.0, 16.0),
        3.5,
        format!("DETAIL B (SECTION A-A AT THE POCKET WALL), SCALE {}:1", lay.detail_scale),
        Align::Left,
    );
}

/// ISO 1101 profile of a surface on every dimple (zone 2·tol about the nominal sphere): the feature
/// control frame below detail B and its leader to the first dimple.
fn profile_frame(d: &mut Drawing, v: &Views, fab: &MachiningAids) {
    let (f, lay, tolerance) = (&v.f, &v.lay, v.layers.tolerance);
    let half = 0.5 * f.pitch;
    let target = DVec2::new(f.x(0) + 0.3 * f.pitch, 0.0);
    let target = DVec2::new(target.x, f.centre_z - (f.radius * f.radius - (target.x - half).powi(2)).sqrt());
    let frame_at = lay.detail(f.x(0) + 0.15 * f.pitch, v.lv.dimple_bottom_z) + DVec2::new(0.0, -22.0);
    let attach = control_frame(d, tolerance, frame_at, "⌓", &fmt_dim(fab.profile_tolerance_zone_mm));
    d.line(tolerance, attach, attach - DVec2::new(4.0, 0.0));
    let t = lay.detail(target.x, target.y);
    d.line(tolerance, attach - DVec2::new(4.0, 0.0), t);
    arrow(d, tolerance, t, (t - (attach - DVec2::new(4.0, 0.0))).normalize());
    let a = &v.job.design.array;
    d.text(
        tolerance,
        frame_at + DVec2::new(0.0, 2.4 * TEXT + 1.5),
        TEXT,
        format!("{}x ALL DIMPLE SURFACES", a.rows * a.cols),
        Align::Left,
    );
}

/// Title block and notes, right of detail B: part, scale, block, shrinkage, the numbered machining
/// notes and the finishing tools from `fab`.
fn title_block(d: &mut Drawing, v: &Views, fab: &MachiningAids) {
    let (job, lv, f, lay, wall) = (v.job, &v.lv, &v.f, &v.lay, v.wall);
    let (a, rings) = (&job.design.array, job.design.mold.trim_rings);
    let [px, py] = lv.pocket;
    let half = 0.5 * f.pitch;
    let tb = DVec2::new(lay.detail(2.2 * f.pitch, 0.0).x + 25.0, lay.detail(0.0, f.centre_z).y + 16.0);
    let (tool, rim) = tool_notes(fab);
    let mut lines = vec![
        (3.5, format!("{} - ALUMINIUM MOLD, {} x {} LENS ARRAY", job.name.to_uppercase(), a.cols, a.rows)),
        (
            TEXT,
            format!("lensmold {} - units mm - scale 1:1 (detail B {}:1)", env!("CARGO_PKG_VERSION"), lay.detail_scale),
        ),
        (
            TEXT,
            format!(
                "Block {} x {} x {}, aluminium (the paper's mold: 6061)",
                fmt_dim(px + 2.0 * wall),
                fmt_dim(py + 2.0 * wall),
                fmt_dim(lv.top_z)
            ),
        ),
        (
            TEXT,
            format!(
                "Cavity scaled x{} for {} % linear cure shrinkage: values as machined",
                trimmed(lv.cavity_scale, 5),
                fmt_dim(100.0 * job.linear_shrinkage)
            ),
        ),
        (
            TEXT,
            format!(
                "1. Dimples: profile of a surface {} (2 x ±{}, ISO 1101) about spheres SR{}",
                fmt_dim(fab.profile_tolerance_zone_mm),
                fmt_dim(job.tolerance),
                fmt_dim(f.radius)
            ),
        ),
        (
            TEXT,
            format!(
                "2. Sphere centres {} above the dimple bottoms on a {} grid, first at ({}, {})",
                fmt_dim(f.radius),
                fmt_dim(f.pitch),
                fmt_dim(half),
                fmt_dim(half)
            ),
        ),
        (
            TEXT,
            format!(
                "3. Ridges {} above the dimple bottoms at cell edges, {} at corners; sharp:",
                fmt_dim(v.z_edge - lv.dimple_bottom_z),
                fmt_dim(f.corner_z() - lv.dimple_bottom_z)
            ),
        ),
        (TEXT, "    equal spheres meet in vertical planes, do not deburr the cavity".to_string()),
        (TEXT, tool),
    ];
    if let Some(rim) = rim {
        lines.push((TEXT, rim));
    }
    lines.push((TEXT, "5. Cavity finish as fine as practical: the lens surfaces are cast from it".to_string()));
    if rings > 0 {
        lines.push((
            TEXT,
            format!(
                "6. Outer {} ring{} of dimples sacrificial: trim the casting on the phantom line ({} x {})",
                rings,
                if rings == 1 { "" } else { "s" },
                fmt_dim(a.cols as f64 * a.cell.pitch()),
                fmt_dim(a.rows as f64 * a.cell.pitch())
            ),
        ));
    }
    let width = lines.iter().map(|(h, t)| 0.7 * h * t.chars().count() as f64).fold(0.0, f64::max) + 6.0;
    let height = lines.len() as f64 * 6.0 + 4.0;
    let (x0, y0, x1, y1) = (tb.x, tb.y - height, tb.x + width, tb.y);
    d.polygon(v.layers.notes, &[DVec2::new(x0, y0), DVec2::new(x1, y0), DVec2::new(x1, y1), DVec2::new(x0, y1)]);
    for (n, (h, text)) in lines.into_iter().enumerate() {
        d.text(v.layers.notes, DVec2::new(tb.x + 3.0, tb.y - 6.0 * (n as f64 + 1.0)), h, text, Align::Left);
    }
}

/// Note 4 of the title block, the dimple finishing tool, and its continuation line for a separate
/// rim-pass tool.
fn tool_notes(fab: &MachiningAids) -> (String, Option<String>) {
    let ball = &fab.ball_end_mill;
    match (
        ball.recommended_diameter_mm,
        ball.table.iter().find(|r| Some(r.diameter_mm) == ball.recommended_diameter_mm),
    ) {
        (Some(dm), Some(row)) => (
            format!(
                "4. Finish the dimples: Ø{} ball-end mill, stepover {} on the surface (raster {}), scallop <= {}",
                fmt_dim(dm),
                fmt_dim(row.stepover_mm.unwrap_or_default()),
                fmt_dim(row.raster_stepover_mm.unwrap_or_default()),
                fmt_dim(ball.scallop_target_mm)
            ),
            ball.rim_diameter_mm.filter(|r| *r != dm).map(|r| {
                format!("    and a rim pass along the pocket walls with a Ø{} ball (fabrication.md)", fmt_dim(r))
            }),
        ),
        _ => ("4. No standard ball-end mill fits the dimples: see fabrication.md".to_string(), None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;

    #[test]
    fn section_arcs_are_great_circles_of_the_cavity() {
        let sp = Spec::from_toml("[array]\nrows = 3\ncols = 4\npitch = 7\nlens_radius = 7.5\nthickness = 23\n[material]\nlinear_shrinkage = 0.02\n").unwrap();
        let f = mold_field(&sp.design());
        let prof = section_profile(&sp.design());
        let arcs: Vec<_> = prof.iter().enumerate().filter(|(_, v)| v.bulge != 0.0).collect();
        // The 4 lens columns and the trim ring's one column either side.
        assert_eq!(arcs.len(), 4 + 2);
        for (k, v) in arcs {
            let q = prof[(k + 1) % prof.len()].p;
            // Radius from chord and bulge: r = c(1 + b²)/(4|b|); the lowest point is the dimple bottom.
            let c = (q - v.p).length();
            let r = c * (1.0 + v.bulge * v.bulge) / (4.0 * v.bulge.abs());
            assert!((r - f.radius).abs() < 1e-12, "{r} vs {}", f.radius);
            let sag = 0.5 * c * v.bulge.abs();
            assert!((v.p.y - sag - sp.mold().floor).abs() < 1e-12);
        }
    }
}
