//! The `lensmold trace` report: the JSON document (stable, documented field names), its plots and its
//! table; and the `--convergence` report ([`ConvergenceReport`], `convergence.json`).
//!
//! JSON fields (angles in degrees, lengths in mm, distances from the lens apex):
//! - `model`: deformation model name; `front`: `exact` or `fitted-sphere`; `scene_distance_mm`
//!   (`null` = infinity); `fov_energy`; `rel_tol` (target relative accuracy of `FOV_sim`); `fresnel`
//!   (detected rays weighted by their Fresnel transmittance, else unit transmission).
//! - `curves[]`, one per κT: `kappa_t, f_des_over_t, f_act_over_t` (appendix B with the spec's R),
//!   `f_act_eq15_over_t` (eq 15, i.e. under eq 14), `fov_des_deg` (signed wκ: negative when concave),
//!   `fov_max_deg, fov_fix_deg,
//!   fov_sim_deg`, `fov_sim_other_deg` (other front model, or null), `t_prime_over_t, r_prime_mm`,
//!   `fov_sim_rays` (rays traced), `fov_sim_level`, `fov_sim_est_rel_error`, `crosstalk_fraction`
//!   (share of the PSF energy that entered through a neighbouring lens), `ring` (neighbours modelled).
//! - `flat`: `paraxial_focus_mm, marginal_focus_mm, corner_focus_mm, lsa_mm,
//!   paraxial_focus_silicone_mm, marginal_focus_silicone_mm, detector_mm`, and `fov_sim_deg`
//!   (what a rigid array keeps).
//! - `psfs[]`: `kappa_t`, `angle_deg[]`, `power[]` (per cell area, see `optics::psf`), the FOV_sim
//!   interval `fov_lo_deg, fov_hi_deg`, and the scan across the bend `cross_angle_deg[], cross_power[]`.

use serde::Serialize;

use super::plot::{LinePlot, Series, Style};
use crate::optics::sweep::Sweep;
use crate::optics::FrontModel;

#[derive(Debug, Clone, Serialize)]
pub struct CurveRow {
    pub kappa_t: f64,
    pub f_des_over_t: f64,
    pub f_act_over_t: f64,
    pub f_act_eq15_over_t: f64,
    pub fov_des_deg: f64,
    pub fov_max_deg: f64,
    pub fov_fix_deg: f64,
    pub fov_sim_deg: f64,
    pub fov_sim_other_deg: Option<f64>,
    pub t_prime_over_t: f64,
    pub r_prime_mm: f64,
    pub fov_sim_rays: u64,
    pub fov_sim_level: u32,
    pub fov_sim_est_rel_error: f64,
    pub crosstalk_fraction: f64,
    pub ring: u32,
    /// The front traced at this κT (chosen under a budget).
    #[serde(serialize_with = "super::front_name")]
    pub front: FrontModel,
    /// Under a budget: the stated error of `fov_sim_deg` against the finest rung, and the choices.
    pub stated_error_deg: Option<f64>,
    pub methods: Vec<MethodRow>,
}

/// One choice of the rung chooser (`optics::ladder`): stage (`front`, `sampling`), rung, its stated
/// error (degrees of `FOV_sim`) and why it was taken.
#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    pub stage: String,
    pub rung: String,
    pub error_deg: f64,
    pub why: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct FlatRow {
    pub paraxial_focus_mm: f64,
    pub marginal_focus_mm: f64,
    pub corner_focus_mm: f64,
    pub lsa_mm: f64,
    pub paraxial_focus_silicone_mm: f64,
    pub marginal_focus_silicone_mm: f64,
    pub detector_mm: f64,
    pub fov_sim_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct PsfRow {
    pub kappa_t: f64,
    /// Along the bend (ψ, deg; or scene arc in mm at a finite distance).
    pub angle_deg: Vec<f64>,
    pub power: Vec<f64>,
    /// The equal-tail FOV_sim interval along the bend.
    pub fov_lo_deg: f64,
    pub fov_hi_deg: f64,
    /// Across the bend (φ at ψ = 0), same units.
    pub cross_angle_deg: Vec<f64>,
    pub cross_power: Vec<f64>,
}

/// A sweep's front as its text and `trace.json` name it: the model's name, or `chosen per κT`.
pub fn front_label(front: Option<FrontModel>) -> &'static str {
    front.map_or("chosen per κT", FrontModel::name)
}

