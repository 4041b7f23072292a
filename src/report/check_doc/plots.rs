//! The check's plots, each a [`Plot`]: its file stem, its caption and its drawing (SVG with its JSON
//! data). [`PLOTS`] is their order in the files and on the page; `check.md` names a figure by its
//! constant ([`FOV`], [`MARGINS`], [`PSF`], [`TORNADO`]), and `check.html` shows its SVG inline.

use std::fmt::Write as _;

use super::colour;
use super::text::{bound, g};
use crate::report::check::CheckReport;
use crate::report::plot::{BarChart, BarSeries, Histogram, LinePlot, Mark, Series, Style};
use crate::run::OutputFile;

/// One plot of the report.
pub struct Plot {
    pub stem: &'static str,
    pub caption: &'static str,
    /// The plot of a report as its SVG and JSON files, under the two names given.
    draw: fn(&CheckReport, &str, &str) -> [OutputFile; 2],
}

impl Plot {
    /// `STEM.svg` and its data `STEM.json`.
    pub fn files(&self, r: &CheckReport) -> [OutputFile; 2] {
        (self.draw)(r, &format!("{}.svg", self.stem), &format!("{}.json", self.stem))
    }
}

/// `check-fov`.
pub const FOV: Plot = Plot {
    stem: "check-fov",
    caption: "FOV_sim against κT: nominal per lens, the Monte Carlo 95 % band, FOV_des and its pass corridor, the rigid array's FOV_fix",
    draw: |r, svg, json| fov_plot(r).files(svg, json),
};

/// `check-margins`.
pub const MARGINS: Plot = Plot {
    stem: "check-margins",
    caption: "Worst margin of every Monte Carlo sample, with the pass line at 0",
    draw: |r, svg, json| margins_plot(r).files(svg, json),
};

/// `check-psf`.
pub const PSF: Plot = Plot {
    stem: "check-psf",
    caption: "PSF of the worst case's limiting lens at its κT: nominal and the worst case",
    draw: |r, svg, json| psf_plot(r).files(svg, json),
};

/// `check-tornado`.
pub const TORNADO: Plot = Plot {
    stem: "check-tornado",
    caption: "Sensitivity: change of the worst margin at the low and high end of each deviation's bound",
    draw: |r, svg, json| tornado_plot(r).files(svg, json),
};

/// The plots, in the order [`plots`] returns them and the report lists them.
pub const PLOTS: [Plot; 4] = [FOV, MARGINS, PSF, TORNADO];

/// Every plot of the report as `NAME.svg` and its data `NAME.json`, in [`PLOTS`] order.
pub fn plots(r: &CheckReport) -> Vec<OutputFile> {
    PLOTS.iter().flat_map(|p| p.files(r)).collect()
}

/// `plot` as a figure of `check.md`: a Markdown image on its own line (inline SVG in the HTML).
pub(super) fn figure(md: &mut String, plot: &Plot) {
    let _ = writeln!(md, "![{}]({}.svg)\n", plot.caption, plot.stem);
}

fn fov_plot(r: &CheckReport) -> LinePlot {
    let d = &r.design;
    let c = &r.criterion;
    let k = &d.kappa_t;
    let scaled = |f: f64| d.fov_des_deg.iter().map(|v| v * f).collect::<Vec<_>>();
    let mut p = LinePlot::new("FOV_sim against κT", "κT", "FOV (deg)");
    for b in &r.tolerance.band {
        p = p.with(
            Series::band(format!("{}, MC 95 % band", b.lens), &b.kappa_t, &b.fov_lo_deg, &b.fov_hi_deg)
                .coloured(lens_colour(r, &b.lens)),
        );
    }
    p = p
        .with(
            Series::new("FOV_des·(1 − gap)", k.clone(), scaled(1.0 - c.gap), Style::Dashed).coloured(colour::CORRIDOR),
        )
        .with(
            Series::new("FOV_des·(1 + overlap)", k.clone(), scaled(1.0 + c.overlap), Style::Dashed)
                .coloured(colour::CORRIDOR),
        )
        .with(Series::new("FOV_des (design)", k.clone(), d.fov_des_deg.clone(), Style::Solid).coloured(colour::DESIGN))
        .with(
            Series::new("FOV_fix (rigid array)", k.clone(), vec![d.fov_fix_deg; k.len()], Style::Dotted)
                .coloured(colour::RIGID),
        );
    for l in &d.lenses {
        p = p.with(
            Series::new(format!("{}, nominal", l.lens), k.clone(), l.fov_sim_deg.clone(), Style::LinePoints)
                .coloured(lens_colour(r, &l.lens)),
        );
    }
    p
}

fn margins_plot(r: &CheckReport) -> Histogram {
    let n = r.tolerance.margins.len();
    Histogram {
        title: format!("Worst margin of {n} Monte Carlo samples"),
        x_label: "worst margin (% of FOV_des)".into(),
        values: r.tolerance.margins.iter().map(|m| 100.0 * m).collect(),
        // About √n bins: enough to show the shape without one sample per bin.
        bins: ((n as f64).sqrt().round() as usize).clamp(8, 40),
        colour: colour::HISTOGRAM.into(),
        marks: vec![Mark { label: "pass line (0)".into(), x: 0.0 }],
    }
}

fn psf_plot(r: &CheckReport) -> LinePlot {
    let p = &r.psf;
    let zero = vec![0.0; p.nominal.len()];
    // The first lens of the pair where the worst case's margin is lowest (tolerance::check).
    LinePlot::new(
        format!("PSF of the limiting lens ({} pair, {} lens) at κT = {}", p.site, p.lens, g(p.kappa_t)),
        "angle from the lens axis (deg)",
        "PSF",
    )
    .with(Series::band("nominal (area)", &p.angle_deg, &zero, &p.nominal).coloured(colour::PSF_NOMINAL))
    .with(Series::new("nominal", p.angle_deg.clone(), p.nominal.clone(), Style::Solid).coloured(colour::PSF_NOMINAL))
    .with(Series::new("worst case", p.angle_deg.clone(), p.worst.clone(), Style::Solid).coloured(colour::PSF_WORST))
}

fn tornado_plot(r: &CheckReport) -> BarChart {
    let s = &r.sensitivity;
    BarChart {
        title: "Sensitivity of the worst margin".into(),
        x_label: "Δ worst margin (% of FOV_des)".into(),
        categories: s.iter().map(|s| format!("{} ({})", s.parameter, bound(s))).collect(),
        series: vec![
            BarSeries {
                label: "low end of bound".into(),
                values: s.iter().map(|s| 100.0 * s.delta_margin_low).collect(),
                colour: colour::TORNADO_LOW.into(),
            },
            BarSeries {
                label: "high end of bound".into(),
                values: s.iter().map(|s| 100.0 * s.delta_margin_high).collect(),
                colour: colour::TORNADO_HIGH.into(),
            },
        ],
    }
}

fn lens_colour(r: &CheckReport, lens: &str) -> &'static str {
    match lens {
        "centre" => colour::CENTRE,
        "edge" => colour::EDGE,
        _ => {
            let others = r.criterion.lenses.iter().filter(|l| *l != "centre" && *l != "edge");
            let i = others.take_while(|l| *l != lens).count();
            colour::OTHER_LENSES[i % colour::OTHER_LENSES.len()]
        }
    }
}
