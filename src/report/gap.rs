//! The `lensmold trace --study fov-gap` report: `fov-gap.json` and its three plots.
//!
//! JSON fields (angles in degrees from the centre of curvature `o`, lengths in mm):
//! - `spec_name, model, front, rel_tol, fov_energy`; `model_samples, model_tol` (the two-stop model's
//!   accuracy); `kappa_t_grid` (the model curves' κT).
//! - `lenses[]`: `kappa_t, t_prime_mm, r_prime_mm` of the deformation model.
//! - `z_star[]`: `kappa_t, z_mm` — the distance at which the isoplanatic model's FOV equals `FOV_des`
//!   (`null`: none in (2T, 1e5)); `z_design_mm`: that distance at the largest κT, rounded.
//! - `scenes[]`: per `distance_mm` (`null` = infinity) the model along κT: `fov_des_deg,
//!   isoplanatic_deg, paraxial_deg, slit_deg` and the first-order widths `pupil_detector, stop_detector,
//!   pupil_base, stop_base` (deg at infinity, mm of scene arc at a finite distance).
//! - `decomposition[]` (at infinity): `fov_des_deg, fov_max_deg` (lens as built, point detector at the
//!   base), `fov_max_eq14_deg` (the paper's Fig 6 lens), the three model FOVs and the widths in deg.
//! - `traced[]`, `best_traced[]`: `kappa_t, distance_mm, hole_mm, sheet_mm, fov_sim_deg` (from `o`),
//!   `width` (deg, or mm of arc), `est_rel_error, rays, crosstalk_fraction, isoplanatic_deg, fov_des_deg`.
//! - `apertures[]`: `hole_mm, sheet_mm, fov_inf_deg[], fov_zstar_deg[]` (along `kappa_t_grid`),
//!   `rms_increment_inf_deg` (RMS of `FOV(κT) − FOV(0) − FOV_des` at infinity, κT > 0) and
//!   `rms_zstar_deg` (RMS of `FOV(κT) − FOV_des` at `z_design_mm`).

use serde::Serialize;

use super::plot::{LinePlot, Series, Style};
use crate::optics::gap::{GapConfig, GapStudy, TracedPoint};
use crate::optics::stops::Widths;
use crate::optics::FrontModel;

