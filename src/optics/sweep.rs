//! The κT sweep behind `lensmold trace`: for each curvature, the closed forms next to the traced
//! `FOV_sim`, and the flat lens's focus figures. Plain data; [`crate::report::trace`] renders it.

use crate::geometry::cell::LensCell;
use crate::mechanics::{DeformationModel, DeformedCell};

use super::closed;
use super::focus::{flat_focus, FlatFocus};
use super::ladder::{trace_within, MethodChoice};
use super::psf::{fov_sim, ring_bound, scan, FovOptions, FovSim, Psf, ScanAxis};
use super::trace::{Aperture, FrontModel, LensSystem};
use super::OpticsError;
use crate::mechanics::check_kappa_t;

/// The default κT grid: flat to the paper's maximum 0.085, plus concave values.
pub const DEFAULT_KAPPA_T: [f64; 12] =
    [-0.085, -0.06, -0.04, -0.02, 0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625, 0.075, 0.085];

/// What one sweep computes.
#[derive(Debug, Clone)]
pub struct SweepConfig {
    pub cell: LensCell,
    pub eta: f64,
    pub aperture: Aperture,
    pub kappa_t: Vec<f64>,
    pub front: FrontModel,
    pub fov: FovOptions,
    /// Also trace `FOV_sim` with the other front model (the accuracy ladder), at the same settings.
    pub compare_fronts: bool,
    /// Weight detected rays by their Fresnel transmittance ([`LensSystem::with_fresnel`]).
    pub fresnel: bool,
    /// Accuracy budget (degrees of `FOV_sim`): if set, the front and the sampling are chosen per κT
    /// ([`super::ladder::trace_within`]) and `front` / `fov.rel_tol` are not used for the main trace.
    pub budget_deg: Option<f64>,
}

/// One κT row.
#[derive(Debug, Clone)]
pub struct CurvePoint {
    pub kappa_t: f64,
    pub f_des_over_t: f64,
    /// `ηR'/((η − 1)T)` with the model's `R'` and the spec's `R` (appendix B).
    pub f_act_over_t: f64,
    /// Eq 15 as the paper evaluates it (under eq 14's `R = T(η − 1)/η`), for comparison.
    pub f_act_eq15_over_t: f64,
    pub fov_des: f64,
    pub fov_max: f64,
    pub fov_fix: f64,
    pub t_prime_over_t: f64,
    pub r_prime: f64,
    pub ring: u32,
    pub sim: FovSim,
    /// `FOV_sim` with the other front model, if asked.
    pub sim_other: Option<FovSim>,
    /// The PSF across the bend (`φ` at `ψ = 0`), sampled like the chosen level along it.
    pub psf_cross: Psf,
    /// The front traced (the chosen one under a budget).
    pub front: FrontModel,
    /// Under a budget: the stated error (degrees of `FOV_sim`) and the choices behind it.
    pub stated_error_deg: Option<f64>,
    pub methods: Vec<MethodChoice>,
}

/// The whole sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub model: &'static str,
    pub curves: Vec<CurvePoint>,
    pub flat: FlatFocus,
    /// `FOV_sim` of the flat lens: what a rigid array keeps at every curvature (the paper's Fig 10).
    pub fov_fix_sim: f64,
    /// Whether detected rays were weighted by their Fresnel transmittance.
    pub fresnel: bool,
}

/// Ring of neighbours to model: the acceptance bound, at least 1 (so cross-talk is always measured),
/// at most 3 when the hole admits every angle.
pub fn ring_for(sys: &LensSystem) -> u32 {
    ring_bound(sys).unwrap_or(3).clamp(1, 3)
}

/// Build the traced system for one curvature.
pub fn system_at(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    kappa_t: f64,
    front: FrontModel,
) -> Result<LensSystem, OpticsError> {
    check_kappa_t(kappa_t)?;
    let kappa = kappa_t / cfg.cell.thickness();
    if kappa != 0.0 {
        return system_of(cfg, &model.deform(&cfg.cell, kappa)?, front);
    }
    let probe = LensSystem::flat(cfg.cell, cfg.eta, cfg.aperture, 1)?;
    let ring = ring_for(&probe);
    let sys = if ring == 1 { probe } else { LensSystem::flat(cfg.cell, cfg.eta, cfg.aperture, ring)? };
    Ok(sys.with_fresnel(cfg.fresnel))
}

