//! `machining-residual.png`: where and how much stock the simulated programs leave over the exact
//! cavity floor, as a machinist reads it — the pocket in mm of the mold frame (the datum of
//! `mold.step`), a colour bar in µm from 0 over the scallop budget to `mold.tolerance`, the largest
//! residual marked and an inset of its cell, node by node, where the scallops show.
//!
//! The figure is composed as SVG (every line and letter) over the map and the inset as pixel rasters,
//! and rasterised by [`crate::export::svg_png`]. Each pixel of the map shows the extreme
//! residual of the nodes it covers (a gouge beyond the simulation's stated error wins over material
//! left), so no peak is averaged away; the inset shows every node.

use rayon::prelude::*;
use std::io;

use glam::DVec2;

use super::Machined;
use crate::export::png::Channels;
use crate::export::svg_png::{write_svg_png, Underlay};

/// The colour scale: residual (mm) to sRGB. Zero to the scallop budget spans a perceptual ramp
/// (viridis), the budget to the tolerance a second one (yellow to red), past the tolerance dark red;
/// a gouge beyond the stated error is magenta.
#[derive(Debug, Clone, Copy)]
pub struct Scale {
    pub budget: f64,
    pub tolerance: f64,
    pub error: f64,
}

const VIRIDIS: [[u8; 3]; 5] = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
const WARM: [[u8; 3]; 3] = [[253, 231, 37], [249, 142, 9], [214, 39, 40]];
/// Past the tolerance.
pub const OVER: [u8; 3] = [103, 0, 13];
/// A gouge deeper than the simulation's stated error.
pub const GOUGE: [u8; 3] = [230, 0, 230];

fn ramp(stops: &[[u8; 3]], t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let k = (t as usize).min(stops.len() - 2);
    let f = t - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    [mix(stops[k][0], stops[k + 1][0]), mix(stops[k][1], stops[k + 1][1]), mix(stops[k][2], stops[k + 1][2])]
}

impl Scale {
    pub fn colour(&self, d: f64) -> [u8; 3] {
        if d < -self.error {
            GOUGE
        } else if d <= self.budget {
            ramp(&VIRIDIS, d / self.budget)
        } else if d <= self.tolerance {
            ramp(&WARM, (d - self.budget) / (self.tolerance - self.budget))
        } else {
            OVER
        }
    }

    /// Position on the colour bar (0 at the bottom, 1 at the top): the budget at two thirds.
    fn bar(&self, d: f64) -> f64 {
        if d <= self.budget {
            2.0 / 3.0 * (d / self.budget).max(0.0)
        } else {
            2.0 / 3.0 + (d - self.budget) / (self.tolerance - self.budget) / 3.0
        }
    }
}

/// `n` evenly stepped "nice" ticks (1, 2 or 5 times a power of ten) over `[0, span]`, at most `max`.
fn ticks(span: f64, max: usize) -> Vec<f64> {
    let raw = span / max as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&s| s >= raw * (1.0 - 1e-9)).unwrap_or(10.0 * p);
    (0..).map(|k| k as f64 * step).take_while(|&t| t <= span + 1e-9).collect()
}

/// Number formatting of the figure's labels.
fn um(mm: f64) -> String {
    format!("{:.1}", mm * 1e3)
}

/// Side of the map in pixels (the pocket's longer side).
const MAP_PX: usize = 860;
/// Side of the inset in pixels (at most: a whole number of pixels per node).
const INSET_PX: f64 = 300.0;
/// Width of the colour bar in pixels.
const BAR_PX: u32 = 28;

