//! The scene on its surface: the built-in sum of sinusoids along the bend (the paper's Fig 11 texture)
//! or a user's PNG mapped over the sheet's field of view, in linear intensity; its split at a Nyquist
//! frequency (for the aliasing figure); the sRGB transfer both ways.
//!
//! A user PNG is read by the `png` crate, expanded to 8- or 16-bit grey or RGB (palette expanded, alpha
//! dropped, no compositing), and its samples taken as sRGB-encoded whatever its `gAMA`/`iCCP` chunks
//! say (what nearly every PNG means), then decoded to linear light, where the optics adds.

use rustfft::{num_complex::Complex, FftPlanner};

use super::LineSpread;

/// sRGB encoding of a linear intensity in `[0, 1]` (IEC 61966-2-1).
pub fn srgb_encode(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB decoding to linear intensity of a value in `[0, 1]`.
pub fn srgb_decode(v: f64) -> f64 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Luminance of one pixel (Rec. 709 weights on linear RGB; grey is itself).
pub fn luminance(px: &[f64]) -> f64 {
    match px {
        [g] => *g,
        [r, g, b] => 0.2126 * r + 0.7152 * g + 0.0722 * b,
        _ => unreachable!("one or three channels"),
    }
}

/// `mean + Σ aₖ cos(2π fₖ u)`: varies along the bend only.
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoids {
    pub mean: f64,
    /// `(frequency in cycles per unit of u, amplitude)`.
    pub components: Vec<(f64, f64)>,
}

impl Sinusoids {
    /// The paper's texture: a low and a high frequency, each of amplitude ¼ about ½ (so it spans 0..1).
    pub fn two(low: f64, high: f64) -> Self {
        Self { mean: 0.5, components: vec![(low, 0.25), (high, 0.25)] }
    }

    /// One frequency of amplitude ¼ about ½ (the tests' scene).
    pub fn single(f: f64) -> Self {
        Self { mean: 0.5, components: vec![(f, 0.25)] }
    }

    fn value(&self, u: f64) -> f64 {
        self.mean + self.components.iter().map(|&(f, a)| a * (std::f64::consts::TAU * f * u).cos()).sum::<f64>()
    }
}

/// An image (linear intensity) laid over `[u_left, u_right] × [y_top, y_bottom]` of the scene
/// surface, pixel centres at the middle of their cells; beyond its edge the edge pixels continue.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneImage {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    /// `data[(r·width + c)·channels + k]`, row 0 at the top.
    pub data: Vec<f64>,
    pub u_left: f64,
    pub u_right: f64,
    pub y_top: f64,
    pub y_bottom: f64,
}

/// A decoded user PNG in linear intensity.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: Vec<f64>,
}

/// Decode a PNG (module doc for what is kept); the message says what is wrong with the file.
pub fn decode_png(bytes: &[u8]) -> Result<Decoded, String> {
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec.read_info().map_err(|e| format!("not a readable PNG ({e})"))?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(|e| format!("not a readable PNG ({e})"))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let (src, channels) = match info.color_type {
        png::ColorType::Grayscale => (1, 1),
        png::ColorType::GrayscaleAlpha => (2, 1),
        png::ColorType::Rgb => (3, 3),
        png::ColorType::Rgba => (4, 3),
        png::ColorType::Indexed => return Err("an indexed PNG the decoder did not expand".into()),
    };
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let bytes_per = if wide { 2 } else { 1 };
    let max = if wide { 65535.0 } else { 255.0 };
    let mut data = Vec::with_capacity(w * h * channels);
    for r in 0..h {
        let line = &buf[r * info.line_size..][..w * src * bytes_per];
        for c in 0..w {
            for k in 0..channels {
                let at = (c * src + k) * bytes_per;
                let v = if wide { u16::from_be_bytes([line[at], line[at + 1]]) as f64 } else { line[at] as f64 };
                data.push(srgb_decode(v / max));
            }
        }
    }
    Ok(Decoded { width: w, height: h, channels, data })
}

impl SceneImage {
    /// `image` over the given extent of the scene surface.
    pub fn new(image: Decoded, (u_left, u_right): (f64, f64), (y_top, y_bottom): (f64, f64)) -> Self {
        let Decoded { width, height, channels, data } = image;
        Self { width, height, channels, data, u_left, u_right, y_top, y_bottom }
    }