/// The traced system of one deformed lens (any lens of a strip, in its own frame), with the ring of
/// neighbours its hole's acceptance needs.
pub fn system_of(cfg: &SweepConfig, deformed: &DeformedCell, front: FrontModel) -> Result<LensSystem, OpticsError> {
    let probe = LensSystem::deformed(cfg.cell, cfg.eta, cfg.aperture, deformed, front, 1)?;
    let ring = ring_for(&probe);
    let sys =
        if ring == 1 { probe } else { LensSystem::deformed(cfg.cell, cfg.eta, cfg.aperture, deformed, front, ring)? };
    Ok(sys.with_fresnel(cfg.fresnel))
}

/// The PSF across the bend (`φ` at `ψ = 0`) to go with `sim`, the one along it: over twice the
/// along-bend FOV interval, sampled like `sim`'s level.
pub fn cross_psf(cfg: &SweepConfig, sys: &LensSystem, sim: &FovSim) -> Psf {
    let half = sim.hi.abs().max(sim.lo.abs()) * 2.0;
    let m = sim.psf.coords.len().clamp(33, 401);
    let coords: Vec<f64> = (0..m).map(|i| -half + 2.0 * half * i as f64 / (m - 1) as f64).collect();
    scan(sys, cfg.fov.scene, ScanAxis::Cross, &coords, sim.rays_per_axis, cfg.fov.seed ^ 0xC2055)
}

/// Run the sweep.
/// `progress(i, point)` is called as each κT is done (for a progress display; no IO here).
pub fn sweep(
    cfg: &SweepConfig,
    model: &dyn DeformationModel,
    progress: &mut dyn FnMut(usize, &CurvePoint),
) -> Result<Sweep, OpticsError> {
    let c = cfg.cell;
    let (t, eta, w) = (c.thickness(), cfg.eta, c.pitch());
    let a = 0.5 * w;
    let b = c.sag(a);
    let mut curves = Vec::with_capacity(cfg.kappa_t.len());
    for &kt in &cfg.kappa_t {
        check_kappa_t(kt)?;
        let kappa = kt / t;
        let d = model.deform(&c, kappa)?;
        let (sys, sim, front, stated_error_deg, methods) = match cfg.budget_deg {
            Some(b) => {
                let c = trace_within(cfg, model, kt, b)?;
                (c.sys, c.sim, c.front, Some(c.error_deg), c.methods)
            }
            None => {
                let sys = system_at(cfg, model, kt, cfg.front)?;
                let sim = fov_sim(&sys, &cfg.fov)?;
                (sys, sim, cfg.front, None, Vec::new())
            }
        };
        let sim_other = if cfg.compare_fronts && kappa != 0.0 {
            let other = match front {
                FrontModel::Exact => FrontModel::FittedSphere,
                FrontModel::FittedSphere | FrontModel::Surrogate => FrontModel::Exact,
            };
            Some(fov_sim(&system_at(cfg, model, kt, other)?, &cfg.fov)?)
        } else {
            None
        };
        let psf_cross = cross_psf(cfg, &sys, &sim);
        curves.push(CurvePoint {
            kappa_t: kt,
            f_des_over_t: closed::f_des_over_t(eta, kt)?,
            f_act_over_t: closed::focal_length(eta, d.r_prime) / t,
            f_act_eq15_over_t: closed::f_act_over_t_eq15(kt, a, b)?,
            fov_des: closed::fov_des(w, kappa),
            fov_max: closed::fov_max(eta, w, kappa, d.t_prime, d.r_prime),
            fov_fix: closed::fov_fix(eta, w, c.radius(), t),
            t_prime_over_t: d.t_prime / t,
            r_prime: d.r_prime,
            ring: sys.ring(),
            sim,
            sim_other,
            psf_cross,
            front,
            stated_error_deg,
            methods,
        });
        progress(curves.len() - 1, curves.last().expect("just pushed"));
    }
    let flat_sys = LensSystem::flat(c, eta, cfg.aperture, 1)?;
    let flat = flat_focus(&flat_sys).ok_or(OpticsError::BadParameter {
        name: "array.lens_radius",
        value: c.radius(),
        constraint: "such that the edge ray reaches the base",
    })?;
    let fov_fix_sim = match curves.iter().find(|p| p.kappa_t == 0.0) {
        Some(p) => p.sim.angle,
        None => fov_sim(&system_at(cfg, model, 0.0, cfg.front)?, &cfg.fov)?.angle,
    };
    Ok(Sweep { model: model.name(), curves, flat, fov_fix_sim, fresnel: cfg.fresnel })
}
