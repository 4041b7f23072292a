//! The `lensmold bench` report: `speed-accuracy.json` (stable, documented field names), its chart
//! (`speed-accuracy.svg`: error against time, log-log, one panel per family in its own unit, each rung
//! labelled, the reference rungs marked, each family's Pareto front) and its table.
//!
//! JSON fields:
//! - `name` (the spec's), `quick` (the `--quick` ladder: fewer knobs and repeats), `kappa_t` (the
//!   curvature the deformation, front and sampling families are measured at: the spec's largest
//!   `optics.kappa_t`), `level` (the refinement level the front and deformation families trace at),
//!   `timing` (how times were taken: `min_total_s`, `max_repeats`, `min_batch_s`), `wall_s` (the whole
//!   run), `surrogate_bound` (`max_height_error_mm`, `max_normal_error_rad` of the surrogate front at
//!   `kappa_t`, and the same for the fitted sphere alone), `notes[]` (what was skipped and why).
//! - `points[]`, one per rung: `family` (`tessellation`, `deformation`, `front`, `sampling`,
//!   `closed-forms`), `method`, `knob` (the accuracy parameter's value, as text with its name),
//!   `error` (non-negative, in `error_unit`: `mm`, `relative` or `deg`), `reference` (what the error is
//!   measured against), `time_s` (median over `repeats`), `time_min_s`, `time_max_s`, `repeats`, and
//!   `cost` (triangles or rays, when the rung has a count; `null` otherwise); deformation rungs also carry
//!   `fov_error_deg` (the `FOV_sim` their `R'`/`T'` lead to, against the reference mesh's).
//! - `cheapest[]`, one per family: the fastest rung whose `error` is at most `threshold` (1e-3 in its
//!   unit), or `null` fields when none is.

use serde::Serialize;

use super::plot::{write_panels_svg, LinePlot, Note, Series, Style};
use crate::run::OutputFile;

/// The error every family's cheapest rung is picked within (in the family's unit).
pub const THRESHOLD: f64 = 1e-3;

/// The families, in chart and table order.
pub const FAMILIES: [&str; 5] = ["tessellation", "deformation", "front", "sampling", "closed-forms"];