fn front_or_chosen<S: serde::Serializer>(front: &Option<FrontModel>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(front_label(*front))
}

#[derive(Debug, Clone, Serialize)]
pub struct TraceReport {
    pub spec_name: String,
    pub model: String,
    /// The front traced at every κT, or `None` (`"chosen per κT"`): chosen under `fov_budget_deg`.
    #[serde(serialize_with = "front_or_chosen")]
    pub front: Option<FrontModel>,
    /// The accuracy budget (degrees of `FOV_sim`) the rungs were chosen for; `null`: `front` and
    /// `rel_tol` as given.
    pub fov_budget_deg: Option<f64>,
    pub scene_distance_mm: Option<f64>,
    pub fov_energy: f64,
    pub rel_tol: f64,
    pub fresnel: bool,
    pub curves: Vec<CurveRow>,
    pub flat: FlatRow,
    pub psfs: Vec<PsfRow>,
}

impl TraceReport {
    pub fn new(
        spec_name: &str,
        front: FrontModel,
        scene_distance_mm: Option<f64>,
        fov_energy: f64,
        rel_tol: f64,
        fov_budget_deg: Option<f64>,
        s: &Sweep,
    ) -> Self {
        let deg = f64::to_degrees;
        let curves = s
            .curves
            .iter()
            .map(|p| CurveRow {
                kappa_t: p.kappa_t,
                f_des_over_t: p.f_des_over_t,
                f_act_over_t: p.f_act_over_t,
                f_act_eq15_over_t: p.f_act_eq15_over_t,
                fov_des_deg: deg(p.fov_des),
                fov_max_deg: deg(p.fov_max),
                fov_fix_deg: deg(p.fov_fix),
                fov_sim_deg: deg(p.sim.angle),
                fov_sim_other_deg: p.sim_other.as_ref().map(|o| deg(o.angle)),
                t_prime_over_t: p.t_prime_over_t,
                r_prime_mm: p.r_prime,
                fov_sim_rays: p.sim.rays_total,
                fov_sim_level: p.sim.level,
                fov_sim_est_rel_error: p.sim.est_rel_error,
                crosstalk_fraction: p.sim.psf.crosstalk_fraction(),
                ring: p.ring,
                front: p.front,
                stated_error_deg: p.stated_error_deg,
                methods: p
                    .methods
                    .iter()
                    .map(|m| MethodRow {
                        stage: m.stage.to_string(),
                        rung: m.rung.clone(),
                        error_deg: m.error_deg,
                        why: m.why.clone(),
                    })
                    .collect(),
            })
            .collect();
        let f = &s.flat;
        let psfs = s
            .curves
            .iter()
            .map(|p| {
                let u = |c: f64| if scene_distance_mm.is_some() { c } else { deg(c) };
                PsfRow {
                    kappa_t: p.kappa_t,
                    angle_deg: p.sim.psf.coords.iter().map(|&c| u(c)).collect(),
                    power: p.sim.psf.power.clone(),
                    fov_lo_deg: u(p.sim.lo),
                    fov_hi_deg: u(p.sim.hi),
                    cross_angle_deg: p.psf_cross.coords.iter().map(|&c| u(c)).collect(),
                    cross_power: p.psf_cross.power.clone(),
                }
            })
            .collect();
        Self {
            spec_name: spec_name.to_string(),
            model: s.model.to_string(),
            front: if fov_budget_deg.is_some() { None } else { Some(front) },
            fov_budget_deg,
            scene_distance_mm,
            fov_energy,
            rel_tol,
            fresnel: s.fresnel,
            curves,
            flat: FlatRow {
                paraxial_focus_mm: f.paraxial_focus_mm,
                marginal_focus_mm: f.marginal_focus_mm,
                corner_focus_mm: f.corner_focus_mm,
                lsa_mm: f.lsa_mm,
                paraxial_focus_silicone_mm: f.paraxial_focus_silicone_mm,
                marginal_focus_silicone_mm: f.marginal_focus_silicone_mm,
                detector_mm: f.detector_mm,
                fov_sim_deg: deg(s.fov_fix_sim),
            },
            psfs,
        }
    }

