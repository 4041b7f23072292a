//! The `FOV_sim` vs `FOV_des` study behind `lensmold trace --study fov-gap`: where the traced field of
//! view of the centre lens departs from the paper's `FOV_des = wκ`, and how much of it each cause
//! explains. Plain data; [`crate::report::gap`] renders it.
//!
//! Three questions, each answered with traced `FOV_sim` (the quantity `lensmold trace` reports) next
//! to the two-stop model of [`super::stops`] on a dense κT grid:
//! 1. *Scene distance.* Eq 1 measures the FOV from the centre of curvature `o`; at a finite distance
//!    `z` every width scales with `κ/(1 + zκ)` and vanishes when flat, at infinity it does not. For each
//!    κT the model gives `z*`, the distance at which the model's FOV equals `FOV_des`; it is traced there
//!    and at a few other distances.
//! 2. *Defocus and aberration.* At infinity: the model's first-order widths (detector defocus term
//!    `P_d`, hole term `S_d`), the slit model, the paraxial and the isoplanatic (spherically aberrated)
//!    models, `FOV_max` of the lens as built and of the paper's eq 14 lens, and `FOV_max/2` (the paper's
//!    "aperture that limits FOV_max by 50 %").
//! 3. *Aperture.* The isoplanatic model over hole diameters × sheet thicknesses (a sheet of 0.01 mm is
//!    the detector at the base), scored by how closely `FOV(κT) − FOV(0)` at infinity, and `FOV(κT)` at
//!    the prototype's `z*`, follow `FOV_des`; the best configuration at infinity is traced.

use crate::geometry::cell::LensCell;
use crate::mechanics::analytic::t_prime;
use crate::mechanics::{check_kappa_t, DeformationModel};

use super::closed;
use super::psf::{fov_sim, FovOptions, Scene};
use super::stops::{Rays, StopModel, Widths};
use super::sweep::{system_at, SweepConfig};
use super::trace::{Aperture, FrontModel};
use super::OpticsError;

/// Study settings. [`GapConfig::new`] holds the defaults, chosen to run in about two minutes.
#[derive(Debug, Clone)]
pub struct GapConfig {
    pub cell: LensCell,
    pub eta: f64,
    pub aperture: Aperture,
    pub front: FrontModel,
    /// Tracer settings (`scene` is ignored: the study sets it per point).
    pub fov: FovOptions,
    /// κT traced at infinity and (κT > 0) at every traced finite distance.
    pub traced_kappa_t: Vec<f64>,
    /// Finite distances traced besides `z*` (mm from the base).
    pub traced_distances: Vec<f64>,
    /// κT grid of the model curves.
    pub model_kappa_t: Vec<f64>,
    /// Finite distances of the model curves (mm).
    pub model_distances: Vec<f64>,
    /// Aperture scan (model): hole diameters and sheet thicknesses (mm).
    pub holes: Vec<f64>,
    pub sheets: Vec<f64>,
    /// Model accuracy: PSF samples over the support and the pupil-integral tolerance.
    pub model_samples: usize,
    pub model_tol: f64,
    /// Trace the best aperture of the scan (flat and at the largest κT of the model grid).
    pub trace_best: bool,
}

/// Default traced κT of the study.
pub const STUDY_KAPPA_T: [f64; 3] = [0.0, 0.05, 0.085];
/// Default relative accuracy of the study's `FOV_sim` (the sweep's default is 1e-3).
pub const STUDY_REL_TOL: f64 = 3e-3;
/// Default front of the study (10x faster than the exact front; ~1 % different at κT = 0.085).
pub const STUDY_FRONT: FrontModel = FrontModel::FittedSphere;

impl GapConfig {
    /// The defaults around one lens, aperture and tracer setting.
    pub fn new(cell: LensCell, eta: f64, aperture: Aperture, front: FrontModel, fov: FovOptions) -> Self {
        Self {
            cell,
            eta,
            aperture,
            front,
            fov,
            traced_kappa_t: STUDY_KAPPA_T.to_vec(),
            traced_distances: vec![200.0, 1000.0],
            model_kappa_t: (0..=10).map(|i| (85 * i) as f64 / 10000.0).collect(),
            model_distances: vec![50.0, 100.0, 200.0, 500.0, 1000.0],
            holes: vec![0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
            sheets: vec![0.01, 0.5, 1.0, 2.0, 3.0, 4.0],
            model_samples: 401,
            model_tol: 1e-5,
            trace_best: true,
        }
    }
}

/// The bent lens at one κT, from the deformation model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lens {
    pub kappa_t: f64,
    pub t_prime: f64,
    pub r_prime: f64,
}

