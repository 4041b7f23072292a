//! The mechanics part of the `lensmold trace` report: how the chosen deformation model bends the
//! lens at each κT, next to the closed form (appendix B) and the FEM unit cell, and its plots. It
//! renders [`Bent`]s: `pipeline::trace` runs the models.
//!
//! `mechanics.json` fields (lengths in mm, lens frame of the centre lens: origin on the bent base under
//! the lens axis, z along the outward normal):
//! - `model`, `accuracy` (relative target on R' of the FEM models), `strip_lenses`.
//! - `rows[]`, one per κT: `kappa_t, t_prime_over_t, r_prime_mm` (the model's; the fitted sphere through
//!   the apex for the FEM models), `r_prime_appendix_b_mm` (eq 13), `r_prime_fem_cell_mm` (the FEM unit
//!   cell at the same accuracy), `apex_mm` (`[x, z]`), `profile_mm[]` (`[x, z]`: the deformed y = 0 front
//!   profile at 33 points evenly spaced across the cell in undeformed x).
//!
//! Plots: `section.svg` (the deformed cross-section of the whole strip, the paper's Fig 7 on our
//! numbers), `profiles.svg` (the front profile relative to the apex per κT: the flattening), and
//! `r_prime.svg` (R'(κT), closed form vs FEM). Each ships with its JSON.

use serde::Serialize;

use super::plot::{LinePlot, Series, Style};
use crate::geometry::cell::LensCell;
use crate::mechanics::{DeformedCell, ModelConfig, ModelKind};

/// One κT of the mechanics report.
#[derive(Debug, Clone, Serialize)]
pub struct MechanicsRow {
    pub kappa_t: f64,
    pub t_prime_over_t: f64,
    pub r_prime_mm: f64,
    pub r_prime_appendix_b_mm: f64,
    pub r_prime_fem_cell_mm: f64,
    pub apex_mm: [f64; 2],
    pub profile_mm: Vec<[f64; 2]>,
}

/// The mechanics report and what its section plot needs.
#[derive(Debug, Clone, Serialize)]
pub struct MechanicsReport {
    pub model: String,
    pub accuracy: f64,
    pub strip_lenses: usize,
    pub rows: Vec<MechanicsRow>,
    /// Outlines of the deformed strip per κT (lens frame), for `section.svg`.
    #[serde(skip)]
    sections: Vec<(f64, Vec<[f64; 2]>)>,
}

const PROFILE_POINTS: usize = 32;
const FRONT_SAMPLES_PER_LENS: usize = 12;

/// Closed outline of a `lenses`-wide strip centred on lens `lenses / 2`, in that lens's frame, pushed
/// through `map`: base left to right, right wall, the lens fronts right to left, left wall.
fn strip_outline(cell: &LensCell, lenses: usize, d: &DeformedCell) -> Vec<[f64; 2]> {
    use glam::DVec2;
    let w = cell.pitch();
    let centre = lenses / 2;
    let (x0, x1) = (-(centre as f64) * w - 0.5 * w, (lenses - 1 - centre) as f64 * w + 0.5 * w);
    let front = |x: f64| {
        let k = ((x - x0) / w - 0.5).round().clamp(0.0, lenses as f64 - 1.0);
        cell.front_z(x - (x0 + 0.5 * w + k * w), 0.0)
    };
    let n = lenses * FRONT_SAMPLES_PER_LENS;
    let mut pts = Vec::with_capacity(2 * n + 32);
    for i in 0..=n {
        pts.push(DVec2::new(x0 + (x1 - x0) * i as f64 / n as f64, 0.0));
    }
    for i in 1..=8 {
        pts.push(DVec2::new(x1, front(x1) * i as f64 / 8.0));
    }
    for i in (0..n).rev() {
        let x = x0 + (x1 - x0) * i as f64 / n as f64;
        pts.push(DVec2::new(x, front(x)));
    }
    for i in (0..8).rev() {
        pts.push(DVec2::new(x0, front(x0) * i as f64 / 8.0));
    }
    pts.into_iter().map(|p| d.map.map(p)).map(|q| [q.x, q.y]).collect()
}

/// One κT as the pipeline computed it: the model's deformed cell and the two references beside it.
#[derive(Debug, Clone)]
pub struct Bent {
    pub kappa_t: f64,
    pub deformed: DeformedCell,
    /// R' of the closed form (appendix B, eq 13) at the same curvature.
    pub r_prime_appendix_b: f64,
    /// R' of the FEM unit cell at the model's accuracy.
    pub r_prime_fem_cell: f64,
}