    /// The table `lensmold trace` prints: one row per κT, then the flat-lens focus figures.
    pub fn table(&self) -> String {
        let accuracy = match self.fov_budget_deg {
            Some(b) => format!("budget {b}° of FOV_sim"),
            None => format!("target {:.0e} relative", self.rel_tol),
        };
        let mut s = format!(
            "lensmold trace: {} (model {}, {} front, FOV at {:.0} % energy, {accuracy})\n",
            self.spec_name,
            self.model,
            front_label(self.front),
            100.0 * self.fov_energy,
        );
        s.push_str(
            "    κT  f_des/T  f_act/T  FOV_des  FOV_max  FOV_fix  FOV_sim    T'/T     R'/mm   rays      xtalk\n",
        );
        for c in &self.curves {
            s.push_str(&format!(
                "{:>6.4}  {:>7.4}  {:>7.4}  {:>6.3}°  {:>6.3}°  {:>6.3}°  {:>6.3}°  {:>7.5}  {:>7.4}  {:>9}  {:>8.1e}\n",
                c.kappa_t,
                c.f_des_over_t,
                c.f_act_over_t,
                c.fov_des_deg,
                c.fov_max_deg,
                c.fov_fix_deg,
                c.fov_sim_deg,
                c.t_prime_over_t,
                c.r_prime_mm,
                c.fov_sim_rays,
                c.crosstalk_fraction
            ));
        }
        if let Some(b) = self.fov_budget_deg {
            s.push_str(&format!(
                "methods chosen within {b}° (stated error against exact front and converged sampling):\n"
            ));
            for c in &self.curves {
                let m: Vec<String> =
                    c.methods.iter().map(|m| format!("{} {} ({:.4}°)", m.stage, m.rung, m.error_deg)).collect();
                s.push_str(&format!(
                    "{:>6.4}  {:.4}°  {}\n",
                    c.kappa_t,
                    c.stated_error_deg.unwrap_or(f64::NAN),
                    m.join(", ")
                ));
            }
        }
        let f = &self.flat;
        s.push_str(&format!(
            "flat lens (mm from apex): paraxial focus {:.4}, marginal (h = w/2) {:.4}, corner {:.4}, LSA {:.4}; \
             detector at {:.4}; rigid-array FOV_sim {:.3}°\n",
            f.paraxial_focus_mm, f.marginal_focus_mm, f.corner_focus_mm, f.lsa_mm, f.detector_mm, f.fov_sim_deg
        ));
        s
    }