/// Model values at one κT and scene (angles from `o`, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelPoint {
    pub kappa_t: f64,
    pub fov_des: f64,
    pub isoplanatic: f64,
    pub paraxial: f64,
    pub slit: f64,
    /// First-order widths in scene coordinates (rad at infinity, mm of arc at a finite distance).
    pub widths: Widths,
}

/// The model along κT at one scene distance (`None` = infinity).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneCurve {
    pub distance: Option<f64>,
    pub points: Vec<ModelPoint>,
}

/// One traced `FOV_sim` with the model next to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TracedPoint {
    pub kappa_t: f64,
    pub distance: Option<f64>,
    pub hole: f64,
    pub sheet: f64,
    /// `FOV_sim` as an angle from `o` (rad): eq 1 at a finite distance.
    pub fov_sim: f64,
    /// Width in scene coordinates (rad, or mm of arc).
    pub width: f64,
    pub est_rel_error: f64,
    pub rays: u64,
    pub crosstalk_fraction: f64,
    /// The isoplanatic model's angle for the same point.
    pub isoplanatic: f64,
    pub fov_des: f64,
}

/// The comparison at infinity along κT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposition {
    pub kappa_t: f64,
    pub fov_des: f64,
    /// `FOV_max` of the lens as built (point detector at the base, actual `R'`).
    pub fov_max: f64,
    /// `FOV_max` of the paper's Fig 6 lens: eq 14's `R = T(η − 1)/η`, eq 15's `f_act`, eq 7's `T'`.
    pub fov_max_eq14: f64,
    pub isoplanatic: f64,
    pub paraxial: f64,
    pub slit: f64,
    pub widths: Widths,
}

/// One aperture of the scan, scored with the isoplanatic model.
#[derive(Debug, Clone, PartialEq)]
pub struct ApertureScore {
    pub hole: f64,
    pub sheet: f64,
    /// Model FOV at infinity along [`GapConfig::model_kappa_t`] (rad).
    pub fov_inf: Vec<f64>,
    /// Model FOV from `o` at the prototype's `z*` (rad).
    pub fov_zstar: Vec<f64>,
    /// RMS over κT > 0 of `FOV(κT) − FOV(0) − FOV_des` at infinity (rad).
    pub rms_increment_inf: f64,
    /// RMS over κT > 0 of `FOV(κT) − FOV_des` at `z*` (rad).
    pub rms_zstar: f64,
}

/// Everything the study found.
#[derive(Debug, Clone, PartialEq)]
pub struct GapStudy {
    pub model_name: &'static str,
    pub lenses: Vec<Lens>,
    /// `z*` per κT > 0 of the model grid (mm), `None` if the model FOV stays above or below `FOV_des`
    /// over `(2T, 10⁵ mm)`.
    pub z_star: Vec<(f64, Option<f64>)>,
    /// `z*` at the largest κT of the grid, the distance the aperture scan and the trace use.
    pub z_design: Option<f64>,
    pub scenes: Vec<SceneCurve>,
    pub decomposition: Vec<Decomposition>,
    pub traced: Vec<TracedPoint>,
    pub apertures: Vec<ApertureScore>,
    /// The best aperture at infinity (smallest `rms_increment_inf`), traced.
    pub best_traced: Vec<TracedPoint>,
}

/// Run the study (a couple of minutes at the defaults; the tracer is the cost). `progress` is told
/// each stage as it starts (for a progress display; no IO here).
pub fn study(
    cfg: &GapConfig,
    model: &dyn DeformationModel,
    mut progress: impl FnMut(&str),
) -> Result<GapStudy, OpticsError> {
    let s = Study::new(cfg, model)?;
    progress("distance z* where the model FOV equals FOV_des");
    let z_star = s.z_star()?;
    let z_design = z_star.last().and_then(|p| p.1).map(|z| z.round());
    progress("two-stop model along κT");
    let scenes = s.scene_curves(z_design)?;
    progress("closed forms and model at infinity");
    let decomposition = s.decomposition(&scenes[0])?;
    let traced = s.traced(z_design, &mut progress)?;
    progress("aperture scan (model)");
    let apertures = s.aperture_scan(z_design)?;
    let best_traced = s.trace_best(&apertures, &mut progress)?;
    Ok(GapStudy {
        model_name: model.name(),
        lenses: s.lenses,
        z_star,
        z_design,
        scenes,
        decomposition,
        traced,
        apertures,
        best_traced,
    })
}

