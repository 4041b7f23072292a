//! A small, dependency-free SVG line-plot writer shared by every report (optics FOV curves and PSFs,
//! mechanics profiles and convergence charts, ...).
//!
//! Usage: build a [`LinePlot`] (title, axis labels, one [`Series`] per curve), then write it with
//! [`LinePlot::write_svg`] and its source data with [`LinePlot::write_json`] — the repo rule is that
//! every plot ships with the JSON it was drawn from, so it can be redrawn elsewhere
//! ([`LinePlot::files`] encodes the pair as output files). Both writers go into any `impl Write`,
//! never to a path, and are deterministic: fixed colours in series order, fixed float formatting
//! (4 significant decimals in the SVG, shortest round-trip `f64` in the JSON), no timestamps. Axes
//! span the data (plus 4 %), or what [`LinePlot::x_range`]/[`LinePlot::y_range`] fix, with "nice"
//! 1-2-5 ticks; set `log_y` (and `log_x`) for convergence and speed-accuracy plots (non-positive values are
//! skipped): a log axis gets decade ticks labelled as numbers (`1e-3`, `0.01`, `0.1`, `1`, `10`, `100`,
//! `1e4`), with 2 and 5 between them when the axis spans less than two decades.
//!
//! Why our own writer and not `plotters` (SVG backend): the golden and CLI tests pin these plots' SVG
//! and JSON, other report code extends this writer (bands, bar charts, histograms, inline SVG for
//! `check.html`), and every plot ships its JSON; a second writer would be two ways of drawing one chart.
//!
//! Besides lines: a [`Style::Fill`] series is a filled band ([`Series::band`], e.g. a Monte Carlo
//! range); [`BarChart`] draws horizontal bars from zero (a tornado chart), [`Histogram`] bins values
//! with marked lines (a pass line). Each has the same `files` pair; [`inline_svg`] fits any of them
//! into an HTML page beside others.

use serde::Serialize;
use std::io::{self, Write};

use crate::num::trimmed;
use crate::run::OutputFile;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Style {
    Solid,
    Dashed,
    Dotted,
    /// Markers only (measured points).
    Points,
    /// Line with markers.
    LinePoints,
    /// A closed polygon filled at [`FILL_OPACITY`] (a band: see [`Series::band`]).
    Fill,
}

/// One curve: `x` and `y` of equal length.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: Style,
    /// `#rrggbb`; `None` takes the palette colour of the series' index.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colour: Option<String>,
}

impl Series {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Self { label: label.into(), x, y, style, colour: None }
    }

    /// The area between `lo` and `hi` over `x`, as one [`Style::Fill`] polygon: `x` forward along `lo`,
    /// then back along `hi` (so the JSON holds the outline, which redraws as it is).
    pub fn band(label: impl Into<String>, x: &[f64], lo: &[f64], hi: &[f64]) -> Self {
        let n = x.len().min(lo.len()).min(hi.len());
        let xs = x[..n].iter().chain(x[..n].iter().rev()).copied().collect();
        let ys = lo[..n].iter().chain(hi[..n].iter().rev()).copied().collect();
        Self::new(label, xs, ys, Style::Fill)
    }

    /// The same series drawn in `colour` (`#rrggbb`) instead of its palette colour.
    pub fn coloured(mut self, colour: &str) -> Self {
        self.colour = Some(colour.to_string());
        self
    }
}

/// A 2-D line chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub log_y: bool,
    /// Left out of the JSON when false, so the data of every linear-x plot reads as before.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub log_x: bool,
    /// Text beside data points (a rung's name beside its marker); left out of the JSON when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<Note>,
}

/// A label at a data point, written just above and right of it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Note {
    pub x: f64,
    pub y: f64,
    pub text: String,
}

const PALETTE: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];
const W: f64 = 720.0;
const H: f64 = 460.0;
const ML: f64 = 78.0;
const MR: f64 = 190.0;
const MT: f64 = 40.0;
const MB: f64 = 56.0;