impl MechanicsReport {
    /// The report of `kind` (at `cfg`'s accuracy and strip width) from its deformations, one per κT.
    pub fn new(cell: &LensCell, kind: ModelKind, cfg: &ModelConfig, bent: &[Bent]) -> Self {
        let t = cell.thickness();
        // the analytic and unit-cell fields are periodic, so any model can draw the whole strip
        let lenses = cfg.strip_lenses.max(1);
        let mut rows = Vec::with_capacity(bent.len());
        let mut sections = Vec::new();
        for b in bent {
            let d = &b.deformed;
            let w = cell.pitch();
            let profile = (0..=PROFILE_POINTS)
                .map(|i| {
                    let x = -0.5 * w + w * i as f64 / PROFILE_POINTS as f64;
                    let q = d.map.map(glam::DVec2::new(x, cell.front_z(x, 0.0)));
                    [q.x, q.y]
                })
                .collect();
            sections.push((b.kappa_t, strip_outline(cell, lenses, d)));
            rows.push(MechanicsRow {
                kappa_t: b.kappa_t,
                t_prime_over_t: d.t_prime / t,
                r_prime_mm: d.r_prime,
                r_prime_appendix_b_mm: b.r_prime_appendix_b,
                r_prime_fem_cell_mm: b.r_prime_fem_cell,
                apex_mm: [d.apex.x, d.apex.y],
                profile_mm: profile,
            });
        }
        Self { model: kind.name().to_string(), accuracy: cfg.accuracy, strip_lenses: lenses, rows, sections }
    }

    /// The flat state and the extreme curvatures of the sweep, as outlines of the whole strip.
    pub fn section_plot(&self) -> LinePlot {
        let mut plot = LinePlot::new(
            format!("deformed cross-section, {} lenses ({})", self.strip_lenses, self.model),
            "x (mm, centre-lens frame)",
            "z (mm)",
        );
        let pick = |f: fn(f64, f64) -> bool| {
            self.sections.iter().fold(None::<&(f64, Vec<[f64; 2]>)>, |b, s| match b {
                Some(b) if !f(s.0, b.0) => Some(b),
                _ => Some(s),
            })
        };
        let mut chosen: Vec<&(f64, Vec<[f64; 2]>)> = Vec::new();
        for s in [pick(|a, b| a.abs() < b.abs()), pick(|a, b| a > b), pick(|a, b| a < b)].into_iter().flatten() {
            if !chosen.iter().any(|c| c.0 == s.0) {
                chosen.push(s);
            }
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (kt, pts) in chosen {
            for p in pts {
                for a in 0..2 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            let style = if *kt == 0.0 { Style::Dashed } else { Style::Solid };
            plot = plot.with(Series::new(
                format!("κT = {kt}"),
                pts.iter().map(|p| p[0]).collect(),
                pts.iter().map(|p| p[1]).collect(),
                style,
            ));
        }
        // equal scales on both axes (the plot area is 452 × 364 px): pad the shorter extent
        if lo[0].is_finite() {
            let aspect = 452.0 / 364.0;
            let (cx, cy) = (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]));
            let half_x = (0.5 * (hi[0] - lo[0])).max(0.5 * (hi[1] - lo[1]) * aspect) * 1.04;
            let half_y = half_x / aspect;
            plot.x_range = Some((cx - half_x, cx + half_x));
            plot.y_range = Some((cy - half_y, cy + half_y));
        }
        plot
    }

    /// Front profile relative to the deformed apex, per κT: how the lens flattens or steepens.
    pub fn profiles_plot(&self) -> LinePlot {
        let mut plot =
            LinePlot::new(format!("deformed front profile, centre lens ({})", self.model), "x (mm)", "z − z_apex (mm)");
        for r in &self.rows {
            let style = if r.kappa_t == 0.0 { Style::Dashed } else { Style::Solid };
            plot = plot.with(Series::new(
                format!("κT = {}", r.kappa_t),
                r.profile_mm.iter().map(|p| p[0] - r.apex_mm[0]).collect(),
                r.profile_mm.iter().map(|p| p[1] - r.apex_mm[1]).collect(),
                style,
            ));
        }
        plot
    }

    /// R'(κT): appendix B's closed form against the FEM unit cell (and the model, if another one).
    pub fn r_prime_plot(&self) -> LinePlot {
        let mut rows: Vec<&MechanicsRow> = self.rows.iter().collect();
        rows.sort_by(|a, b| a.kappa_t.total_cmp(&b.kappa_t));
        let col = |f: fn(&MechanicsRow) -> f64| rows.iter().map(|r| f(r)).collect::<Vec<f64>>();
        let kt = col(|r| r.kappa_t);
        let mut plot = LinePlot::new("deformed front radius R'", "κT", "R' (mm)")
            .with(Series::new("appendix B (eq 13)", kt.clone(), col(|r| r.r_prime_appendix_b_mm), Style::LinePoints))
            .with(Series::new(
                "FEM unit cell (fem-cell)",
                kt.clone(),
                col(|r| r.r_prime_fem_cell_mm),
                Style::LinePoints,
            ));
        if self.model == ModelKind::FemStrip.name() {
            plot = plot.with(Series::new("FEM strip, centre lens", kt, col(|r| r.r_prime_mm), Style::LinePoints));
        }
        plot
    }
}
