//! Images in linear intensity: the reconstruction of a capture (each lens's value at its principal
//! ray's point on the scene surface, bicubic between them, the paper's Fig 15c), the scene itself over
//! the same field, 8-bit sRGB bytes for the PNG writer, and the labelled Fig-11 sheet.

use super::scene::{srgb_encode, SceneTexture};
use super::{Capture, Sampling};
use crate::optics::psf::Scene;

/// A linear-intensity image, `data[(y·width + x)·channels + k]`, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: Vec<f64>,
}

impl Raster {
    pub fn filled(width: usize, height: usize, channels: usize, v: f64) -> Self {
        Self { width, height, channels, data: vec![v; width * height * channels] }
    }

    pub fn get(&self, x: usize, y: usize, k: usize) -> f64 {
        self.data[(y * self.width + x) * self.channels + k]
    }

    fn set(&mut self, x: usize, y: usize, k: usize, v: f64) {
        self.data[(y * self.width + x) * self.channels + k] = v;
    }

    /// 8-bit sRGB samples; values outside `[0, 1]` (bicubic overshoot) are shown as black or white.
    pub fn srgb8(&self) -> Vec<u8> {
        self.data.iter().map(|&v| (srgb_encode(v.clamp(0.0, 1.0)) * 255.0).round() as u8).collect()
    }

    /// The capture itself, one pixel per lens.
    pub fn of_capture(c: &Capture) -> Self {
        Self { width: c.cols, height: c.rows, channels: c.channels, data: c.values.clone() }
    }
}

/// Keys' cubic convolution kernel with `a = −½` (Catmull–Rom, the usual "bicubic").
fn keys(t: f64) -> f64 {
    let t = t.abs();
    if t < 1.0 {
        1.5 * t * t * t - 2.5 * t * t + 1.0
    } else if t < 2.0 {
        -0.5 * t * t * t + 2.5 * t * t - 4.0 * t + 2.0
    } else {
        0.0
    }
}

/// The four taps and weights of the cubic at fractional index `t` on `0..n` (edges replicated).
fn taps(t: f64, n: usize) -> [(usize, f64); 4] {
    let f = t.floor();
    let mut out = [(0, 0.0); 4];
    for (m, o) in out.iter_mut().enumerate() {
        let i = f + m as f64 - 1.0;
        *o = (i.clamp(0.0, (n - 1) as f64) as usize, keys(t - i));
    }
    out
}

/// The fractional lens index at which the principal rays reach `u` (linear between neighbouring rays,
/// half a local step beyond the outer ones), `None` outside the sheet's coverage. Lenses whose rays
/// coincide (a flat part at infinity) cover one point: `u` within `tol` of it.
fn lens_index(s: &Sampling, u: f64, tol: f64) -> Option<f64> {
    let n = s.cols;
    if n == 1 || s.step() == 0.0 {
        return ((u - s.u(0)).abs() <= tol).then_some(0.0);
    }
    let (h0, h1) = (s.step_at(0), s.step_at(n - 1));
    let t0 = (u - s.u(0)) / h0;
    if (-0.5..0.0).contains(&t0) {
        return Some(t0);
    }
    for i in 0..n - 1 {
        let (a, b) = (s.u(i), s.u(i + 1));
        if a != b && (a.min(b)..=a.max(b)).contains(&u) {
            return Some(i as f64 + (u - a) / (b - a));
        }
    }
    let t1 = (u - s.u(n - 1)) / h1;
    (t1 > 0.0 && t1 <= 0.5).then_some((n - 1) as f64 + t1)
}

/// The field along the bend `field = (u_left, u_right)` drawn `width × height`: column `x` is at
/// `u = u_left + (x + ½)(u_right − u_left)/width`; the rows span the capture's rows. Where the sheet
/// covers `u` (between principal rays, or within half a local step beyond the outer ones) the value is
/// bicubic in the lens grid at the fractional lens index the rays reach `u` at ([`lens_index`]: for a
/// uniform bend `(u − u₀)/Δu`), elsewhere black. A flat sheet at infinity covers one point: the column
/// holding it.
pub fn reconstruct(c: &Capture, s: &Sampling, field: (f64, f64), width: usize, height: usize) -> Raster {
    let mut r = Raster::filled(width, height, c.channels, 0.0);
    let step = (field.1 - field.0) / width as f64;
    for x in 0..width {
        let u = field.0 + (x as f64 + 0.5) * step;
        let Some(t) = lens_index(s, u, 0.5 * step.abs()) else { continue };
        let tx = taps(t, s.cols);
        for y in 0..height {
            let ty = taps((y as f64 + 0.5) / height as f64 * s.rows as f64 - 0.5, s.rows);
            for k in 0..c.channels {
                let v: f64 =
                    ty.iter().map(|&(j, wy)| wy * tx.iter().map(|&(i, wx)| wx * c.get(i, j, k)).sum::<f64>()).sum();
                r.set(x, y, k, v);
            }
        }
    }
    r
}

/// The scene over `field` along the bend and `(y_top, y_bottom)` across, `width × height`.
pub fn scene_panel(scene: &SceneTexture, field: (f64, f64), across: (f64, f64), width: usize, height: usize) -> Raster {
    let mut r = Raster::filled(width, height, scene.channels(), 0.0);
    let mut px = vec![0.0; scene.channels()];
    for y in 0..height {
        let v = across.0 + (y as f64 + 0.5) / height as f64 * (across.1 - across.0);
        for x in 0..width {
            scene.value(field.0 + (x as f64 + 0.5) / width as f64 * (field.1 - field.0), v, &mut px);
            for (k, &p) in px.iter().enumerate() {
                r.set(x, y, k, p);
            }
        }
    }
    r
}