/// The most points [`study`] traces for `cfg`, what its time goes into: every κT at infinity, the
/// bent ones at `z*` and at each traced distance, the best aperture flat and bent (fewer when the
/// model finds no `z*` or no aperture of the scan fits the pitch).
pub fn traced_points(cfg: &GapConfig) -> u64 {
    let bent = cfg.traced_kappa_t.iter().filter(|&&kt| kt != 0.0).count();
    let best = if cfg.trace_best { 2 } else { 0 };
    (cfg.traced_kappa_t.len() + bent * (1 + cfg.traced_distances.len()) + best) as u64
}

/// The most messages [`study`] sends `progress` for `cfg`, the step count of a progress display: the
/// z* scan, the two-stop model, the closed forms, the aperture scan and each traced point.
pub fn study_steps(cfg: &GapConfig) -> u64 {
    4 + traced_points(cfg)
}

/// What every stage of the study shares: the settings, the model and the bent lens at every κT of
/// the study (the model grid and the traced values), computed once.
struct Study<'a> {
    cfg: &'a GapConfig,
    model: &'a dyn DeformationModel,
    lenses: Vec<Lens>,
    /// Lens thickness `T` and pitch `w` (mm).
    t: f64,
    w: f64,
}

impl<'a> Study<'a> {
    fn new(cfg: &'a GapConfig, model: &'a dyn DeformationModel) -> Result<Self, OpticsError> {
        let t = cfg.cell.thickness();
        let mut all_kt: Vec<f64> = cfg.model_kappa_t.iter().chain(&cfg.traced_kappa_t).cloned().collect();
        all_kt.sort_by(f64::total_cmp);
        all_kt.dedup();
        let lenses = all_kt
            .iter()
            .map(|&kt| {
                check_kappa_t(kt)?;
                let d = model.deform(&cfg.cell, kt / t)?;
                Ok(Lens { kappa_t: kt, t_prime: d.t_prime, r_prime: d.r_prime })
            })
            .collect::<Result<_, OpticsError>>()?;
        Ok(Self { cfg, model, lenses, t, w: cfg.cell.pitch() })
    }

    fn lens(&self, kt: f64) -> Lens {
        *self.lenses.iter().find(|l| l.kappa_t == kt).expect("every κT has its lens")
    }

    fn stop(&self, l: Lens, ap: &Aperture, rays: Rays) -> Result<StopModel, OpticsError> {
        StopModel::new(self.w, self.cfg.eta, ap, l.kappa_t / self.t, l.t_prime, l.r_prime, rays)
    }

    /// The model's `FOV_sim` counterpart (angle from `o`, rad).
    fn model_fov(&self, m: &StopModel, scene: Scene, samples: usize) -> Result<f64, OpticsError> {
        m.fov(scene, self.cfg.fov.energy, samples, self.cfg.model_tol).map(|f| f.angle)
    }

    fn fov_des(&self, kt: f64) -> f64 {
        closed::fov_des(self.w, kt / self.t)
    }

