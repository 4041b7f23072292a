//! A neutral 2-D drawing: layers and entities in millimetres, y up, that the DXF and SVG writers
//! both render, so the cut files and the shop drawing are each described once.
//!
//! Only what the aperture sheet and the shop drawing need: lines, full circles, arcs, polylines with
//! bulges (exact arcs between vertices, as DXF LWPOLYLINE stores them), filled triangles (arrow
//! heads) and single-line text. Text may contain `Ø`, `±`, `°` and other Unicode; writers encode it.

use glam::DVec2;

/// How a layer's lines are dashed; the dash patterns (mm) are ISO 128-20 proportions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineType {
    Continuous,
    /// Long dash, short dash: centre lines, section planes, pitch circles.
    Center,
    /// Dashes: hidden edges.
    Hidden,
    /// Long dash, two short dashes: fill lines and adjacent parts.
    Phantom,
}

impl LineType {
    /// DXF name, description and the dash pattern (positive = dash, negative = gap) in mm.
    pub fn pattern(self) -> (&'static str, &'static str, &'static [f64]) {
        match self {
            LineType::Continuous => ("Continuous", "Solid line", &[]),
            LineType::Center => ("CENTER", "Center ____ _ ____ _", &[12.0, -3.0, 3.0, -3.0]),
            LineType::Hidden => ("HIDDEN", "Hidden __ __ __", &[3.0, -1.5]),
            LineType::Phantom => ("PHANTOM", "Phantom ____ _ _ ____", &[12.0, -3.0, 3.0, -3.0, 3.0, -3.0]),
        }
    }
}

/// A layer: what the shop or the laser does with its entities.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    pub name: String,
    /// AutoCAD Color Index (1 red, 2 yellow, 3 green, 4 cyan, 5 blue, 6 magenta, 7 black/white, 8 grey).
    pub color: u8,
    pub linetype: LineType,
    /// Line weight in 1/100 mm, one of DXF's standard values (0 = hairline for cut files).
    pub lineweight: u16,
    /// Notes for people that no tool follows (the aperture sheet's LABEL). Laser software imports every
    /// element of an SVG, so the SVG writer marks such a layer's group as not for cutting.
    pub annotation: bool,
}

/// Horizontal placement of a text relative to its anchor point (which is on the baseline).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    Left,
    Centre,
    Right,
}

/// One polyline vertex; `bulge` = tan(θ/4) of the arc to the next vertex (θ > 0 counter-clockwise,
/// 0 = straight), the DXF convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex {
    pub p: DVec2,
    pub bulge: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Line {
        a: DVec2,
        b: DVec2,
    },
    Circle {
        centre: DVec2,
        radius: f64,
    },
    /// Counter-clockwise from `start` to `end` (radians).
    Arc {
        centre: DVec2,
        radius: f64,
        start: f64,
        end: f64,
    },
    Polyline {
        vertices: Vec<Vertex>,
        closed: bool,
    },
    /// A filled triangle (arrow heads).
    Triangle([DVec2; 3]),
    /// Single-line text; `height` is the cap height (mm), `angle` the baseline direction (radians).
    Text {
        at: DVec2,
        height: f64,
        text: String,
        align: Align,
        angle: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    /// Index into [`Drawing::layers`].
    pub layer: usize,
    pub shape: Shape,
}

/// A drawing: header notes (written as file comments), layers and entities in drawing order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Drawing {
    pub title: String,
    /// Free-text lines for the file header (DXF 999 comments, SVG `<desc>`).
    pub notes: Vec<String>,
    pub layers: Vec<Layer>,
    pub entities: Vec<Entity>,
}

