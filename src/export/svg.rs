//! SVG 1.1 writer for a [`Drawing`]: `width`/`height` in mm and a `viewBox` in which 1 unit = 1 mm.
//!
//! Coordinates are the drawing's own with y negated (`x_svg = x`, `y_svg = −y`; the viewBox starts
//! at the drawing's top-left), written explicitly rather than through a flipping transform, so every
//! importer — laser software included — reads the same numbers the DXF holds. One `<g>` per layer
//! (`id` = layer name) carrying its stroke; an annotation layer's group (text for people, never a
//! tool path) is marked so by a comment, an `inkscape:label` and `data-purpose="annotation"`.
//! Circles stay `<circle>`, arcs and bulged polylines become exact SVG elliptical-arc commands.
//! Deterministic: the DXF writer's number formatter, no metadata beyond the drawing's notes.

use std::fmt::Write as _;
use std::io::{self, Write};

use glam::DVec2;

use super::drawing::{Align, Drawing, LineType, Shape, Vertex, CAP_HEIGHT_EM};
use crate::num::shortest;

/// sRGB for the AutoCAD Color Index values drawings use (others fall back to black).
fn aci_rgb(aci: u8) -> &'static str {
    match aci {
        1 => "#ff0000",
        2 => "#c8a000",
        3 => "#00a000",
        4 => "#00a0c8",
        5 => "#0000ff",
        6 => "#c000c0",
        8 => "#808080",
        _ => "#000000",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `x y` of a drawing point in SVG coordinates.
fn pt(p: DVec2) -> String {
    format!("{} {}", shortest(p.x), shortest(-p.y))
}

/// The SVG arc command from `a` to `b` for a DXF bulge (θ = 4·atan(bulge), > 0 counter-clockwise).
fn arc_to(a: DVec2, b: DVec2, bulge: f64) -> String {
    let chord = (b - a).length();
    let theta = 4.0 * bulge.atan();
    let radius = chord / (2.0 * (0.5 * theta).sin().abs());
    // y is flipped, so a counter-clockwise arc in the drawing is counter-clockwise on screen, which
    // is SVG's negative sweep.
    let sweep = u8::from(theta < 0.0);
    let large = u8::from(theta.abs() > std::f64::consts::PI);
    format!("A{r} {r} 0 {large} {sweep} {}", pt(b), r = shortest(radius))
}

/// Blank border around the drawing's extents (mm).
const MARGIN_MM: f64 = 3.0;

/// Inkscape's namespace, declared on the groups that use it (only annotation layers do).
const INKSCAPE_NS: &str = "http://www.inkscape.org/namespaces/inkscape";

/// Hairline cut paths: 0.025 mm (0.001 in), what laser drivers expect for "vector cut" strokes.
const HAIRLINE_MM: f64 = 0.025;

/// Write `drawing` as a standalone SVG document.
pub fn write_svg(drawing: &Drawing, w: &mut impl Write) -> io::Result<()> {
    let (lo, hi) = drawing.bounds().unwrap_or((DVec2::ZERO, DVec2::ONE));
    // A margin keeps hairlines on the edge visible; the unit stays 1 mm.
    let (lo, hi) = (lo - DVec2::splat(MARGIN_MM), hi + DVec2::splat(MARGIN_MM));
    let size = hi - lo;
    let mut s = String::with_capacity(96 * drawing.entities.len() + 4096);
    let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}mm\" height=\"{h}mm\" viewBox=\"{x} {y} {w} {h}\">",
        w = shortest(size.x),
        h = shortest(size.y),
        x = shortest(lo.x),
        y = shortest(-hi.y),
    );
    let _ = writeln!(s, "<title>{}</title>", escape(&drawing.title));
    if !drawing.notes.is_empty() {
        let _ = writeln!(s, "<desc>{}</desc>", escape(&drawing.notes.join("\n")));
    }
    for (li, layer) in drawing.layers.iter().enumerate() {
        let colour = aci_rgb(layer.color);
        let width = (f64::from(layer.lineweight) / 100.0).max(HAIRLINE_MM);
        let (_, _, pattern) = layer.linetype.pattern();
        let dash = if layer.linetype == LineType::Continuous {
            String::new()
        } else {
            let d: Vec<String> = pattern.iter().map(|v| shortest(v.abs())).collect();
            format!(" stroke-dasharray=\"{}\"", d.join(" "))
        };
        let name = escape(&layer.name);
        // Laser software imports every element, so an annotation group says it is none of its
        // business three ways: a comment for whoever opens the file, Inkscape's label (its Objects
        // panel shows it) and a `data-` attribute for scripts.
        let marks = if layer.annotation {
            let _ = writeln!(
                s,
                "<!-- {name}: annotation only, not a cut: no tool path; leave this group out of the job -->"
            );
            format!(
                " xmlns:inkscape=\"{INKSCAPE_NS}\" inkscape:label=\"{name} (annotation, not cut)\" data-purpose=\"annotation\""
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "<g id=\"{name}\"{marks} fill=\"none\" stroke=\"{colour}\" stroke-width=\"{}\" stroke-linecap=\"round\" stroke-linejoin=\"round\"{dash}>",
            shortest(width)
        );
        for e in drawing.entities.iter().filter(|e| e.layer == li) {
            match &e.shape {
                Shape::Line { a, b } => {
                    let _ = writeln!(s, "<path d=\"M{} L{}\"/>", pt(*a), pt(*b));
                }
                Shape::Circle { centre, radius } => {
                    let _ = writeln!(
                        s,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"{}\"/>",
                        shortest(centre.x),
                        shortest(-centre.y),
                        shortest(*radius)
                    );
                }
                Shape::Arc { centre, radius, start, end } => {
                    let a = *centre + *radius * DVec2::from_angle(*start);
                    let b = *centre + *radius * DVec2::from_angle(*end);
                    let mut sweep = end - start;
                    if sweep <= 0.0 {
                        sweep += std::f64::consts::TAU;
                    }
                    let bulge = (sweep / 4.0).tan();
                    let _ = writeln!(s, "<path d=\"M{} {}\"/>", pt(a), arc_to(a, b, bulge));
                }
                Shape::Polyline { vertices, closed } => {
                    let _ = writeln!(s, "<path d=\"{}\"/>", polyline_path(vertices, *closed));
                }
                Shape::Triangle([a, b, c]) => {
                    let _ = writeln!(
                        s,
                        "<path d=\"M{} L{} L{} Z\" fill=\"{colour}\" stroke=\"none\"/>",
                        pt(*a),
                        pt(*b),
                        pt(*c)
                    );
                }
                Shape::Text { at, height, text, align, angle } => {
                    let anchor = match align {
                        Align::Left => "start",
                        Align::Centre => "middle",
                        Align::Right => "end",
                    };
                    // DXF text height is the cap height; a sans-serif em is 1/CAP_HEIGHT_EM of it.
                    let rotate = if *angle != 0.0 {
                        format!(
                            " transform=\"rotate({} {} {})\"",
                            shortest(-angle.to_degrees()),
                            shortest(at.x),
                            shortest(-at.y)
                        )
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        s,
                        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" font-family=\"sans-serif\" text-anchor=\"{anchor}\" fill=\"{colour}\" stroke=\"none\"{rotate}>{}</text>",
                        shortest(at.x),
                        shortest(-at.y),
                        shortest(height / CAP_HEIGHT_EM),
                        escape(text)
                    );
                }
            }
        }
        let _ = writeln!(s, "</g>");
    }
    let _ = writeln!(s, "</svg>");
    w.write_all(s.as_bytes())
}