#[derive(Debug, Clone, Serialize)]
pub struct WidthsRow {
    pub pupil_detector: f64,
    pub stop_detector: f64,
    pub pupil_base: f64,
    pub stop_base: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ScenePointRow {
    pub kappa_t: f64,
    pub fov_des_deg: f64,
    pub isoplanatic_deg: f64,
    pub paraxial_deg: f64,
    pub slit_deg: f64,
    #[serde(flatten)]
    pub widths: WidthsRow,
}

#[derive(Debug, Clone, Serialize)]
pub struct SceneRow {
    pub distance_mm: Option<f64>,
    pub points: Vec<ScenePointRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DecompositionRow {
    pub kappa_t: f64,
    pub fov_des_deg: f64,
    pub fov_max_deg: f64,
    pub fov_max_eq14_deg: f64,
    pub isoplanatic_deg: f64,
    pub paraxial_deg: f64,
    pub slit_deg: f64,
    #[serde(flatten)]
    pub widths: WidthsRow,
}

#[derive(Debug, Clone, Serialize)]
pub struct TracedRow {
    pub kappa_t: f64,
    pub distance_mm: Option<f64>,
    pub hole_mm: f64,
    pub sheet_mm: f64,
    pub fov_sim_deg: f64,
    pub width: f64,
    pub est_rel_error: f64,
    pub rays: u64,
    pub crosstalk_fraction: f64,
    pub isoplanatic_deg: f64,
    pub fov_des_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ApertureRow {
    pub hole_mm: f64,
    pub sheet_mm: f64,
    pub fov_inf_deg: Vec<f64>,
    pub fov_zstar_deg: Vec<f64>,
    pub rms_increment_inf_deg: f64,
    pub rms_zstar_deg: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ZStarRow {
    pub kappa_t: f64,
    pub z_mm: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct LensRow {
    pub kappa_t: f64,
    pub t_prime_mm: f64,
    pub r_prime_mm: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct GapReport {
    pub spec_name: String,
    pub model: String,
    #[serde(serialize_with = "super::front_name")]
    pub front: FrontModel,
    pub rel_tol: f64,
    pub fov_energy: f64,
    pub model_samples: usize,
    pub model_tol: f64,
    pub kappa_t_grid: Vec<f64>,
    pub lenses: Vec<LensRow>,
    pub z_star: Vec<ZStarRow>,
    pub z_design_mm: Option<f64>,
    pub scenes: Vec<SceneRow>,
    pub decomposition: Vec<DecompositionRow>,
    pub traced: Vec<TracedRow>,
    pub apertures: Vec<ApertureRow>,
    pub best_traced: Vec<TracedRow>,
}

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

fn widths(w: &Widths, finite: bool) -> WidthsRow {
    let u = |x: f64| if finite { x } else { deg(x) };
    WidthsRow {
        pupil_detector: u(w.pupil_detector),
        stop_detector: u(w.stop_detector),
        pupil_base: u(w.pupil_base),
        stop_base: u(w.stop_base),
    }
}

fn traced(p: &TracedPoint) -> TracedRow {
    TracedRow {
        kappa_t: p.kappa_t,
        distance_mm: p.distance,
        hole_mm: p.hole,
        sheet_mm: p.sheet,
        fov_sim_deg: deg(p.fov_sim),
        width: if p.distance.is_some() { p.width } else { deg(p.width) },
        est_rel_error: p.est_rel_error,
        rays: p.rays,
        crosstalk_fraction: p.crosstalk_fraction,
        isoplanatic_deg: deg(p.isoplanatic),
        fov_des_deg: deg(p.fov_des),
    }
}

fn distance_label(d: Option<f64>) -> String {
    d.map_or("z = ∞".to_string(), |z| format!("z = {z} mm"))
}

impl GapReport {
    /// The study `s` run with the settings `cfg` on the spec `spec_name`.
    pub fn new(spec_name: &str, cfg: &GapConfig, s: &GapStudy) -> Self {
        Self {
            spec_name: spec_name.to_string(),
            model: s.model_name.to_string(),
            front: cfg.front,
            rel_tol: cfg.fov.rel_tol,
            fov_energy: cfg.fov.energy,
            model_samples: cfg.model_samples,
            model_tol: cfg.model_tol,
            kappa_t_grid: cfg.model_kappa_t.clone(),
            lenses: s
                .lenses
                .iter()
                .map(|l| LensRow { kappa_t: l.kappa_t, t_prime_mm: l.t_prime, r_prime_mm: l.r_prime })
                .collect(),
            z_star: s.z_star.iter().map(|&(k, z)| ZStarRow { kappa_t: k, z_mm: z }).collect(),
            z_design_mm: s.z_design,
            scenes: s
                .scenes
                .iter()
                .map(|c| SceneRow {
                    distance_mm: c.distance,
                    points: c
                        .points
                        .iter()
                        .map(|p| ScenePointRow {
                            kappa_t: p.kappa_t,
                            fov_des_deg: deg(p.fov_des),
                            isoplanatic_deg: deg(p.isoplanatic),
                            paraxial_deg: deg(p.paraxial),
                            slit_deg: deg(p.slit),
                            widths: widths(&p.widths, c.distance.is_some()),
                        })
                        .collect(),
                })
                .collect(),
            decomposition: s
                .decomposition
                .iter()
                .map(|d| DecompositionRow {
                    kappa_t: d.kappa_t,
                    fov_des_deg: deg(d.fov_des),
                    fov_max_deg: deg(d.fov_max),
                    fov_max_eq14_deg: deg(d.fov_max_eq14),
                    isoplanatic_deg: deg(d.isoplanatic),
                    paraxial_deg: deg(d.paraxial),
                    slit_deg: deg(d.slit),
                    widths: widths(&d.widths, false),
                })
                .collect(),
            traced: s.traced.iter().map(traced).collect(),
            apertures: s
                .apertures
                .iter()
                .map(|a| ApertureRow {
                    hole_mm: a.hole,
                    sheet_mm: a.sheet,
                    fov_inf_deg: a.fov_inf.iter().map(|&x| deg(x)).collect(),
                    fov_zstar_deg: a.fov_zstar.iter().map(|&x| deg(x)).collect(),
                    rms_increment_inf_deg: deg(a.rms_increment_inf),
                    rms_zstar_deg: a.rms_zstar.is_finite().then(|| deg(a.rms_zstar)),
                })
                .collect(),
            best_traced: s.best_traced.iter().map(traced).collect(),
        }
    }

    /// The study's findings as the text `lensmold trace --study fov-gap` prints.
    pub fn table(&self) -> String {
        let z = |d: Option<f64>| d.map_or("∞".to_string(), |z| format!("{z:.0} mm"));
        let mut s = format!(
            "lensmold trace --study fov-gap: {} (model {}, {} front, FOV_sim at {:.0} % energy to {:.0e})\n",
            self.spec_name,
            self.model,
            self.front.name(),
            100.0 * self.fov_energy,
            self.rel_tol
        );
        s.push_str("1. scene distance — z* where the (isoplanatic) model FOV from o equals FOV_des:\n  ");
        s.push_str(
            &self
                .z_star
                .iter()
                .map(|p| format!("κT {}: {}", p.kappa_t, p.z_mm.map_or("none".into(), |v| format!("{v:.0} mm"))))
                .collect::<Vec<_>>()
                .join(", "),
        );
        s.push_str(
            "\n      κT         z   FOV_sim     model   FOV_des  (angles from o; flat at finite z is 0 by eq 1)\n",
        );
        for t in &self.traced {
            s.push_str(&format!(
                "  {:>6.4}  {:>8}  {:>7.3}°  {:>7.3}°  {:>7.3}°\n",
                t.kappa_t,
                z(t.distance_mm),
                t.fov_sim_deg,
                t.isoplanatic_deg,
                t.fov_des_deg
            ));
        }
        s.push_str("2. at infinity (deg): P_d, S_d = detector defocus and hole widths; FOV_max of the lens as built and of the eq-14 lens\n");
        s.push_str("      κT  FOV_des  FOV_max/2  eq14/2     P_d     S_d    slit  paraxial  isoplan.\n");
        for d in &self.decomposition {
            s.push_str(&format!(
                "  {:>6.4}  {:>7.3}  {:>9.3}  {:>6.3}  {:>6.3}  {:>6.3}  {:>6.3}  {:>8.3}  {:>8.3}\n",
                d.kappa_t,
                d.fov_des_deg,
                0.5 * d.fov_max_deg,
                0.5 * d.fov_max_eq14_deg,
                d.widths.pupil_detector,
                d.widths.stop_detector,
                d.slit_deg,
                d.paraxial_deg,
                d.isoplanatic_deg
            ));
        }
        let best = |f: fn(&ApertureRow) -> f64| {
            self.apertures.iter().filter(|a| f(a).is_finite()).min_by(|a, b| f(a).total_cmp(&f(b)))
        };
        s.push_str("3. aperture scan (model; RMS over κT > 0 of the deviation from FOV_des):\n");
        if let Some(b) = best(|a| a.rms_increment_inf_deg) {
            s.push_str(&format!(
                "  FOV(κT) − FOV(0) at infinity: best hole {} mm, sheet {} mm, RMS {:.3}°",
                b.hole_mm, b.sheet_mm, b.rms_increment_inf_deg
            ));
        }
        if let Some(p) = self.apertures.iter().find(|a| a.hole_mm == 0.5 && a.sheet_mm == 2.0) {
            s.push_str(&format!(" (prototype 0.5 / 2 mm: {:.3}°)\n", p.rms_increment_inf_deg));
        } else {
            s.push('\n');
        }
        if let Some(b) = best(|a| a.rms_zstar_deg.unwrap_or(f64::NAN)) {
            s.push_str(&format!(
                "  FOV(κT) at z = {}: best hole {} mm, sheet {} mm, RMS {:.3}°\n",
                z(self.z_design_mm),
                b.hole_mm,
                b.sheet_mm,
                b.rms_zstar_deg.unwrap_or(f64::NAN)
            ));
        }
        if self.best_traced.len() == 2 {
            let (a, b) = (&self.best_traced[0], &self.best_traced[1]);
            s.push_str(&format!(
                "  traced, best at infinity: FOV_sim {:.3}° → {:.3}° (κT {} → {}), increase {:.3}° vs FOV_des {:.3}° (model {:.3}°)\n",
                a.fov_sim_deg,
                b.fov_sim_deg,
                a.kappa_t,
                b.kappa_t,
                b.fov_sim_deg - a.fov_sim_deg,
                b.fov_des_deg,
                b.isoplanatic_deg - a.isoplanatic_deg
            ));
        }
        s
    }

    /// FOV from `o` against κT at several scene distances: the isoplanatic model (lines) and the traced
    /// `FOV_sim` (points), with `FOV_des`.
    pub fn scene_plot(&self) -> LinePlot {
        let mut p =
            LinePlot::new(format!("FOV from o vs κT by scene distance ({})", self.spec_name), "κT", "FOV from o (deg)");
        let x = self.kappa_t_grid.clone();
        p = p.with(Series::new(
            "FOV_des = wκ",
            x.clone(),
            self.scenes[0].points.iter().map(|q| q.fov_des_deg).collect(),
            Style::Solid,
        ));
        // The distances that were traced (the other model curves are in the JSON).
        let mut order: Vec<&SceneRow> =
            self.scenes.iter().filter(|sc| self.traced.iter().any(|t| t.distance_mm == sc.distance_mm)).collect();
        order.sort_by(|a, b| b.distance_mm.unwrap_or(f64::INFINITY).total_cmp(&a.distance_mm.unwrap_or(f64::INFINITY)));
        for sc in order {
            p = p.with(Series::new(
                format!("model, {}", distance_label(sc.distance_mm)),
                x.clone(),
                sc.points.iter().map(|q| q.isoplanatic_deg).collect(),
                Style::Dashed,
            ));
            let pts: Vec<&TracedRow> = self.traced.iter().filter(|t| t.distance_mm == sc.distance_mm).collect();
            if !pts.is_empty() {
                let (mut tx, mut ty): (Vec<f64>, Vec<f64>) = pts.iter().map(|t| (t.kappa_t, t.fov_sim_deg)).unzip();
                if sc.distance_mm.is_some() {
                    // flat at a finite distance: exactly 0 by eq 1 (not traced)
                    tx.insert(0, 0.0);
                    ty.insert(0, 0.0);
                }
                p = p.with(Series::new(
                    format!("FOV_sim traced, {}", distance_label(sc.distance_mm)),
                    tx,
                    ty,
                    Style::Points,
                ));
            }
        }
        p
    }

    /// At infinity: the closed forms, the three models and the traced `FOV_sim` (and its increment over
    /// the flat value) against `FOV_des`.
    pub fn model_plot(&self) -> LinePlot {
        let d = &self.decomposition;
        let x: Vec<f64> = d.iter().map(|r| r.kappa_t).collect();
        let col = |f: fn(&DecompositionRow) -> f64| d.iter().map(f).collect::<Vec<f64>>();
        let inf: Vec<&TracedRow> = self.traced.iter().filter(|t| t.distance_mm.is_none()).collect();
        let flat = inf.iter().find(|t| t.kappa_t == 0.0).map(|t| t.fov_sim_deg);
        let mut p = LinePlot::new("FOV at infinity: what explains FOV_sim", "κT", "FOV (deg)")
            .with(Series::new("FOV_des = wκ", x.clone(), col(|r| r.fov_des_deg), Style::Solid))
            .with(Series::new("FOV_max/2 (as built)", x.clone(), col(|r| 0.5 * r.fov_max_deg), Style::Dotted))
            .with(Series::new(
                "FOV_max/2 (eq 14 lens, Fig 6)",
                x.clone(),
                col(|r| 0.5 * r.fov_max_eq14_deg),
                Style::Dotted,
            ))
            .with(Series::new("slit model (detector stop)", x.clone(), col(|r| r.slit_deg), Style::Dashed))
            .with(Series::new("paraxial two-stop model", x.clone(), col(|r| r.paraxial_deg), Style::Dashed))
            .with(Series::new("isoplanatic two-stop model", x.clone(), col(|r| r.isoplanatic_deg), Style::Solid))
            .with(Series::new(
                "FOV_sim traced",
                inf.iter().map(|t| t.kappa_t).collect(),
                inf.iter().map(|t| t.fov_sim_deg).collect(),
                Style::Points,
            ));
        if let Some(f0) = flat {
            p = p.with(Series::new(
                "FOV_sim − FOV_sim(0) traced",
                inf.iter().map(|t| t.kappa_t).collect(),
                inf.iter().map(|t| t.fov_sim_deg - f0).collect(),
                Style::Points,
            ));
        }
        p
    }

    /// The aperture scan: RMS deviation of `FOV(κT) − FOV(0)` from `FOV_des` at infinity, against the
    /// hole diameter, one curve per sheet thickness (isoplanatic model).
    pub fn aperture_plot(&self) -> LinePlot {
        let mut p = LinePlot::new(
            "Aperture scan: how far FOV(κT) − FOV(0) is from FOV_des (z = ∞, model)",
            "hole diameter (mm)",
            "RMS deviation (deg)",
        );
        let mut sheets: Vec<f64> = self.apertures.iter().map(|a| a.sheet_mm).collect();
        sheets.sort_by(f64::total_cmp);
        sheets.dedup();
        for s in sheets {
            let rows: Vec<&ApertureRow> = self.apertures.iter().filter(|a| a.sheet_mm == s).collect();
            let label = if s < 0.05 { format!("sheet {s} mm (detector at base)") } else { format!("sheet {s} mm") };
            p = p.with(Series::new(
                label,
                rows.iter().map(|a| a.hole_mm).collect(),
                rows.iter().map(|a| a.rms_increment_inf_deg).collect(),
                Style::LinePoints,
            ));
        }
        p
    }
}