impl Drawing {
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), ..Self::default() }
    }

    /// Add a layer and return its index.
    pub fn layer(&mut self, name: &str, color: u8, linetype: LineType, lineweight: u16) -> usize {
        self.layers.push(Layer { name: name.to_string(), color, linetype, lineweight, annotation: false });
        self.layers.len() - 1
    }

    /// Add an annotation layer (continuous lines; see [`Layer::annotation`]) and return its index.
    pub fn annotation_layer(&mut self, name: &str, color: u8, lineweight: u16) -> usize {
        let index = self.layer(name, color, LineType::Continuous, lineweight);
        self.layers[index].annotation = true;
        index
    }

    pub fn add(&mut self, layer: usize, shape: Shape) {
        self.entities.push(Entity { layer, shape });
    }

    pub fn line(&mut self, layer: usize, a: DVec2, b: DVec2) {
        self.add(layer, Shape::Line { a, b });
    }

    pub fn circle(&mut self, layer: usize, centre: DVec2, radius: f64) {
        self.add(layer, Shape::Circle { centre, radius });
    }

    pub fn text(&mut self, layer: usize, at: DVec2, height: f64, text: impl Into<String>, align: Align) {
        self.add(layer, Shape::Text { at, height, text: text.into(), align, angle: 0.0 });
    }

    /// A closed polyline through `points` with straight segments.
    pub fn polygon(&mut self, layer: usize, points: &[DVec2]) {
        let vertices = points.iter().map(|&p| Vertex { p, bulge: 0.0 }).collect();
        self.add(layer, Shape::Polyline { vertices, closed: true });
    }

    /// Axis-aligned bounds of everything drawn (text by [`text_width`]), `None` when empty.
    pub fn bounds(&self) -> Option<(DVec2, DVec2)> {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        let mut add = |p: DVec2| {
            lo = lo.min(p);
            hi = hi.max(p);
        };
        for e in &self.entities {
            match &e.shape {
                Shape::Line { a, b } => {
                    add(*a);
                    add(*b);
                }
                Shape::Circle { centre, radius } | Shape::Arc { centre, radius, .. } => {
                    add(*centre - DVec2::splat(*radius));
                    add(*centre + DVec2::splat(*radius));
                }
                Shape::Polyline { vertices, closed } => {
                    let n = vertices.len();
                    for (k, v) in vertices.iter().enumerate() {
                        add(v.p);
                        if v.bulge != 0.0 && (*closed || k + 1 < n) {
                            // The arc's bulge point (midpoint of the arc) bounds it well enough for extents.
                            let q = vertices[(k + 1) % n].p;
                            let chord = q - v.p;
                            add(0.5 * (v.p + q) - chord.perp() * (0.5 * v.bulge));
                        }
                    }
                }
                Shape::Triangle(ps) => ps.iter().for_each(|p| add(*p)),
                Shape::Text { at, height, text, align, angle } => {
                    let width = text_width(text, *height);
                    let dir = DVec2::from_angle(*angle);
                    let start = match align {
                        Align::Left => *at,
                        Align::Centre => *at - 0.5 * width * dir,
                        Align::Right => *at - width * dir,
                    };
                    for p in [start, start + width * dir] {
                        add(p);
                        add(p + height * dir.perp());
                    }
                }
            }
        }
        lo.x.is_finite().then_some((lo, hi))
    }
}

/// Cap height of the sans-serif faces text is rendered in, as a fraction of their em (DejaVu Sans
/// 0.73, Arial 0.72): the SVG writer sets `font-size` to `height / CAP_HEIGHT_EM`.
pub const CAP_HEIGHT_EM: f64 = 0.7;

/// Advance per character that text extents assume, in ems. Conservative rather than typical: in DejaVu
/// Sans (what `sans-serif` resolves to on most Linux systems, wider than Arial or Liberation Sans) the
/// drawings' sentences average 0.51–0.54 em a character and their widest words ("POUR", "mm") 0.63,
/// but M and W are 0.86–0.99 em, so a short run of wide capitals can outrun it (the shop drawing's
/// single-letter view names, by under 0.2 mm).
const ADVANCE_EM: f64 = 0.65;

/// Estimated width (mm) of single-line `text` at cap height `height`: `ADVANCE_EM` per character,
/// 0.93 × `height`. Drawing extents (and so the SVG view box) and the sheet label's fit use it.
pub fn text_width(text: &str, height: f64) -> f64 {
    ADVANCE_EM / CAP_HEIGHT_EM * height * text.chars().count() as f64
}

/// Bulge of the arc from `a` to `b` about `centre`, counter-clockwise when `ccw`: tan(θ/4) of the
/// included angle θ (always the arc that runs in the given sense).
pub fn bulge(a: DVec2, b: DVec2, centre: DVec2, ccw: bool) -> f64 {
    let (u, v) = (a - centre, b - centre);
    let mut theta = u.perp_dot(v).atan2(u.dot(v));
    if ccw && theta < 0.0 {
        theta += std::f64::consts::TAU;
    }
    if !ccw && theta > 0.0 {
        theta -= std::f64::consts::TAU;
    }
    (theta / 4.0).tan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bulge_of_quarter_and_half_circles() {
        let c = DVec2::ZERO;
        // Quarter circle counter-clockwise: θ = π/2, bulge tan(π/8).
        assert!((bulge(DVec2::X, DVec2::Y, c, true) - (std::f64::consts::PI / 8.0).tan()).abs() < 1e-15);
        // The same end points clockwise go the long way: θ = −3π/2.
        assert!((bulge(DVec2::X, DVec2::Y, c, false) - (-3.0 * std::f64::consts::PI / 8.0).tan()).abs() < 1e-14);
        // A half circle has bulge ±1.
        assert!((bulge(DVec2::X, -DVec2::X, c, true).abs() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn bounds_cover_circles_and_arc_bulges() {
        let mut d = Drawing::new("t");
        let l = d.layer("A", 7, LineType::Continuous, 25);
        d.circle(l, DVec2::new(1.0, 1.0), 0.5);
        // A half-circle bulging down from (0,0) to (2,0) (clockwise seen from +z... counter-clockwise
        // about its centre going from left to right passes below).
        let b = bulge(DVec2::ZERO, DVec2::new(2.0, 0.0), DVec2::new(1.0, 0.0), true);
        d.add(
            l,
            Shape::Polyline {
                vertices: vec![Vertex { p: DVec2::ZERO, bulge: b }, Vertex { p: DVec2::new(2.0, 0.0), bulge: 0.0 }],
                closed: false,
            },
        );
        let (lo, hi) = d.bounds().unwrap();
        assert!((lo - DVec2::new(0.0, -1.0)).length() < 1e-12, "{lo}");
        assert!((hi - DVec2::new(2.0, 1.5)).length() < 1e-12, "{hi}");
    }
}
