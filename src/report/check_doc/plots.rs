//! The check's plots, each a [`Plot`]: its file stem, its caption and its drawing (SVG with its JSON
//! data). [`PLOTS`] is their order in the files and on the page; `check.md` names a figure by its
//! constant ([`FOV`], [`PAIRS`], [`MARGINS`], [`PSF`], [`TORNADO`]), and `check.html` shows its SVG inline.

use std::fmt::Write as _;

use super::colour;
use super::text::{bound, g};
use crate::report::check::CheckReport;
use crate::report::plot::{BarChart, BarSeries, Histogram, LinePlot, Mark, Note, Series, Style};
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

/// `check-pairs`.
pub const PAIRS: Plot = Plot {
    stem: "check-pairs",
    caption: "Margin of every boundary along the bend, from the free face to the middle, one curve per κT, with the pass band",
    draw: |r, svg, json| pairs_plot(r).files(svg, json),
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
pub const PLOTS: [Plot; 5] = [FOV, PAIRS, MARGINS, PSF, TORNADO];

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

/// The boundaries' margins (% of FOV_des) against their place along the bend (x: the boundary between
/// columns c and c + 1 at c + 0.5), one curve per κT over the pass band (0 up to the largest margin a
/// boundary can have, `(gap + overlap)/2`).
/// Margins below −30 % (a ghost lobe's, hundreds of % off) are drawn at the axis's floor, and one note
/// there says how many and their range: the scale stays on the pass line's neighbourhood.
fn pairs_plot(r: &CheckReport) -> LinePlot {
    let d = &r.design;
    let c = &r.criterion;
    let mut p = LinePlot::new(
        format!("Every boundary along the bend ({} lenses, half shown: the strip is symmetric)", d.adapting.lenses),
        "boundary between columns c and c + 1, from the free face (c + 0.5)",
        "margin (% of FOV_des)",
    );
    let x: Vec<f64> = {
        let mut x: Vec<f64> = d.pairs.iter().map(|q| q.columns[0] as f64 + 0.5).collect();
        x.sort_by(f64::total_cmp);
        x.dedup();
        x
    };
    if x.is_empty() {
        return p;
    }
    let top = 50.0 * (c.gap + c.overlap);
    let floor = -30.0;
    p = p.with(
        Series::band("pass band (margin ≥ 0)", &x, &vec![0.0; x.len()], &vec![top; x.len()])
            .coloured(colour::PASS_BAND),
    );
    let low = d.pairs.iter().map(|q| 100.0 * q.margin).fold(f64::INFINITY, f64::min);
    let high = d.pairs.iter().map(|q| 100.0 * q.margin).fold(top, f64::max);
    if low < floor {
        p.y_range = Some((floor, high + 0.05 * (high - floor)));
    }
    for &kt in &d.kappa_t {
        let (xs, ys): (Vec<f64>, Vec<f64>) = d
            .pairs
            .iter()
            .filter(|q| q.kappa_t == kt)
            .map(|q| (q.columns[0] as f64 + 0.5, (100.0 * q.margin).max(floor)))
            .unzip();
        p = p.with(Series::new(format!("κT = {}", g(kt)), xs, ys, Style::LinePoints));
    }
    let off: Vec<f64> = d.pairs.iter().map(|q| 100.0 * q.margin).filter(|&m| m < floor).collect();
    if let (Some(lo), Some(hi)) = (off.iter().copied().reduce(f64::min), off.iter().copied().reduce(f64::max)) {
        p.notes.push(Note {
            x: x[0],
            y: floor + 0.04 * (high - floor),
            text: format!("{} margins off the scale ({:.0} … {:.0} %), drawn on the axis", off.len(), hi, lo)
                .replace('-', "−"),
        });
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