    /// Question 1, the scene-distance scan: `z*` per κT > 0 of the model grid. The model FOV from `o`
    /// grows with z (from below FOV_des near the lens to the plane-wave value): bisection in log z on
    /// the isoplanatic model.
    fn z_star(&self) -> Result<Vec<(f64, Option<f64>)>, OpticsError> {
        let cfg = self.cfg;
        let z_lo = 2.0 * self.t * 1.0001;
        let z_hi = 1e5;
        let mut z_star = Vec::new();
        for &kt in cfg.model_kappa_t.iter().filter(|&&k| k > 0.0) {
            let iso = self.stop(self.lens(kt), &cfg.aperture, Rays::Isoplanatic)?;
            let des = self.fov_des(kt);
            let g = |z: f64| -> Result<f64, OpticsError> { Ok(self.model_fov(&iso, Scene::Finite(z), 201)? - des) };
            let (g_lo, g_hi) = (g(z_lo)?, g(z_hi)?);
            let found = if (g_lo <= 0.0) == (g_hi <= 0.0) {
                None
            } else {
                let (mut a, mut b) = (z_lo.ln(), z_hi.ln());
                for _ in 0..24 {
                    let m = 0.5 * (a + b);
                    if (g(m.exp())? <= 0.0) == (g_lo <= 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                Some((0.5 * (a + b)).exp())
            };
            z_star.push((kt, found));
        }
        Ok(z_star)
    }

    /// The two-stop model along the κT grid at infinity (first), every model distance and `z_design`.
    fn scene_curves(&self, z_design: Option<f64>) -> Result<Vec<SceneCurve>, OpticsError> {
        let cfg = self.cfg;
        let mut distances: Vec<Option<f64>> =
            std::iter::once(None).chain(cfg.model_distances.iter().map(|&z| Some(z))).collect();
        if let Some(z) = z_design {
            if !distances.contains(&Some(z)) {
                distances.push(Some(z));
            }
        }
        let mut scenes = Vec::new();
        for &distance in &distances {
            let scene = distance.map_or(Scene::Infinite, Scene::Finite);
            let mut points = Vec::new();
            for &kt in &cfg.model_kappa_t {
                let l = self.lens(kt);
                let iso = self.stop(l, &cfg.aperture, Rays::Isoplanatic)?;
                let par = self.stop(l, &cfg.aperture, Rays::Paraxial)?;
                points.push(ModelPoint {
                    kappa_t: kt,
                    fov_des: self.fov_des(kt),
                    isoplanatic: self.model_fov(&iso, scene, cfg.model_samples)?,
                    paraxial: self.model_fov(&par, scene, cfg.model_samples)?,
                    slit: par.slit_fov(scene, cfg.fov.energy),
                    widths: par.widths(scene),
                });
            }
            scenes.push(SceneCurve { distance, points });
        }
        Ok(scenes)
    }

    /// Question 2, the decomposition at infinity (`inf`, the model curve there): the closed forms of
    /// the lens as built and of the paper's eq 14 lens next to the model's widths.
    fn decomposition(&self, inf: &SceneCurve) -> Result<Vec<Decomposition>, OpticsError> {
        let (t, w, eta) = (self.t, self.w, self.cfg.eta);
        let r14 = closed::eq14_radius(eta, t);
        let (a, b14) = (0.5 * w, r14 - (r14 * r14 - 0.25 * w * w).sqrt());
        inf.points
            .iter()
            .map(|p| {
                let l = self.lens(p.kappa_t);
                let kappa = p.kappa_t / t;
                // The eq 14 lens bends as eq 7 says, whatever the model says of the lens as built.
                let t7 = t_prime(t, kappa);
                let f14 = closed::f_act_over_t_eq15(p.kappa_t, a, b14)? * t;
                Ok(Decomposition {
                    kappa_t: p.kappa_t,
                    fov_des: p.fov_des,
                    fov_max: closed::fov_max(eta, w, kappa, l.t_prime, l.r_prime),
                    fov_max_eq14: closed::limiting_ray_fov(eta, a * (1.0 + kappa * t7), t7, f14),
                    isoplanatic: p.isoplanatic,
                    paraxial: p.paraxial,
                    slit: p.slit,
                    widths: p.widths,
                })
            })
            .collect()
    }

    /// `FOV_sim` traced at one κT and scene through the aperture `ap`, with the model beside it.
    fn trace_point(&self, ap: Aperture, kt: f64, distance: Option<f64>) -> Result<TracedPoint, OpticsError> {
        let cfg = self.cfg;
        let sweep = SweepConfig {
            cell: cfg.cell,
            eta: cfg.eta,
            aperture: ap,
            kappa_t: Vec::new(),
            front: cfg.front,
            fov: cfg.fov,
            compare_fronts: false,
            // The two-stop model is geometric: compare like with like.
            fresnel: false,
            budget_deg: None,
        };
        let scene = distance.map_or(Scene::Infinite, Scene::Finite);
        let sys = system_at(&sweep, self.model, kt, cfg.front)?;
        let sim = fov_sim(&sys, &FovOptions { scene, ..cfg.fov })?;
        let iso = self.stop(self.lens(kt), &ap, Rays::Isoplanatic)?;
        Ok(TracedPoint {
            kappa_t: kt,
            distance,
            hole: ap.hole_diameter(),
            sheet: ap.sheet_thickness(),
            fov_sim: sim.angle,
            width: sim.width,
            est_rel_error: sim.est_rel_error,
            rays: sim.rays_total,
            crosstalk_fraction: sim.psf.crosstalk_fraction(),
            isoplanatic: self.model_fov(&iso, scene, cfg.model_samples)?,
            fov_des: self.fov_des(kt),
        })
    }

    /// The traced points of questions 1 and 2: every κT at infinity, κT > 0 at `z_design` and at the
    /// other traced distances.
    fn traced(&self, z_design: Option<f64>, progress: &mut impl FnMut(&str)) -> Result<Vec<TracedPoint>, OpticsError> {
        let cfg = self.cfg;
        let mut distances: Vec<Option<f64>> = vec![None];
        distances.extend(z_design.map(Some));
        distances.extend(cfg.traced_distances.iter().map(|&z| Some(z)));
        let mut traced = Vec::new();
        for &distance in &distances {
            for &kt in &cfg.traced_kappa_t {
                if distance.is_some() && kt == 0.0 {
                    continue; // eq 1: exactly 0 from o for a flat sheet at any finite distance
                }
                progress(&format!(
                    "tracing κT {kt} at {}",
                    distance.map_or("infinity".to_string(), |z| format!("{z} mm"))
                ));
                traced.push(self.trace_point(cfg.aperture, kt, distance)?);
            }
        }
        Ok(traced)
    }

    /// Question 3, the aperture scan: the isoplanatic model for every hole × sheet smaller than the
    /// pitch, scored at infinity and at `z_design`.
    fn aperture_scan(&self, z_design: Option<f64>) -> Result<Vec<ApertureScore>, OpticsError> {
        let cfg = self.cfg;
        let kts = &cfg.model_kappa_t;
        let mut apertures = Vec::new();
        for &hole in &cfg.holes {
            for &sheet in &cfg.sheets {
                if hole >= self.w {
                    continue;
                }
                let ap = Aperture::new(sheet, hole, cfg.aperture.fill_index())?;
                let mut fov_inf = Vec::new();
                let mut fov_zstar = Vec::new();
                for &kt in kts {
                    let iso = self.stop(self.lens(kt), &ap, Rays::Isoplanatic)?;
                    fov_inf.push(self.model_fov(&iso, Scene::Infinite, 201)?);
                    if let Some(z) = z_design {
                        fov_zstar.push(self.model_fov(&iso, Scene::Finite(z), 201)?);
                    }
                }
                let base = kts.iter().position(|&k| k == 0.0).map(|i| fov_inf[i]).unwrap_or(0.0);
                let rms = |f: &dyn Fn(usize) -> f64| {
                    let v: Vec<f64> =
                        (0..kts.len()).filter(|&i| kts[i] > 0.0).map(|i| f(i) - self.fov_des(kts[i])).collect();
                    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
                };
                let rms_increment_inf = rms(&|i| fov_inf[i] - base);
                let rms_zstar = if fov_zstar.is_empty() { f64::NAN } else { rms(&|i| fov_zstar[i]) };
                apertures.push(ApertureScore { hole, sheet, fov_inf, fov_zstar, rms_increment_inf, rms_zstar });
            }
        }
        Ok(apertures)
    }

    /// The best aperture of the scan at infinity, traced flat and at the largest κT of the model grid
    /// (nothing unless [`GapConfig::trace_best`]).
    fn trace_best(
        &self,
        apertures: &[ApertureScore],
        progress: &mut impl FnMut(&str),
    ) -> Result<Vec<TracedPoint>, OpticsError> {
        let cfg = self.cfg;
        let mut best_traced = Vec::new();
        let best = apertures
            .iter()
            .filter(|_| cfg.trace_best)
            .min_by(|a, b| a.rms_increment_inf.total_cmp(&b.rms_increment_inf));
        if let Some(best) = best {
            let ap = Aperture::new(best.sheet, best.hole, cfg.aperture.fill_index())?;
            for kt in [0.0, *cfg.model_kappa_t.last().unwrap_or(&0.085)] {
                progress(&format!(
                    "tracing the best aperture (hole {} mm, sheet {} mm) at κT {kt}",
                    best.hole, best.sheet
                ));
                best_traced.push(self.trace_point(ap, kt, None)?);
            }
        }
        Ok(best_traced)
    }
}