    /// The paper's Figs 6 and 9 on our numbers: FOV_des, FOV_max, FOV_fix (closed form and traced
    /// rigid lens) and FOV_sim against κT.
    pub fn fov_plot(&self) -> LinePlot {
        // Drawn in ascending κT whatever order the user asked for.
        let mut rows: Vec<&CurveRow> = self.curves.iter().collect();
        rows.sort_by(|a, b| a.kappa_t.total_cmp(&b.kappa_t));
        let x: Vec<f64> = rows.iter().map(|c| c.kappa_t).collect();
        let col = |f: fn(&CurveRow) -> f64| rows.iter().map(|c| f(c)).collect::<Vec<f64>>();
        let mut p = LinePlot::new(
            format!("Field of view vs curvature ({}, {} front)", self.spec_name, front_label(self.front)),
            "κT",
            "FOV (deg)",
        )
        // Concave sheets (κ < 0) see their segments in reverse order; the width to cover is |wκ|.
        .with(Series::new("|FOV_des| = w|κ|", x.clone(), col(|c| c.fov_des_deg.abs()), Style::Solid))
        .with(Series::new("FOV_max (limiting rays)", x.clone(), col(|c| c.fov_max_deg), Style::Dotted))
        .with(Series::new("FOV_sim (traced, 85 %)", x.clone(), col(|c| c.fov_sim_deg), Style::LinePoints))
        .with(Series::new("FOV_fix (rigid, closed)", x.clone(), col(|c| c.fov_fix_deg), Style::Dashed))
        .with(Series::new(
            "FOV_fix (rigid, traced)",
            x.clone(),
            vec![self.flat.fov_sim_deg; x.len()],
            Style::Dashed,
        ));
        if self.curves.iter().any(|c| c.fov_sim_other_deg.is_some()) {
            let other = if self.front == Some(FrontModel::Exact) { "fitted sphere" } else { "exact front" };
            p = p.with(Series::new(
                format!("FOV_sim ({other})"),
                x.clone(),
                rows.iter().map(|c| c.fov_sim_other_deg.unwrap_or(c.fov_sim_deg)).collect(),
                Style::Points,
            ));
        }
        p
    }

    /// The paper's Fig 8: the object-side PSF of the centre lens per κT, each normalized to its peak.
    pub fn psf_plot(&self) -> LinePlot {
        let xl = if self.scene_distance_mm.is_some() { "scene arc s (mm)" } else { "scene angle ψ from o (deg)" };
        let mut p = LinePlot::new("Object-side PSF of the centre lens (peak-normalized)", xl, "relative power");
        // Frame the main lobes (cross-talk ghosts far out, if any, are in the JSON and in the energy).
        let half = self.psfs.iter().map(|r| r.fov_lo_deg.abs().max(r.fov_hi_deg.abs())).fold(0.0, f64::max) * 1.8;
        if half > 0.0 {
            p.x_range = Some((-half, half));
        }
        for r in &self.psfs {
            let peak = r.power.iter().cloned().fold(0.0, f64::max);
            let y = r.power.iter().map(|v| if peak > 0.0 { v / peak } else { 0.0 }).collect();
            p = p.with(Series::new(format!("κT = {}", r.kappa_t), r.angle_deg.clone(), y, Style::Solid));
        }
        p
    }

    /// The PSF across the bend per κT (peak-normalized), on the same scale as [`Self::psf_plot`].
    pub fn psf_cross_plot(&self) -> LinePlot {
        let mut p = self.psf_plot();
        p.title = "Object-side PSF across the bend (φ at ψ = 0, peak-normalized)".into();
        p.x_label = if self.scene_distance_mm.is_some() {
            "scene offset across (mm)".into()
        } else {
            "scene angle φ across the bend (deg)".into()
        };
        p.series.clear();
        for r in &self.psfs {
            let peak = r.cross_power.iter().cloned().fold(0.0, f64::max);
            let y = r.cross_power.iter().map(|v| if peak > 0.0 { v / peak } else { 0.0 }).collect();
            p = p.with(Series::new(format!("κT = {}", r.kappa_t), r.cross_angle_deg.clone(), y, Style::Solid));
        }
        p
    }
}

/// `convergence.json` (`lensmold trace --convergence`): per κT, `FOV_sim` at fixed sampling levels
/// against a reference two levels finer. Fields are in alphabetical order, the order the document has
/// always had (it used to be written from a `serde_json::Value`, whose maps sort their keys).
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceReport {
    pub curves: Vec<ConvergenceCurve>,
    #[serde(serialize_with = "super::front_name")]
    pub front: FrontModel,
    /// Target relative accuracy of `FOV_sim`.
    pub target: f64,
    /// Level of the reference (not in the JSON: the table names it).
    #[serde(skip)]
    pub reference_level: u32,
}