#[derive(Debug, Clone, Serialize)]
pub struct BenchPoint {
    pub family: &'static str,
    pub method: String,
    pub knob: String,
    pub error: f64,
    pub error_unit: &'static str,
    pub reference: String,
    pub time_s: f64,
    pub time_min_s: f64,
    pub time_max_s: f64,
    pub repeats: u32,
    pub cost: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fov_error_deg: Option<f64>,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Timing {
    /// A rung is repeated until its repeats add up to this (s) ...
    pub min_total_s: f64,
    /// ... or this many repeats were made (at least one).
    pub max_repeats: u32,
    /// A fast rung runs in batches of at least this long (s); its time is the batch's per call.
    pub min_batch_s: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct BoundRow {
    pub max_height_error_mm: f64,
    pub max_normal_error_rad: f64,
    pub sphere_max_height_error_mm: f64,
    pub sphere_max_normal_error_rad: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Cheapest {
    pub family: &'static str,
    pub threshold: f64,
    pub method: Option<String>,
    pub knob: Option<String>,
    pub error: Option<f64>,
    pub error_unit: Option<&'static str>,
    pub time_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    pub name: String,
    pub quick: bool,
    pub kappa_t: f64,
    pub level: u32,
    pub timing: Timing,
    pub wall_s: f64,
    pub surrogate_bound: Option<BoundRow>,
    pub notes: Vec<String>,
    pub points: Vec<BenchPoint>,
    pub cheapest: Vec<Cheapest>,
}

impl BenchReport {
    /// Fill `cheapest` from `points`.
    pub fn rank(&mut self) {
        self.cheapest = FAMILIES
            .iter()
            .map(|&family| {
                let best = self
                    .points
                    .iter()
                    .filter(|p| p.family == family && p.error <= THRESHOLD)
                    .min_by(|a, b| a.time_s.total_cmp(&b.time_s));
                Cheapest {
                    family,
                    threshold: THRESHOLD,
                    method: best.map(|p| p.method.clone()),
                    knob: best.map(|p| p.knob.clone()),
                    error: best.map(|p| p.error),
                    error_unit: best.map(|p| p.error_unit),
                    time_s: best.map(|p| p.time_s),
                }
            })
            .collect();
    }

    /// The stdout table: per family each rung, then the cheapest rung inside the threshold.
    pub fn table(&self) -> String {
        let mut s = format!(
            "lensmold bench{}: {} at κT {} (traced at level {}); {:.1} s\n",
            if self.quick { " --quick" } else { "" },
            self.name,
            self.kappa_t,
            self.level,
            self.wall_s
        );
        for &family in &FAMILIES {
            s += &format!(
                "\n{family}\n  {:<52} {:<40} {:>10} {:<8} {:>10} {:>3}\n",
                "method", "knob", "error", "unit", "time_s", "n"
            );
            for p in self.points.iter().filter(|p| p.family == family) {
                s += &format!(
                    "  {:<52} {:<40} {:>10.3e} {:<8} {:>10.3e} {:>3}{}\n",
                    p.method,
                    p.knob,
                    p.error,
                    p.error_unit,
                    p.time_s,
                    p.repeats,
                    p.fov_error_deg.map_or(String::new(), |e| format!("  FOV_sim {e:.2e} deg"))
                );
            }
            if let Some(c) = self.cheapest.iter().find(|c| c.family == family) {
                s += &match (&c.method, &c.knob, c.error, c.error_unit, c.time_s) {
                    (Some(m), Some(k), Some(e), Some(u), Some(t)) => {
                        format!("  cheapest within {:e}: {m} ({k}): {e:.3e} {u} in {t:.3e} s\n", c.threshold)
                    }
                    _ => format!("  cheapest within {:e}: none\n", c.threshold),
                };
            }
        }
        if let Some(b) = &self.surrogate_bound {
            s += &format!(
                "\nsurrogate front bound at κT {}: height {:.2e} mm, normal {:.2e} rad (fitted sphere: {:.2e} mm, {:.2e} rad)\n",
                self.kappa_t,
                b.max_height_error_mm,
                b.max_normal_error_rad,
                b.sphere_max_height_error_mm,
                b.sphere_max_normal_error_rad
            );
        }
        for n in &self.notes {
            s += &format!("note: {n}\n");
        }
        s
    }

    /// Error against time, one log-log panel per family and error unit: each method's rungs as
    /// markers (a colour per method, the legend names it), each marker labelled with its knob, the
    /// family's Pareto front (no rung both faster and more accurate) dashed, and the reference rungs
    /// (error 0 against themselves, which a log axis cannot place) as black markers on the panel's
    /// floor, a quarter of its smallest error, labelled "reference".
    pub fn panels(&self) -> Vec<LinePlot> {
        const COLOURS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"];
        let mut panels = Vec::new();
        // Long names are cut for the panel (the JSON of the report keeps them whole).
        let cut = |s: &str, n: usize| {
            if s.chars().count() <= n {
                s.to_string()
            } else {
                format!("{}…", s.chars().take(n - 1).collect::<String>())
            }
        };
        let mut groups: Vec<(&str, &str)> = Vec::new();
        for &family in &FAMILIES {
            for p in self.points.iter().filter(|p| p.family == family) {
                if !groups.contains(&(family, p.error_unit)) {
                    groups.push((family, p.error_unit));
                }
            }
        }
        for (family, unit) in groups {
            let all: Vec<&BenchPoint> =
                self.points.iter().filter(|p| p.family == family && p.error_unit == unit).collect();
            let mut plot = LinePlot::new(
                cut(&format!("{family} ({unit}) against {}", all[0].reference), 76),
                "time per answer (s)",
                format!("error ({unit})"),
            );
            (plot.log_x, plot.log_y) = (true, true);
            let measured: Vec<&BenchPoint> = all.iter().copied().filter(|p| p.error > 0.0).collect();
            let mut methods: Vec<&str> = Vec::new();
            for p in &measured {
                if !methods.contains(&p.method.as_str()) {
                    methods.push(&p.method);
                }
            }
            for (m, colour) in methods.iter().zip(COLOURS.iter().cycle()) {
                let (x, y): (Vec<f64>, Vec<f64>) =
                    measured.iter().filter(|p| p.method == *m).map(|p| (p.time_s, p.error)).unzip();
                plot = plot.with(Series::new(cut(m, 22), x, y, Style::Points).coloured(colour));
            }
            let front = pareto(&measured);
            if front.len() > 1 {
                let (x, y): (Vec<f64>, Vec<f64>) = front.iter().map(|p| (p.time_s, p.error)).unzip();
                plot = plot.with(Series::new("Pareto front", x, y, Style::Dashed).coloured("#888888"));
            }
            let floor = 0.25 * measured.iter().map(|p| p.error).fold(f64::INFINITY, f64::min);
            let floor = if floor.is_finite() { floor } else { 1.0 };
            let refs: Vec<&BenchPoint> = all.iter().copied().filter(|p| p.error == 0.0).collect();
            if !refs.is_empty() {
                let (x, y): (Vec<f64>, Vec<f64>) = refs.iter().map(|p| (p.time_s, floor)).unzip();
                plot = plot.with(Series::new("reference (error 0)", x, y, Style::Points).coloured("#000000"));
            }
            // Less than a decade of data (one rung, say) still gets a readable axis: a decade around it.
            let span = |v: &mut dyn Iterator<Item = f64>| {
                let (lo, hi) = v.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
                (hi < 10.0 * lo).then_some((lo / 3.0, hi * 3.0))
            };
            plot.x_range = span(&mut all.iter().map(|p| p.time_s));
            plot.y_range = span(&mut measured.iter().map(|p| p.error).chain(refs.iter().map(|_| floor)));
            plot.notes = measured
                .iter()
                .map(|p| Note { x: p.time_s, y: p.error, text: p.knob.clone() })
                .chain(refs.iter().map(|p| Note {
                    x: p.time_s,
                    y: floor,
                    text: cut(&format!("reference: {}", p.method), 40),
                }))
                .collect();
            panels.push(plot);
        }
        panels
    }

    /// `speed-accuracy.svg` (the [`BenchReport::panels`], two to a row) and its data, the panels' JSON.
    pub fn chart_files(&self, svg_name: &str, json_name: &str) -> [OutputFile; 2] {
        let panels = self.panels();
        let mut svg = Vec::new();
        let title = format!("{}: speed against accuracy at κT {}", self.name, self.kappa_t);
        write_panels_svg(&title, &panels, 2, &mut svg).expect("writing into a Vec");
        let mut json = serde_json::to_vec_pretty(&panels).expect("plot data serializes");
        json.push(b'\n');
        [OutputFile::new(svg_name, svg), OutputFile::new(json_name, json)]
    }
}

/// The rungs no other rung beats on both time and error, by increasing time.
pub fn pareto<'a>(points: &[&'a BenchPoint]) -> Vec<&'a BenchPoint> {
    let mut sorted: Vec<&BenchPoint> = points.to_vec();
    sorted.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.error.total_cmp(&b.error)));
    let mut front: Vec<&BenchPoint> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|l| p.error < l.error) {
            front.push(p);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(time_s: f64, error: f64) -> BenchPoint {
        BenchPoint {
            family: "front",
            method: "m".into(),
            knob: "k".into(),
            error,
            error_unit: "deg",
            reference: "r".into(),
            time_s,
            time_min_s: time_s,
            time_max_s: time_s,
            repeats: 1,
            cost: None,
            fov_error_deg: None,
        }
    }

    #[test]
    fn the_pareto_front_keeps_only_undominated_rungs() {
        let p = [point(1.0, 0.1), point(2.0, 0.2), point(3.0, 0.01), point(0.5, 0.5), point(4.0, 0.01)];
        let refs: Vec<&BenchPoint> = p.iter().collect();
        let f: Vec<(f64, f64)> = pareto(&refs).iter().map(|p| (p.time_s, p.error)).collect();
        assert_eq!(f, [(0.5, 0.5), (1.0, 0.1), (3.0, 0.01)]);
    }
}