    /// Fractional column of `u` (pixel centres at whole numbers), clamped to the image.
    fn col(&self, u: f64) -> f64 {
        let c = (u - self.u_left) / (self.u_right - self.u_left) * self.width as f64 - 0.5;
        c.clamp(0.0, (self.width - 1) as f64)
    }

    fn row(&self, y: f64) -> f64 {
        let r = (y - self.y_top) / (self.y_bottom - self.y_top) * self.height as f64 - 0.5;
        if r.is_finite() {
            r.clamp(0.0, (self.height - 1) as f64)
        } else {
            0.0
        }
    }

    fn px(&self, c: usize, r: usize, k: usize) -> f64 {
        self.data[(r * self.width + c) * self.channels + k]
    }

    /// The two columns and the weight of the second that interpolate a row linearly at fractional
    /// column `x`: `(1 − t)·px(c0) + t·px(c1)`.
    fn tap(&self, x: f64) -> (usize, usize, f64) {
        let c0 = x.floor() as usize;
        (c0, (c0 + 1).min(self.width - 1), x - c0 as f64)
    }

    /// Row `r` at fractional column `x`, channel `k`, by linear interpolation.
    fn along(&self, r: usize, x: f64, k: usize) -> f64 {
        let (c0, c1, t) = self.tap(x);
        (1.0 - t) * self.px(c0, r, k) + t * self.px(c1, r, k)
    }

    /// Bilinear value at `(u, y)` into `out`.
    pub fn value(&self, u: f64, y: f64, out: &mut [f64]) {
        let (x, r) = (self.col(u), self.row(y));
        let r0 = r.floor() as usize;
        let r1 = (r0 + 1).min(self.height - 1);
        let t = r - r0 as f64;
        for (k, o) in out.iter_mut().enumerate() {
            *o = (1.0 - t) * self.along(r0, x, k) + t * self.along(r1, x, k);
        }
    }

    /// `∫∫ image(u + a, y + b) P_along(a) P_across(b)` with the bilinear image: the along-bend sums of
    /// the rows the across spread touches first, then the across sum on them (the same bilinear
    /// value, separably).
    fn weighted(&self, along: &LineSpread, across: &LineSpread, u: f64, y: f64, out: &mut [f64]) {
        let rows: Vec<f64> = across.coords.iter().map(|&b| self.row(y + b)).collect();
        let lo = rows.iter().fold(f64::INFINITY, |a, &r| a.min(r)).floor() as usize;
        let hi = (rows.iter().fold(0.0f64, |a, &r| a.max(r)).floor() as usize + 1).min(self.height - 1);
        // Each along-the-bend sample's two columns and weight (`along`'s interpolation), found once for
        // every row and channel.
        let taps: Vec<(usize, usize, f64)> = along.coords.iter().map(|&a| self.tap(self.col(u + a))).collect();
        for (k, o) in out.iter_mut().enumerate() {
            let sums: Vec<f64> = (lo..=hi)
                .map(|r| {
                    taps.iter()
                        .zip(&along.weights)
                        .map(|(&(c0, c1, t), &w)| w * ((1.0 - t) * self.px(c0, r, k) + t * self.px(c1, r, k)))
                        .sum()
                })
                .collect();
            *o = rows
                .iter()
                .zip(&across.weights)
                .map(|(&r, &w)| {
                    let r0 = r.floor() as usize;
                    let r1 = (r0 + 1).min(hi);
                    let t = r - r0 as f64;
                    w * ((1.0 - t) * sums[r0 - lo] + t * sums[r1 - lo])
                })
                .sum();
        }
    }

    /// The in-band part (frequencies along the bend up to `nyquist`, cycles per unit of `u`) and the
    /// rest, each row mirrored before its DFT so the image's edges make no false high frequencies.
    fn split(&self, nyquist: f64) -> (Self, Self) {
        let n = 2 * self.width;
        let du = (self.u_right - self.u_left) / self.width as f64;
        let mut planner = FftPlanner::<f64>::new();
        let (fwd, inv) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        let mut inband = self.data.clone();
        let mut buf = vec![Complex::new(0.0, 0.0); n];
        for r in 0..self.height {
            for k in 0..self.channels {
                for c in 0..self.width {
                    let v = self.px(c, r, k);
                    buf[c] = Complex::new(v, 0.0);
                    buf[n - 1 - c] = Complex::new(v, 0.0);
                }
                fwd.process(&mut buf);
                for (b, z) in buf.iter_mut().enumerate() {
                    let f = b.min(n - b) as f64 / (n as f64 * du.abs());
                    if f > nyquist {
                        *z = Complex::new(0.0, 0.0);
                    }
                }
                inv.process(&mut buf);
                for c in 0..self.width {
                    inband[(r * self.width + c) * self.channels + k] = buf[c].re / n as f64;
                }
            }
        }
        let rest = self.data.iter().zip(&inband).map(|(a, b)| a - b).collect();
        (Self { data: inband, ..self.clone() }, Self { data: rest, ..self.clone() })
    }
}

