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
//! 1-2-5 ticks; set `log_y` for convergence plots (non-positive values are skipped).

use serde::Serialize;
use std::io::{self, Write};

use crate::pipeline::OutputFile;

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
}

/// One curve: `x` and `y` of equal length.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: Style,
}

impl Series {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: Style) -> Self {
        Self { label: label.into(), x, y, style }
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
        if self.log_y {
            (y > 0.0 && y.is_finite()).then(|| y.log10())
        } else {
            y.is_finite().then_some(y)
        }
    }

    fn extent(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if let (true, Some(y)) = (x.is_finite(), self.ty(y)) {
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
        let xr = self.x_range.unwrap_or_else(|| pad(x0, x1));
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
        for t in ticks(x0, x1) {
            let x = sx(t);
            writeln!(out, r##"<line x1="{x:.2}" y1="{:.2}" x2="{x:.2}" y2="{MT}" stroke="#ddd"/>"##, MT + ph)?;
            writeln!(out, r#"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{}</text>"#, MT + ph + 16.0, fmt_tick(t))?;
        }
        for t in ticks(y0, y1) {
            let y = sy(t);
            let label = if self.log_y { format!("1e{}", fmt_tick(t)) } else { fmt_tick(t) };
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
            let c = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> =
                s.x.iter()
                    .zip(&s.y)
                    .filter_map(|(&x, &y)| Some((x, self.ty(y)?)).filter(|p| p.0.is_finite()))
                    .map(|(x, y)| (sx(x), sy(y)))
                    .collect();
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
            writeln!(
                out,
                r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{c}" stroke-width="2"{dash}/>"#,
                lx + 24.0
            )?;
            writeln!(out, r#"<text x="{:.1}" y="{:.1}">{}</text>"#, lx + 30.0, ly + 4.0, esc(&s.label))?;
        }
        writeln!(out, "</svg>")
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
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

fn fmt_tick(t: f64) -> String {
    let t = if t.abs() < 1e-12 { 0.0 } else { t };
    let s = format!("{t:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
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
        assert_eq!(s.matches("<circle").count(), 2);
        assert!(s.contains("t &lt;1&gt;"));
        let mut j = Vec::new();
        p.write_json(&mut j).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&j).unwrap();
        assert_eq!(v["series"][0]["y"][2], 4.0);
    }

    #[test]
    fn ticks_are_nice() {
        assert_eq!(ticks(0.0, 1.0), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(fmt_tick(0.6000000000000001), "0.6");
        assert_eq!(ticks(-3.0, 3.0), vec![-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0]);
    }
}