fn polyline_path(vertices: &[Vertex], closed: bool) -> String {
    let mut d = String::new();
    let n = vertices.len();
    if n == 0 {
        return d;
    }
    let _ = write!(d, "M{}", pt(vertices[0].p));
    let segments = if closed { n } else { n - 1 };
    for k in 0..segments {
        let (a, b) = (vertices[k], vertices[(k + 1) % n]);
        if a.bulge == 0.0 {
            let _ = write!(d, " L{}", pt(b.p));
        } else {
            let _ = write!(d, " {}", arc_to(a.p, b.p, a.bulge));
        }
    }
    if closed {
        d.push_str(" Z");
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_keep_their_sense_through_the_flip() {
        // (radius, large-arc flag, sweep flag, end x, end y) of an `A` command.
        let parse = |a: String| -> (f64, String, String, String) {
            let f: Vec<&str> = a.trim_start_matches('A').split(' ').collect();
            (f[0].parse().unwrap(), f[3].to_string(), f[4].to_string(), format!("{} {}", f[5], f[6]))
        };
        // Quarter circle counter-clockwise from (1,0) to (0,1) about the origin: on screen (y down)
        // it runs from (1,0) to (0,-1), counter-clockwise, i.e. sweep-flag 0, small arc.
        let (r, large, sweep, end) = parse(arc_to(DVec2::X, DVec2::Y, (std::f64::consts::PI / 8.0).tan()));
        assert!((r - 1.0).abs() < 1e-15);
        assert_eq!((large.as_str(), sweep.as_str(), end.as_str()), ("0", "0", "0.0 -1.0"));
        // Three quarters clockwise between the same points: large arc, sweep-flag 1.
        let (r, large, sweep, _) = parse(arc_to(DVec2::X, DVec2::Y, (-3.0 * std::f64::consts::PI / 8.0).tan()));
        assert!((r - 1.0).abs() < 1e-15);
        assert_eq!((large.as_str(), sweep.as_str()), ("1", "1"));
    }
}