/// What the sheet looks at.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneTexture {
    Sinusoids(Sinusoids),
    Image(SceneImage),
}

impl SceneTexture {
    pub fn channels(&self) -> usize {
        match self {
            SceneTexture::Sinusoids(_) => 1,
            SceneTexture::Image(i) => i.channels,
        }
    }

    /// The scene at `(u, y)`.
    pub fn value(&self, u: f64, y: f64, out: &mut [f64]) {
        match self {
            SceneTexture::Sinusoids(s) => out[0] = s.value(u),
            SceneTexture::Image(i) => i.value(u, y, out),
        }
    }

    /// The scene around `(u, y)` weighted by the two line spreads (each of unit sum).
    pub fn weighted(&self, along: &LineSpread, across: &LineSpread, u: f64, y: f64, out: &mut [f64]) {
        match self {
            // Constant across the bend: the across spread's unit sum is all that is left of it.
            SceneTexture::Sinusoids(s) => {
                out[0] = along.coords.iter().zip(&along.weights).map(|(&a, &w)| w * s.value(u + a)).sum();
            }
            SceneTexture::Image(i) => i.weighted(along, across, u, y, out),
        }
    }

    /// The part at frequencies along the bend up to `nyquist` and the rest (infinite: all in band).
    pub fn split(&self, nyquist: f64) -> (SceneTexture, SceneTexture) {
        match self {
            SceneTexture::Sinusoids(s) => {
                let (lo, hi): (Vec<_>, Vec<_>) = s.components.iter().partition(|c| c.0 <= nyquist);
                (
                    SceneTexture::Sinusoids(Sinusoids { mean: s.mean, components: lo }),
                    SceneTexture::Sinusoids(Sinusoids { mean: 0.0, components: hi }),
                )
            }
            SceneTexture::Image(i) if nyquist.is_infinite() => {
                let zero = SceneImage { data: vec![0.0; i.data.len()], ..i.clone() };
                (self.clone(), SceneTexture::Image(zero))
            }
            SceneTexture::Image(i) => {
                let (a, b) = i.split(nyquist);
                (SceneTexture::Image(a), SceneTexture::Image(b))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_matches_the_standard() {
        for v in [0.0, 0.002, 0.2, 0.5, 1.0] {
            assert!((srgb_decode(srgb_encode(v)) - v).abs() < 1e-12);
        }
        // 50 % linear is sRGB 188/255 (the standard's table).
        assert_eq!((srgb_encode(0.5) * 255.0).round(), 188.0);
    }

    #[test]
    fn the_image_split_keeps_low_rows_and_moves_high_ones() {
        // Columns carry 0.5 + 0.2 cos(2π·2u) + 0.1 cos(2π·9u) over u ∈ [0, 1): 64 pixels, whole periods,
        // so the split at 5 cycles separates them (mirroring keeps whole-period rows exact).
        let w = 64;
        let f = |u: f64, k: f64| (std::f64::consts::TAU * k * u).cos();
        let data: Vec<f64> = (0..w)
            .map(|c| {
                let u = (c as f64 + 0.5) / w as f64;
                0.5 + 0.2 * f(u, 2.0) + 0.1 * f(u, 9.0)
            })
            .collect();
        let img =
            SceneImage { width: w, height: 1, channels: 1, data, u_left: 0.0, u_right: 1.0, y_top: 0.0, y_bottom: 1.0 };
        let (a, b) = img.split(5.0);
        for c in 0..w {
            let u = (c as f64 + 0.5) / w as f64;
            assert!((a.data[c] - (0.5 + 0.2 * f(u, 2.0))).abs() < 1e-9, "{c}");
            assert!((b.data[c] - 0.1 * f(u, 9.0)).abs() < 1e-9, "{c}");
        }
    }
}