/// One row of the sheet: its label and the two panels with the text under each.
pub struct SheetRow<'a> {
    pub label: String,
    pub adaptive: (&'a Raster, String),
    pub rigid: (&'a Raster, String),
}

impl<'a> SheetRow<'a> {
    /// The row of two captures' reconstructions, each captioned with its aliasing.
    pub fn captured(label: String, adaptive: (&'a Raster, f64), rigid: (&'a Raster, f64)) -> Self {
        let text = |aliasing: f64| format!("aliasing {aliasing:.3}");
        Self { label, adaptive: (adaptive.0, text(adaptive.1)), rigid: (rigid.0, text(rigid.1)) }
    }
}

/// Half the scene panel's extent across the bend, for an array of `rows` at `pitch` whose along-bend
/// field is `field` and a panel `aspect` (height over width) tall: the rows' extent at a finite
/// distance; at infinity (every row looks the same way) the panel keeps its aspect over the field.
pub fn across_half(scene: Scene, rows: usize, pitch: f64, field: (f64, f64), aspect: f64) -> f64 {
    match scene {
        Scene::Finite(_) => 0.5 * rows as f64 * pitch,
        Scene::Infinite => 0.5 * (field.1 - field.0) * aspect,
    }
}

/// Smallest side of a panel on the sheet (pixels): smaller panels are drawn at a whole multiple.
const MIN_PANEL: usize = 320;
/// Type sizes (pixels) and the gap between panels.
const TITLE: f64 = 22.0;
const TEXT: f64 = 18.0;
const GAP: f64 = 24.0;

/// A conservative width of `text` set at `size` in DejaVu Sans (its widest common glyphs are about
/// 0.7 em; most are narrower), so that no text is laid out past the sheet's edge.
fn text_width(text: &str, size: f64) -> f64 {
    0.7 * size * text.chars().count() as f64
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The Fig-11 sheet as a PNG: `caption` on top, the scene, then one row per design or curvature,
/// adaptive left and rigid right, each labelled and with its text under it. Real type (an SVG over the
/// panels as pixel underlays, [`crate::export::svg_png`]); panels smaller than [`MIN_PANEL`] are
/// drawn at a whole multiple of their size, each pixel a block; the sheet is as wide as its longest
/// text needs. Grey when the panels are.
pub fn sheet(scene: &Raster, caption: &str, rows: &[SheetRow]) -> std::io::Result<Vec<u8>> {
    use crate::export::png::Channels;
    use crate::export::svg_png::{write_svg_png, Underlay};
    let zoom = MIN_PANEL.div_ceil(scene.width.min(scene.height).max(1)).max(1);
    let (pw, ph) = ((scene.width * zoom) as f64, (scene.height * zoom) as f64);
    let label_w = rows.iter().map(|r| text_width(&r.label, TEXT)).fold(text_width("scene", TEXT), f64::max);
    let (x1, line) = ((GAP + label_w + GAP).ceil(), TEXT * 1.5);
    let x2 = x1 + pw + GAP;
    let under_w =
        rows.iter().flat_map(|r| [text_width(&r.adaptive.1, TEXT), text_width(&r.rigid.1, TEXT)]).fold(0.0, f64::max);
    let width = (x2 + pw.max(under_w) + GAP).max(GAP + text_width(caption, TITLE) + GAP).ceil();
    let row_h = ph + line + GAP;
    let height = (GAP + TITLE * 1.5 + ph + GAP + line + rows.len() as f64 * row_h + GAP).ceil();
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="{TEXT}">"#
    );
    let mut under = Vec::new();
    let mut panel = |r: &Raster, x: f64, y: f64| {
        let grey = r.srgb8();
        let rgb = if r.channels == 1 { grey.iter().flat_map(|&v| [v, v, v]).collect() } else { grey };
        under.push(Underlay {
            x: x as u32,
            y: y as u32,
            width: r.width as u32,
            height: r.height as u32,
            zoom: zoom as u32,
            rgb,
        });
    };
    let mut y = GAP;
    svg.push_str(&format!(r#"<text x="{GAP}" y="{:.1}" font-size="{TITLE}">{}</text>"#, y + TITLE, esc(caption)));
    y += TITLE * 1.5;
    svg.push_str(&format!(r#"<text x="{GAP}" y="{:.1}">scene</text>"#, y + ph / 2.0 + TEXT / 3.0));
    panel(scene, x1, y.round());
    y = y.round() + ph + GAP;
    for (x, name) in [(x1, "adaptive sheet"), (x2, "rigid sheet")] {
        svg.push_str(&format!(r#"<text x="{x}" y="{:.1}" font-weight="bold">{name}</text>"#, y + TEXT));
    }
    y += line;
    for r in rows {
        let top = y.round();
        svg.push_str(&format!(r#"<text x="{GAP}" y="{:.1}">{}</text>"#, top + ph / 2.0 + TEXT / 3.0, esc(&r.label)));
        panel(r.adaptive.0, x1, top);
        panel(r.rigid.0, x2, top);
        for (x, text) in [(x1, &r.adaptive.1), (x2, &r.rigid.1)] {
            svg.push_str(&format!(r#"<text x="{x}" y="{:.1}">{}</text>"#, top + ph + TEXT * 1.2, esc(text)));
        }
        y += row_h;
    }
    svg.push_str("</svg>");
    let channels = if scene.channels == 1 { Channels::Grey } else { Channels::Rgb };
    let mut png = Vec::new();
    write_svg_png(&svg, 1.0, &under, channels, &mut png)?;
    Ok(png)
}