impl Machined {
    /// `machining-residual.png`'s bytes (see the module docs), for the spec's `mold.tolerance`.
    pub fn residual_png(&self, tolerance: f64) -> io::Result<Vec<u8>> {
        let f = &self.simulation.field;
        let s = &self.simulation;
        let scale = Scale { budget: self.config.scallop, tolerance, error: s.error };
        let residual = |i: usize, j: usize| {
            let p = f.node(i, j);
            f.z[j * f.nx + i] - self.cavity.floor_z(p.x, p.y)
        };
        // The map: each pixel the extreme of its nodes (a gouge wins), top row the largest y.
        let step = f.nx.max(f.ny).div_ceil(MAP_PX).max(1);
        let (w, h) = (f.nx.div_ceil(step), f.ny.div_ceil(step));
        // Row by row in parallel (each pixel is its own extreme: the bytes do not depend on the threads).
        let mut map = vec![0u8; w * h * 3];
        map.par_chunks_mut(w * 3).enumerate().for_each(|(py, row)| {
            let j_top = f.ny - 1 - py * step;
            for (px, rgb) in row.chunks_mut(3).enumerate() {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for j in (j_top + 1).saturating_sub(step)..=j_top {
                    for i in px * step..((px + 1) * step).min(f.nx) {
                        let d = residual(i, j);
                        (lo, hi) = (lo.min(d), hi.max(d));
                    }
                }
                rgb.copy_from_slice(&scale.colour(if lo < -s.error { lo } else { hi }));
            }
        });
        // The inset: the cell holding the largest residual, every node.
        let field = &self.cavity.field;
        let at = s.max_residual_at;
        let cell = |v: f64, origin: f64, n: u32| ((v - origin) / field.pitch).clamp(0.0, n as f64 - 1.0) as u32;
        let (ci, cj) = (cell(at.x, field.origin.x, field.cols), cell(at.y, field.origin.y, field.rows));
        let lo = DVec2::new(field.x(ci), field.y(cj));
        let hi = lo + DVec2::splat(field.pitch);
        let node = |v: f64, n: usize| ((v / f.spacing - 0.5).round().max(0.0) as usize).min(n - 1);
        let (i0, i1, j0, j1) = (node(lo.x, f.nx), node(hi.x, f.nx), node(lo.y, f.ny), node(hi.y, f.ny));
        let mut inset = Vec::new();
        for j in (j0..=j1).rev() {
            for i in i0..=i1 {
                inset.extend_from_slice(&scale.colour(residual(i, j)));
            }
        }
        let (iw, ih) = (i1 - i0 + 1, j1 - j0 + 1);
        let inset_lo = f.node(i0, j0) - DVec2::splat(0.5 * f.spacing);
        let inset_span = DVec2::new(iw as f64, ih as f64) * f.spacing;
        let zoom = ((INSET_PX / iw.max(ih) as f64) as u32).max(1);

        // Layout (SVG units = pixels).
        let (pocket, mm) = (self.cavity.pocket, (w as f64) / (f.nx as f64 * f.spacing));
        let (mx, my) = (90.0, 70.0);
        let (mw, mh) = (w as f64, h as f64);
        let to_map = |p: DVec2| (mx + p.x * mm, my + mh - p.y * mm);
        let (rx, bar_h) = (mx + mw + 60.0, 420.0);
        let (by, ty) = (my + 40.0, my + 40.0 + bar_h + 88.0);
        let (ix, iy) = (rx, ty + 80.0);
        let (iw_px, ih_px) = ((iw as u32 * zoom) as f64, (ih as u32 * zoom) as f64);
        let (width, height) = (rx + 390.0, (my + mh + 80.0).max(iy + ih_px + 60.0));
        let mut underlays =
            vec![Underlay { x: mx as u32, y: my as u32, width: w as u32, height: h as u32, zoom: 1, rgb: map }];
        let mut svg = String::new();
        let mut line = |s: String| {
            svg.push_str(&s);
            svg.push('\n');
        };
        line(format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="16">"#
        ));
        line(format!(
            r#"<text x="{mx}" y="30" font-size="21">Machined residual: stock the programs leave over the exact floor (simulated, ±{} µm)</text>"#,
            um(s.error)
        ));
        line(format!(r##"<rect x="{mx}" y="{my}" width="{mw}" height="{mh}" fill="none" stroke="#222"/>"##));
        // Axes in mm of the mold frame.
        for t in ticks(pocket.x, 6) {
            let (x, _) = to_map(DVec2::new(t, 0.0));
            line(format!(
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#222"/>"##,
                my + mh,
                my + mh + 6.0
            ));
            line(format!(r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{t}</text>"#, my + mh + 24.0));
        }
        for t in ticks(pocket.y, 6) {
            let (_, y) = to_map(DVec2::new(0.0, t));
            line(format!(r##"<line x1="{:.1}" y1="{y:.1}" x2="{mx}" y2="{y:.1}" stroke="#222"/>"##, mx - 6.0));
            line(format!(r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{t}</text>"#, mx - 10.0, y + 5.0));
        }
        line(format!(
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">x (mm, mold frame: datum at the pocket corner)</text>"#,
            mx + mw / 2.0,
            my + mh + 50.0
        ));
        line(format!(
            r#"<text x="24" y="{:.1}" text-anchor="middle" transform="rotate(-90 24 {:.1})">y (mm)</text>"#,
            my + mh / 2.0,
            my + mh / 2.0
        ));
        // The lenses' outline (inside it: the optics sees the floor).
        let [tlo, thi] = self.cavity.lenses;
        if tlo.x > 0.0 {
            let ((x0, y1), (x1, y0)) = (to_map(tlo), to_map(thi));
            line(format!(
                r##"<rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#fff" stroke-width="1.5" stroke-dasharray="8 5"/>"##,
                x1 - x0,
                y1 - y0
            ));
        }
        // The inset's cell on the map, and the largest residual.
        let ((cx0, cy1), (cx1, cy0)) = (to_map(inset_lo), to_map(inset_lo + inset_span));
        line(format!(
            r##"<rect x="{cx0:.1}" y="{cy0:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#000" stroke-width="2"/>"##,
            (cx1 - cx0).max(3.0),
            (cy1 - cy0).max(3.0)
        ));
        let (ax, ay) = to_map(at);
        line(format!(r##"<circle cx="{ax:.1}" cy="{ay:.1}" r="9" fill="none" stroke="#000" stroke-width="2.5"/>"##));
        line(format!(r##"<circle cx="{ax:.1}" cy="{ay:.1}" r="9" fill="none" stroke="#fff" stroke-width="1"/>"##));
        // The colour bar.
        line(format!(r#"<text x="{rx}" y="{:.1}">residual (µm)</text>"#, by - 14.0));
        let mut bar = Vec::new();
        let rows = bar_h as usize;
        for k in 0..rows {
            let t = 1.0 - (k as f64 + 0.5) / rows as f64;
            let d = if t <= 2.0 / 3.0 {
                t * 1.5 * scale.budget
            } else {
                scale.budget + (t - 2.0 / 3.0) * 3.0 * (scale.tolerance - scale.budget)
            };
            for _ in 0..BAR_PX {
                bar.extend_from_slice(&scale.colour(d));
            }
        }
        underlays.push(Underlay { x: rx as u32, y: by as u32, width: BAR_PX, height: rows as u32, zoom: 1, rgb: bar });
        line(format!(r##"<rect x="{rx}" y="{by}" width="28" height="{bar_h}" fill="none" stroke="#222"/>"##));
        let bar_y = |d: f64| by + bar_h * (1.0 - scale.bar(d));
        let budget_ticks = ticks(scale.budget * 1e3, 5);
        let tol_ticks = ticks(scale.tolerance * 1e3, 5);
        for t in budget_ticks.iter().chain(tol_ticks.iter().filter(|&&t| t > scale.budget * 1e3 + 1e-9)) {
            let y = bar_y(t * 1e-3);
            line(format!(
                r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#222"/>"##,
                rx + 28.0,
                rx + 34.0
            ));
            line(format!(r#"<text x="{:.1}" y="{:.1}">{t}</text>"#, rx + 38.0, y + 5.0));
        }
        for (d, name) in [(scale.budget, "scallop budget"), (scale.tolerance, "mold.tolerance")] {
            let y = bar_y(d);
            line(format!(
                r##"<line x1="{:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#222" stroke-width="2"/>"##,
                rx - 6.0,
                rx + 28.0
            ));
            line(format!(
                r#"<text x="{:.1}" y="{:.1}" font-weight="bold">{} µm {name}</text>"#,
                rx + 80.0,
                y + 5.0,
                um(d)
            ));
        }
        let (ym, ymax) = (bar_y(s.max_residual.clamp(0.0, scale.tolerance)), s.max_residual);
        line(format!(r##"<path d="M {:.1} {ym:.1} l -12 -7 v 14 z" fill="#000"/>"##, rx - 2.0));
        let swatch = |y: f64, c: [u8; 3], text: &str| {
            format!(
                r##"<rect x="{rx}" y="{y:.1}" width="28" height="16" fill="rgb({},{},{})" stroke="#222"/><text x="{:.1}" y="{:.1}">{text}</text>"##,
                c[0],
                c[1],
                c[2],
                rx + 38.0,
                y + 13.0
            )
        };
        line(swatch(by + bar_h + 14.0, OVER, "over mold.tolerance"));
        line(swatch(by + bar_h + 38.0, GOUGE, &format!("gouge deeper than {} µm", um(s.error))));
        // The figures.
        line(format!(r#"<text x="{rx}" y="{ty:.1}">○ max {} µm at ({:.2}, {:.2}) mm</text>"#, um(ymax), at.x, at.y));
        line(format!(
            r#"<text x="{rx}" y="{:.1}">RMS {} µm; deepest cut {} µm below</text>"#,
            ty + 22.0,
            um(s.rms_residual),
            um(s.max_gouge)
        ));
        line(format!(r#"<text x="{rx}" y="{:.1}">dashed: the lenses' cells (trim line)</text>"#, ty + 44.0));
        // The inset.
        let isc = zoom as f64 / f.spacing;
        line(format!(
            r#"<text x="{ix}" y="{:.1}">cell ({ci}, {cj}), every node ({:.3} mm)</text>"#,
            iy - 10.0,
            f.spacing
        ));
        underlays.push(Underlay { x: ix as u32, y: iy as u32, width: iw as u32, height: ih as u32, zoom, rgb: inset });
        line(format!(
            r##"<rect x="{ix}" y="{iy:.1}" width="{iw_px:.1}" height="{ih_px:.1}" fill="none" stroke="#000" stroke-width="2"/>"##
        ));
        let (px_, py_) = (ix + (at.x - inset_lo.x) * isc, iy + ih_px - (at.y - inset_lo.y) * isc);
        line(format!(r##"<circle cx="{px_:.1}" cy="{py_:.1}" r="7" fill="none" stroke="#000" stroke-width="2.5"/>"##));
        line(format!(r##"<circle cx="{px_:.1}" cy="{py_:.1}" r="7" fill="none" stroke="#fff" stroke-width="1"/>"##));
        for t in ticks(inset_span.x, 4) {
            let x = ix + t * isc;
            line(format!(
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#222"/>"##,
                iy + ih_px,
                iy + ih_px + 5.0
            ));
            line(format!(
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-size="14">{:.1}</text>"#,
                iy + ih_px + 21.0,
                inset_lo.x + t
            ));
        }
        line(format!(
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="14">x (mm)</text>"#,
            ix + iw_px / 2.0,
            iy + ih_px + 40.0
        ));
        line("</svg>".to_string());
        let mut png = Vec::new();
        write_svg_png(&svg, 1.0, &underlays, Channels::Rgb, &mut png)?;
        Ok(png)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_is_continuous_at_the_budget_and_marks_its_ends() {
        let s = Scale { budget: 0.01, tolerance: 0.05, error: 0.005 };
        assert_eq!(s.colour(0.0), VIRIDIS[0]);
        assert_eq!(s.colour(0.01), VIRIDIS[4]);
        assert_eq!(s.colour(0.010_000_1), WARM[0]);
        assert_eq!(s.colour(0.05), WARM[2]);
        assert_eq!((s.colour(0.051), s.colour(-0.006), s.colour(-0.004)), (OVER, GOUGE, VIRIDIS[0]));
        assert!((s.bar(0.01) - 2.0 / 3.0).abs() < 1e-12 && (s.bar(0.05) - 1.0).abs() < 1e-12);
        assert_eq!(ticks(246.4, 6), [0.0, 50.0, 100.0, 150.0, 200.0]);
        assert_eq!(ticks(10.0, 5), [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    }
}
