//! Images in linear intensity: the reconstruction of a capture (each lens's value at its principal
//! ray's point on the scene surface, bicubic between them, the paper's Fig 15c), the scene itself over
//! the same field, 8-bit sRGB bytes for the PNG writer, and the labelled Fig-11 sheet.

use super::font;
use super::scene::{srgb_encode, SceneTexture};
use super::{Capture, Sampling};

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

    /// Copy `src` with its top-left corner at `(x0, y0)` (same channel count).
    fn blit(&mut self, src: &Raster, x0: usize, y0: usize) {
        for y in 0..src.height {
            for x in 0..src.width {
                for k in 0..self.channels {
                    self.set(x0 + x, y0 + y, k, src.get(x, y, k.min(src.channels - 1)));
                }
            }
        }
    }

    /// `text` in black with its top-left corner at `(x0, y0)`, clipped to the image.
    fn text(&mut self, text: &str, x0: usize, y0: usize, scale: usize) {
        let (w, h, ch) = (self.width, self.height, self.channels);
        font::draw(text, x0, y0, scale, |x, y| {
            if x < w && y < h {
                for k in 0..ch {
                    self.data[(y * w + x) * ch + k] = 0.0;
                }
            }
        });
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

/// Text scale and spacing of the sheet.
const SCALE: usize = 2;
const GAP: usize = 12;

/// The Fig-11 sheet: the scene on top (with `caption`), then one row per curvature, adaptive left and
/// rigid right, each labelled; white background.
pub fn sheet(scene: &Raster, caption: &str, rows: &[SheetRow]) -> Raster {
    let line = font::HEIGHT * SCALE;
    let (pw, ph) = (scene.width, scene.height);
    let label_w = rows.iter().map(|r| font::width(&r.label, SCALE)).max().unwrap_or(0).max(font::width("scene", SCALE));
    let width = GAP + label_w + GAP + pw + GAP + pw + GAP;
    let row_h = ph + line + GAP;
    let height = GAP + line + ph + line + GAP + line + rows.len() * row_h + GAP;
    let mut out =
        Raster::filled(width.max(GAP + label_w + GAP + font::width(caption, SCALE)), height, scene.channels, 1.0);
    let x1 = GAP + label_w + GAP;
    let x2 = x1 + pw + GAP;
    let mut y = GAP;
    out.text(caption, x1, y, SCALE);
    y += line;
    out.text("scene", GAP, y + ph / 2 - line / 2, SCALE);
    out.blit(scene, x1, y);
    y += ph + line + GAP;
    out.text("adaptive", x1, y, SCALE);
    out.text("rigid", x2, y, SCALE);
    y += line;
    for r in rows {
        out.text(&r.label, GAP, y + ph / 2 - line / 2, SCALE);
        out.blit(r.adaptive.0, x1, y);
        out.blit(r.rigid.0, x2, y);
        out.text(&r.adaptive.1, x1, y + ph + 2, SCALE);
        out.text(&r.rigid.1, x2, y + ph + 2, SCALE);
        y += row_h;
    }
    out
}