#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceCurve {
    pub kappa_t: f64,
    pub levels: Vec<ConvergenceLevel>,
    /// Rays of the first level within the target; `null` if none is.
    pub rays_for_target: Option<u64>,
    pub reference_deg: f64,
    pub reference_rays: u64,
}

/// One level: its `FOV_sim`, the rays of the level alone and its error against the reference.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceLevel {
    pub fov_sim_deg: f64,
    pub level: u32,
    pub rays: u64,
    pub rel_error: f64,
}

impl ConvergenceReport {
    /// The table `lensmold trace --convergence` prints.
    pub fn table(&self) -> String {
        let mut s = format!(
            "FOV_sim convergence ({} front, target {:.0e}; reference = level {})\n",
            self.front.name(),
            self.target,
            self.reference_level
        );
        for c in &self.curves {
            s.push_str(&format!(
                "κT {}: reference {:.6}° from {} rays\n",
                c.kappa_t, c.reference_deg, c.reference_rays
            ));
            for l in &c.levels {
                s.push_str(&format!(
                    "  level {}  rays {:>11}  FOV_sim {:.6}°  rel. error {:.2e}\n",
                    l.level, l.rays, l.fov_sim_deg, l.rel_error
                ));
            }
            s.push_str(&match c.rays_for_target {
                Some(r) => format!("  first level within {:.0e}: {r} rays\n", self.target),
                None => format!("  no level within {:.0e}\n", self.target),
            });
        }
        s
    }

    /// Relative error against ray count per κT (log scale), with the target.
    pub fn plot(&self) -> LinePlot {
        let mut plot =
            LinePlot::new("FOV_sim convergence with ray count", "rays (level alone)", "relative error vs reference");
        // Log-log: the rays grow ~2.8x per level over three decades, the error falls as a power of them.
        plot.log_y = true;
        plot.log_x = true;
        for c in &self.curves {
            plot = plot.with(Series::new(
                format!("κT = {}", c.kappa_t),
                c.levels.iter().map(|l| l.rays as f64).collect(),
                c.levels.iter().map(|l| l.rel_error).collect(),
                Style::LinePoints,
            ));
        }
        let xs: Vec<f64> = plot.series.iter().flat_map(|s| s.x.clone()).collect();
        let (lo, hi) = (xs.iter().cloned().fold(f64::INFINITY, f64::min), xs.iter().cloned().fold(0.0, f64::max));
        plot.with(Series::new("target", vec![lo, hi], vec![self.target, self.target], Style::Dashed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_convergence_plot_is_log_log_with_decade_labels() {
        let levels = (0..6u32)
            .map(|l| ConvergenceLevel {
                fov_sim_deg: 3.0,
                level: l,
                rays: (2e6 * 2.83f64.powi(l as i32)) as u64,
                rel_error: 1e-2 / 2.83f64.powi(l as i32),
            })
            .collect();
        let curve =
            ConvergenceCurve { kappa_t: 0.085, levels, rays_for_target: None, reference_deg: 3.0, reference_rays: 1 };
        let r = ConvergenceReport { curves: vec![curve], front: FrontModel::Exact, target: 1e-3, reference_level: 7 };
        let [svg, _] = r.plot().files("c.svg", "c.json");
        let svg = String::from_utf8(svg.bytes).unwrap();
        for label in [">1e7<", ">2e7<", ">1e-4<", ">1e-3<", ">0.01<"] {
            assert!(svg.contains(label), "no {label} in\n{svg}");
        }
        assert!(!svg.contains(">1e-2.5<") && !svg.contains(">1e6.5<"), "{svg}");
    }
}