impl LinePlot {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_range: None,
            y_range: None,
            log_y: false,
            log_x: false,
            notes: Vec::new(),
        }
    }

    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// The plot as `svg_name` and its source data as `json_name`, in that order.
    pub fn files(&self, svg_name: &str, json_name: &str) -> [OutputFile; 2] {
        let (mut svg, mut json) = (Vec::new(), Vec::new());
        // Writing into a Vec cannot fail, and a plot's plain fields always serialize.
        self.write_svg(&mut svg).expect("writing into a Vec");
        self.write_json(&mut json).expect("writing into a Vec");
        [OutputFile::new(svg_name, svg), OutputFile::new(json_name, json)]
    }

    /// The plot's source data as pretty JSON (the same struct the SVG is drawn from).
    pub fn write_json(&self, out: &mut impl Write) -> io::Result<()> {
        serde_json::to_writer_pretty(&mut *out, self).map_err(io::Error::other)?;
        out.write_all(b"\n")
    }

    fn ty(&self, y: f64) -> Option<f64> {
        axis_value(self.log_y, y)
    }

    fn tx(&self, x: f64) -> Option<f64> {
        axis_value(self.log_x, x)
    }

    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if let (Some(x), Some(y)) = (self.tx(x), self.ty(y)) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = |a: f64, b: f64| {
            if b - a <= 0.0 {
                let d = if a == 0.0 { 1.0 } else { 0.05 * a.abs() };
                (a - d, b + d)
            } else {
                let d = 0.04 * (b - a);
                (a - d, b + d)
            }
        };
        let xr = match self.x_range {
            Some((a, b)) if self.log_x => (a.max(1e-300).log10(), b.max(1e-300).log10()),
            Some(r) => r,
            None => pad(x0, x1),
        };
        let yr = match self.y_range {
            Some((a, b)) if self.log_y => (a.max(1e-300).log10(), b.max(1e-300).log10()),
            Some(r) => r,
            None => pad(y0, y1),
        };
        (xr, yr)
    }

    /// Render as a standalone SVG document.
    pub fn write_svg(&self, out: &mut impl Write) -> io::Result<()> {
        let ((x0, x1), (y0, y1)) = self.extent();
        let (pw, ph) = (W - ML - MR, H - MT - MB);
        let sx = |x: f64| ML + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| MT + ph - (y - y0) / (y1 - y0) * ph;
        writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
        )?;
        writeln!(out, r#"<rect width="{W}" height="{H}" fill="white"/>"#)?;
        writeln!(
            out,
            r#"<text x="{:.1}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            ML + pw / 2.0,
            esc(&self.title)
        )?;
        writeln!(out, r##"<rect x="{ML}" y="{MT}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##)?;
        for (t, label) in axis_ticks(self.log_x, x0, x1) {
            let x = sx(t);
            writeln!(out, r##"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{MT}" stroke="#ddd"/>"##, MT + ph)?;
            writeln!(out, r#"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{label}</text>"#, MT + ph + 16.0)?;
        }
        for (t, label) in axis_ticks(self.log_y, y0, y1) {
            let y = sy(t);
            writeln!(out, r##"<line x1="{ML}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#ddd"/>"##, ML + pw)?;
            writeln!(out, r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#, ML - 6.0, y + 4.0, label)?;
        }
        writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            ML + pw / 2.0,
            H - 14.0,
            esc(&self.x_label)
        )?;
        writeln!(
            out,
            r#"<text x="18" y="{:.1}" text-anchor="middle" transform="rotate(-90 18 {:.1})">{}</text>"#,
            MT + ph / 2.0,
            MT + ph / 2.0,
            esc(&self.y_label)
        )?;
        writeln!(out, r#"<clipPath id="plot"><rect x="{ML}" y="{MT}" width="{pw}" height="{ph}"/></clipPath>"#)?;
        for (i, s) in self.series.iter().enumerate() {
            let c = s.colour.as_deref().unwrap_or(PALETTE[i % PALETTE.len()]);
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(&s.y)
                    .filter_map(|(&x, &y)| Some((self.tx(x)?, self.ty(y)?)))
                    .map(|(x, y)| (sx(x), sy(y)))
                    .collect();
            let (ly, lx) = (MT + 14.0 + 18.0 * i as f64, ML + pw + 12.0);
            if s.style == Style::Fill {
                write_fill(out, &pts, c, (lx, ly), &s.label)?;
                continue;
            }
            let dash = match s.style {
                Style::Dashed => r#" stroke-dasharray="7 4""#,
                Style::Dotted => r#" stroke-dasharray="2 3""#,
                _ => "",
            };
            if s.style != Style::Points && pts.len() > 1 {
                write!(
                    out,
                    r#"<polyline clip-path="url(#plot)" fill="none" stroke="{c}" stroke-width="1.8"{dash} points=""#
                )?;
                for (k, (x, y)) in pts.iter().enumerate() {
                    write!(out, "{}{x:.2},{y:.2}", if k > 0 { " " } else { "" })?;
                }
                writeln!(out, r#""/>"#)?;
            }
            if matches!(s.style, Style::Points | Style::LinePoints) {
                for (x, y) in &pts {
                    writeln!(out, r#"<circle clip-path="url(#plot)" cx="{x:.2}" cy="{y:.2}" r="3" fill="{c}"/>"#)?;
                }
            }
            let ly = MT + 14.0 + 18.0 * i as f64;
            let lx = ML + pw + 12.0;
            if s.style == Style::Points {
                // Markers only: the legend shows a marker, not a line the plot does not draw.
                writeln!(out, r#"<circle cx="{:.1}" cy="{ly:.1}" r="3" fill="{c}"/>"#, lx + 12.0)?;
            } else {
                writeln!(
                    out,
                    r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{c}" stroke-width="2"{dash}/>"#,
                    lx + 24.0
                )?;
            }
            writeln!(out, r#"<text x="{:.1}" y="{:.1}">{}</text>"#, lx + 30.0, ly + 4.0, esc(&s.label))?;
        }
        for n in &self.notes {
            if let (Some(x), Some(y)) = (self.tx(n.x), self.ty(n.y)) {
                let (x, y) = (sx(x), sy(y));
                writeln!(out, r#"<text x="{:.2}" y="{:.2}" font-size="10">{}</text>"#, x + 5.0, y - 5.0, esc(&n.text))?;
            }
        }
        writeln!(out, "</svg>")
    }
}

/// Several plots as one SVG document, `cols` to a row under `title`, each panel the plot's own SVG
/// nested at its place (its clip path renamed `p<k>-clip`, so the panels keep their own).
pub fn write_panels_svg(title: &str, panels: &[LinePlot], cols: usize, out: &mut impl Write) -> io::Result<()> {
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols);
    let (w, h) = (W * cols.min(panels.len()).max(1) as f64, 36.0 + H * rows as f64);
    writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    )?;
    writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#)?;
    writeln!(out, r#"<text x="{:.1}" y="24" text-anchor="middle" font-size="17">{}</text>"#, w / 2.0, esc(title))?;
    for (k, p) in panels.iter().enumerate() {
        let mut svg = Vec::new();
        p.write_svg(&mut svg)?;
        let svg = inline_svg(&String::from_utf8(svg).expect("the writer writes UTF-8"), &format!("p{k}"));
        let (x, y) = (W * (k % cols) as f64, 36.0 + H * (k / cols) as f64);
        out.write_all(svg.replacen("<svg ", &format!(r#"<svg x="{x}" y="{y}" "#), 1).as_bytes())?;
    }
    writeln!(out, "</svg>")
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A data value in axis coordinates: its `log10` on a log axis (non-positive values have none).
fn axis_value(log: bool, v: f64) -> Option<f64> {
    if log {
        (v > 0.0 && v.is_finite()).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

/// An axis's ticks (in axis coordinates) and their labels over `[a, b]`: 1-2-5 ticks on a linear axis;
/// on a log axis (`a`, `b` are `log10`s) the decades inside, every second or fifth one when there are
/// many, and 2 and 5 within each decade when fewer than three decades fit.
fn axis_ticks(log: bool, a: f64, b: f64) -> Vec<(f64, String)> {
    if !log {
        return ticks(a, b).into_iter().map(|t| (t, trimmed(t, 4))).collect();
    }
    if !(a.is_finite() && b.is_finite() && b > a) {
        return vec![(a, decade_label(a.round() as i32, 1.0))];
    }
    let (k0, k1) = (a.floor() as i32, b.ceil() as i32);
    let inside = |t: f64| t >= a - 1e-9 && t <= b + 1e-9;
    let decades: Vec<i32> = (k0..=k1).filter(|&k| inside(k as f64)).collect();
    let mantissas: &[f64] = if decades.len() >= 3 { &[1.0] } else { &[1.0, 2.0, 5.0] };
    let every = match decades.len() {
        0..=8 => 1,
        9..=16 => 2,
        _ => 5,
    };
    let mut out = Vec::new();
    for k in k0..=k1 {
        for &m in mantissas {
            let t = k as f64 + m.log10();
            if inside(t) && (m != 1.0 || k.rem_euclid(every) == 0) {
                out.push((t, decade_label(k, m)));
            }
        }
    }
    out
}

/// `m·10^k` as a tick label: plain decimals from 0.01 to 1000 (`0.02`, `5`, `100`), `me±k` beyond
/// (`1e-3`, `2e-5`, `1e4`).
fn decade_label(k: i32, m: f64) -> String {
    if (-2..=3).contains(&k) {
        trimmed(m * 10f64.powi(k), 4)
    } else {
        format!("{m}e{k}")
    }
}

/// 1-2-5 ticks covering `[a, b]`, about 6 of them.
fn ticks(a: f64, b: f64) -> Vec<f64> {
    let span = b - a;
    if !span.is_finite() || span <= 0.0 {
        return vec![a];
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (a / step).ceil() as i64;
    let last = (b / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Opacity of a [`Style::Fill`] series, so that overlapping bands and the grid stay visible.
pub const FILL_OPACITY: f64 = 0.25;

/// A filled polygon in plot coordinates, and its legend swatch at `(lx, ly)`.
fn write_fill(out: &mut impl Write, pts: &[(f64, f64)], c: &str, (lx, ly): (f64, f64), label: &str) -> io::Result<()> {
    if pts.len() > 2 {
        write!(
            out,
            r#"<polygon clip-path="url(#plot)" fill="{c}" fill-opacity="{FILL_OPACITY}" stroke="none" points=""#
        )?;
        for (k, (x, y)) in pts.iter().enumerate() {
            write!(out, "{}{x:.2},{y:.2}", if k > 0 { " " } else { "" })?;
        }
        writeln!(out, r#""/>"#)?;
    }
    writeln!(
        out,
        r#"<rect x="{lx:.1}" y="{:.1}" width="24" height="12" fill="{c}" fill-opacity="{FILL_OPACITY}"/>"#,
        ly - 6.0
    )?;
    writeln!(out, r#"<text x="{:.1}" y="{:.1}">{}</text>"#, lx + 30.0, ly + 4.0, esc(label))
}

/// An SVG of this module fit to sit inline in an HTML page beside others: without the `xmlns`
/// attribute (an HTML parser puts `<svg>` in the SVG namespace itself, and the page then names no URL
/// at all) and with its clip path renamed to `{id}-clip` (ids are global to a page; a second plot's
/// `url(#plot)` would otherwise clip to the first plot's frame).
pub fn inline_svg(svg: &str, id: &str) -> String {
    svg.replacen(r#" xmlns="http://www.w3.org/2000/svg""#, "", 1)
        .replace(r#"<clipPath id="plot">"#, &format!(r#"<clipPath id="{id}-clip">"#))
        .replace("url(#plot)", &format!("url(#{id}-clip)"))
}

/// The SVG bytes as `svg_name` and the JSON of `data` as `json_name`.
fn svg_and_json(svg_name: &str, svg: Vec<u8>, json_name: &str, data: &impl Serialize) -> [OutputFile; 2] {
    // A plot's plain fields always serialize.
    let mut json = serde_json::to_vec_pretty(data).expect("plot data serializes");
    json.push(b'\n');
    [OutputFile::new(svg_name, svg), OutputFile::new(json_name, json)]
}

/// Width in px of `text` at 12 px sans-serif, a little generous (DejaVu Sans averages ~0.6 em), so
/// category labels get the margin they need.
fn text_width(text: &str) -> f64 {
    7.2 * text.chars().count() as f64
}

/// The SVG head every chart shares: document, white background, title.
fn write_head(out: &mut impl Write, (w, h): (f64, f64), title: &str, title_x: f64) -> io::Result<()> {
    writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    )?;
    writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#)?;
    writeln!(out, r#"<text x="{title_x:.1}" y="22" text-anchor="middle" font-size="15">{}</text>"#, esc(title))
}

/// Vertical grid lines and labels of the x ticks over `[x0, x1]`, for a frame from `top` to `bottom`.
fn write_x_ticks(
    out: &mut impl Write,
    (x0, x1): (f64, f64),
    sx: impl Fn(f64) -> f64,
    (top, bottom): (f64, f64),
) -> io::Result<()> {
    for t in ticks(x0, x1) {
        let x = sx(t);
        writeln!(out, r##"<line x1="{x:.2}" y1="{bottom:.2}" x2="{x:.2}" y2="{top:.2}" stroke="#ddd"/>"##)?;
        writeln!(out, r#"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{}</text>"#, bottom + 16.0, trimmed(t, 4))?;
    }
    Ok(())
}

/// `[min, max]` of the finite values and `extra`, widened by 4 % (or by 1 when it is a point).
fn padded_span(values: impl Iterator<Item = f64>, extra: &[f64]) -> (f64, f64) {
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.chain(extra.iter().copied()).filter(|v| v.is_finite()) {
        a = a.min(v);
        b = b.max(v);
    }
    if !a.is_finite() {
        return (0.0, 1.0);
    }
    let d = if b > a { 0.04 * (b - a) } else { a.abs().max(1.0) * 0.05 };
    (a - d, b + d)
}

/// One series of a [`BarChart`]: a value per category, in a fixed colour.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BarSeries {
    pub label: String,
    pub values: Vec<f64>,
    /// `#rrggbb`.
    pub colour: String,
}

/// A horizontal bar chart: one row per category (top to bottom in order), in each row one bar per
/// series drawn from zero, side by side so that neither hides the other; a zero line. Two series over
/// parameters sorted by damage make a tornado chart. Non-finite values draw no bar.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BarChart {
    pub title: String,
    pub x_label: String,
    pub categories: Vec<String>,
    pub series: Vec<BarSeries>,
}

const ROW: f64 = 30.0;

impl BarChart {
    /// The chart as `svg_name` and its source data (this struct) as `json_name`.
    pub fn files(&self, svg_name: &str, json_name: &str) -> [OutputFile; 2] {
        let mut svg = Vec::new();
        self.write_svg(&mut svg).expect("writing into a Vec");
        svg_and_json(svg_name, svg, json_name, self)
    }

    pub fn write_svg(&self, out: &mut impl Write) -> io::Result<()> {
        // Long category labels widen the chart rather than narrow the bars.
        let ml = self.categories.iter().map(|c| text_width(c) + 14.0).fold(ML, f64::max);
        let pw = W - ML - MR;
        let ph = ROW * self.categories.len().max(1) as f64;
        let (w, h) = (ml + pw + MR, MT + ph + MB);
        let (x0, x1) = padded_span(self.series.iter().flat_map(|s| s.values.iter().copied()), &[0.0]);
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        write_head(out, (w, h), &self.title, ml + pw / 2.0)?;
        writeln!(out, r##"<rect x="{ml:.1}" y="{MT}" width="{pw:.1}" height="{ph}" fill="none" stroke="#444"/>"##)?;
        write_x_ticks(out, (x0, x1), sx, (MT, MT + ph))?;
        writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 14.0,
            esc(&self.x_label)
        )?;
        let n = self.series.len().max(1) as f64;
        let bar = (ROW - 8.0) / n;
        for (row, cat) in self.categories.iter().enumerate() {
            let top = MT + ROW * row as f64;
            writeln!(
                out,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
                ml - 6.0,
                top + ROW / 2.0 + 4.0,
                esc(cat)
            )?;
            for (k, s) in self.series.iter().enumerate() {
                let Some(&v) = s.values.get(row).filter(|v| v.is_finite()) else { continue };
                let (a, b) = (sx(0.0).min(sx(v)), sx(0.0).max(sx(v)));
                writeln!(
                    out,
                    r#"<rect x="{a:.2}" y="{:.2}" width="{:.2}" height="{bar:.2}" fill="{}"/>"#,
                    top + 4.0 + bar * k as f64,
                    b - a,
                    s.colour
                )?;
            }
        }
        let z = sx(0.0);
        writeln!(
            out,
            r##"<line x1="{z:.2}" y1="{MT}" x2="{z:.2}" y2="{:.2}" stroke="#000" stroke-width="1.2"/>"##,
            MT + ph
        )?;
        for (k, s) in self.series.iter().enumerate() {
            let (lx, ly) = (ml + pw + 12.0, MT + 14.0 + 18.0 * k as f64);
            writeln!(out, r#"<rect x="{lx:.1}" y="{:.1}" width="24" height="12" fill="{}"/>"#, ly - 6.0, s.colour)?;
            writeln!(out, r#"<text x="{:.1}" y="{:.1}">{}</text>"#, lx + 30.0, ly + 4.0, esc(&s.label))?;
        }
        writeln!(out, "</svg>")
    }
}

/// A vertical line across a [`Histogram`] at `x` (a pass line, a threshold), labelled.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mark {
    pub label: String,
    pub x: f64,
}

/// A histogram of `values` in `bins` equal bins spanning the finite values and every mark, bars in
/// one fixed colour, marks as dashed vertical lines. Its JSON holds the values and the bin edges and
/// counts it was drawn with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    pub title: String,
    pub x_label: String,
    pub values: Vec<f64>,
    pub bins: usize,
    /// `#rrggbb` of the bars.
    pub colour: String,
    pub marks: Vec<Mark>,
}

#[derive(Serialize)]
struct HistogramData<'a> {
    #[serde(flatten)]
    plot: &'a Histogram,
    edges: Vec<f64>,
    counts: Vec<usize>,
}

impl Histogram {
    /// Bin edges (`bins + 1`, increasing) and the count in each bin; the last bin holds its right edge.
    pub fn binned(&self) -> (Vec<f64>, Vec<usize>) {
        let bins = self.bins.max(1);
        let marks: Vec<f64> = self.marks.iter().map(|m| m.x).collect();
        let (lo, hi) = padded_span(self.values.iter().copied(), &marks);
        let width = (hi - lo) / bins as f64;
        let edges = (0..=bins).map(|i| lo + width * i as f64).collect();
        let mut counts = vec![0; bins];
        for v in self.values.iter().filter(|v| v.is_finite()) {
            counts[(((v - lo) / width) as usize).min(bins - 1)] += 1;
        }
        (edges, counts)
    }

    /// The histogram as `svg_name` and its source data (values, bins, edges, counts) as `json_name`.
    pub fn files(&self, svg_name: &str, json_name: &str) -> [OutputFile; 2] {
        let mut svg = Vec::new();
        self.write_svg(&mut svg).expect("writing into a Vec");
        let (edges, counts) = self.binned();
        svg_and_json(svg_name, svg, json_name, &HistogramData { plot: self, edges, counts })
    }

    pub fn write_svg(&self, out: &mut impl Write) -> io::Result<()> {
        let (edges, counts) = self.binned();
        let (x0, x1) = (edges[0], edges[edges.len() - 1]);
        let y1 = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.08;
        let (pw, ph) = (W - ML - MR, H - MT - MB);
        let sx = |x: f64| ML + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| MT + ph - y / y1 * ph;
        write_head(out, (W, H), &self.title, ML + pw / 2.0)?;
        writeln!(out, r##"<rect x="{ML}" y="{MT}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##)?;
        write_x_ticks(out, (x0, x1), sx, (MT, MT + ph))?;
        // Counts are whole numbers: only whole ticks.
        for t in ticks(0.0, y1).into_iter().filter(|t| t.fract() == 0.0) {
            let y = sy(t);
            writeln!(out, r##"<line x1="{ML}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#ddd"/>"##, ML + pw)?;
            writeln!(
                out,
                r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#,
                ML - 6.0,
                y + 4.0,
                trimmed(t, 4)
            )?;
        }
        writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            ML + pw / 2.0,
            H - 14.0,
            esc(&self.x_label)
        )?;
        let mid = MT + ph / 2.0;
        writeln!(
            out,
            r#"<text x="18" y="{mid:.1}" text-anchor="middle" transform="rotate(-90 18 {mid:.1})">samples</text>"#
        )?;
        for (i, &c) in counts.iter().enumerate().filter(|(_, &c)| c > 0) {
            let (a, b) = (sx(edges[i]), sx(edges[i + 1]));
            writeln!(
                out,
                r##"<rect x="{a:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}" stroke="#fff" stroke-width="0.5"/>"##,
                sy(c as f64),
                b - a,
                sy(0.0) - sy(c as f64),
                self.colour
            )?;
        }
        for (k, m) in self.marks.iter().enumerate() {
            let x = sx(m.x);
            writeln!(
                out,
                r##"<line x1="{x:.2}" y1="{MT}" x2="{x:.2}" y2="{:.2}" stroke="#000" stroke-width="1.5" stroke-dasharray="6 3"/>"##,
                MT + ph
            )?;
            let (lx, ly) = (ML + pw + 12.0, MT + 14.0 + 18.0 * k as f64);
            writeln!(
                out,
                r##"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="#000" stroke-width="1.5" stroke-dasharray="6 3"/>"##,
                lx + 24.0
            )?;
            writeln!(out, r#"<text x="{:.1}" y="{:.1}">{}</text>"#, lx + 30.0, ly + 4.0, esc(&m.label))?;
        }
        writeln!(out, "</svg>")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_is_deterministic_and_has_every_series() {
        let p = LinePlot::new("t <1>", "x", "y")
            .with(Series::new("a", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 4.0], Style::Solid))
            .with(Series::new("b", vec![0.0, 2.0], vec![1.0, 3.0], Style::Points));
        let mut s1 = Vec::new();
        let mut s2 = Vec::new();
        p.write_svg(&mut s1).unwrap();
        p.write_svg(&mut s2).unwrap();
        assert_eq!(s1, s2);
        let s = String::from_utf8(s1).unwrap();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert_eq!(s.matches("<polyline").count(), 1);
        assert_eq!(s.matches("<circle").count(), 3, "two markers and the legend's");
        assert!(s.contains("t &lt;1&gt;"));
        let mut j = Vec::new();
        p.write_json(&mut j).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&j).unwrap();
        assert_eq!(v["series"][0]["y"][2], 4.0);
    }

    #[test]
    fn ticks_are_nice() {
        assert_eq!(ticks(0.0, 1.0), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(trimmed(0.6000000000000001, 4), "0.6");
        assert_eq!(ticks(-3.0, 3.0), vec![-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn log_axes_tick_decades_with_plain_labels() {
        let labels = |a: f64, b: f64| axis_ticks(true, a, b).into_iter().map(|t| t.1).collect::<Vec<_>>();
        assert_eq!(labels(-3.2, 2.1), ["1e-3", "0.01", "0.1", "1", "10", "100"]);
        assert_eq!(labels(3.5, 5.2), ["5000", "1e4", "2e4", "5e4", "1e5"]);
        assert_eq!(labels(-12.0, 0.0), ["1e-12", "1e-10", "1e-8", "1e-6", "1e-4", "0.01", "1"]);
        // Each tick sits at the log of the number it names.
        for (t, l) in axis_ticks(true, -3.2, 2.1) {
            assert!((10f64.powf(t) / l.parse::<f64>().unwrap() - 1.0).abs() < 1e-12, "{l} at {t}");
        }
    }

    #[test]
    fn a_band_is_one_filled_outline_under_its_legend_swatch() {
        let b = Series::band("b", &[0.0, 1.0, 2.0], &[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]).coloured("#123456");
        assert_eq!(b.x, vec![0.0, 1.0, 2.0, 2.0, 1.0, 0.0]);
        assert_eq!(b.y, vec![1.0, 2.0, 3.0, 6.0, 4.0, 2.0]);
        let mut svg = Vec::new();
        LinePlot::new("t", "x", "y").with(b).write_svg(&mut svg).unwrap();
        let s = String::from_utf8(svg).unwrap();
        assert_eq!(s.matches("<polygon").count(), 1);
        assert_eq!(s.matches("<polyline").count(), 0);
        assert_eq!(s.matches(r##"fill="#123456" fill-opacity="0.25""##).count(), 2, "polygon and swatch");
    }

    #[test]
    fn bars_start_at_zero_on_their_side() {
        let c = BarChart {
            title: "t".into(),
            x_label: "x".into(),
            categories: vec!["a".into(), "b".into()],
            series: vec![
                BarSeries { label: "lo".into(), values: vec![-2.0, 1.0], colour: "#111111".into() },
                BarSeries { label: "hi".into(), values: vec![3.0, f64::NAN], colour: "#222222".into() },
            ],
        };
        let mut svg = Vec::new();
        c.write_svg(&mut svg).unwrap();
        let s = String::from_utf8(svg).unwrap();
        let bars: Vec<(f64, f64)> = s
            .lines()
            // Bars are (ROW - 8) / 2 = 11 px high; the legend swatches 12.
            .filter(|l| l.starts_with("<rect x=") && l.contains(r#"height="11.00""#))
            .map(|l| {
                let attr = |k: &str| -> f64 {
                    let at = l.find(&format!(" {k}=\"")).unwrap() + k.len() + 3;
                    l[at..at + l[at..].find('"').unwrap()].parse().unwrap()
                };
                (attr("x"), attr("width"))
            })
            .collect();
        assert_eq!(bars.len(), 3, "one bar per finite value: {s}");
        // Span [-2, 3] padded by 4 %: zero sits at 2.2/5.4 of the plot width; -2 ends at its left edge.
        let (ml, pw) = ((7.2 + 14.0f64).max(ML), W - ML - MR);
        let zero = ml + 2.2 / 5.4 * pw;
        assert!((bars[0].0 + bars[0].1 - zero).abs() < 0.02 && (bars[0].1 - 2.0 / 5.4 * pw).abs() < 0.02, "{bars:?}");
        assert!((bars[1].0 - zero).abs() < 0.02 && (bars[1].1 - 3.0 / 5.4 * pw).abs() < 0.02, "{bars:?}");
    }

    #[test]
    fn histogram_counts_by_hand() {
        let h = Histogram {
            title: "t".into(),
            x_label: "x".into(),
            values: vec![0.0, 0.5, 3.0, 3.5, 4.0, f64::NAN],
            bins: 2,
            colour: "#333333".into(),
            marks: vec![Mark { label: "m".into(), x: 1.0 }],
        };
        let (edges, counts) = h.binned();
        assert_eq!(counts, vec![2, 3]);
        assert!((edges[0] + 0.16).abs() < 1e-12 && (edges[2] - 4.16).abs() < 1e-12, "{edges:?}");
        let [svg, json] = h.files("h.svg", "h.json");
        let s = String::from_utf8(svg.bytes).unwrap();
        assert_eq!(s.matches(r##"fill="#333333""##).count(), 2);
        let v: serde_json::Value = serde_json::from_slice(&json.bytes).unwrap();
        assert_eq!(v["counts"], serde_json::json!([2, 3]));
        assert_eq!(v["marks"][0]["x"], 1.0);
    }

    #[test]
    fn inline_svg_names_no_url_and_owns_its_clip() {
        let mut svg = Vec::new();
        LinePlot::new("t", "x", "y")
            .with(Series::new("a", vec![0.0, 1.0], vec![0.0, 1.0], Style::Solid))
            .write_svg(&mut svg)
            .unwrap();
        let s = inline_svg(&String::from_utf8(svg).unwrap(), "p1");
        assert!(!s.contains("http") && !s.contains("#plot)") && !s.contains(r#"id="plot""#), "{s}");
        assert!(s.contains(r#"<clipPath id="p1-clip">"#) && s.contains("url(#p1-clip)"));
    }
}
