//! `lensmold trace` as a library: the κT sweep with its mechanics report ([`sweep`]), the `FOV_sim`
//! convergence study ([`convergence`]) and the `FOV_sim` vs `FOV_des` study ([`fov_gap`]). Each takes
//! plain settings — the lens as a [`SweepConfig`] or [`GapConfig`] (`Spec::sweep_config` builds the
//! first from a spec) and the deformation model (`Spec::model`) — and returns the report, the text
//! `lensmold trace` prints and the encoded files, in the order they are written; its `*_estimate`
//! says, before it starts, how long it typically takes ([`Estimate`]).

use serde::Serialize;

use crate::geometry::cell::LensCell;
use crate::mechanics::analytic::r_prime_appendix_b;
use crate::mechanics::{
    build_model, DeformationModel, FemCell, FemOptions, MechanicsError, Memoized, ModelConfig, ModelKind,
};
use crate::optics::gap::{study, study_steps, traced_points, GapConfig};
use crate::optics::psf::{fov_levels, Scene};
use crate::optics::sweep::{self, system_at, SweepConfig};
use crate::optics::{FrontModel, OpticsError};
use crate::report::gap::GapReport;
use crate::report::mechanics::{Bent, MechanicsReport};
use crate::report::trace::{ConvergenceCurve, ConvergenceLevel, ConvergenceReport, TraceReport};
use crate::run::{OutputFile, Progress};

/// Why a trace run failed; the variant says in which step, the source what went wrong.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error("mechanics model")]
    Model(#[source] MechanicsError),
    #[error("mechanics report")]
    MechanicsReport(#[source] MechanicsError),
    #[error("building the lens system")]
    LensSystem(#[source] OpticsError),
    #[error("tracing")]
    Tracing(#[source] OpticsError),
    #[error("fov-gap study")]
    Study(#[source] OpticsError),
}

/// The κT sweep: the report (`trace.json`), the deformation report (`mechanics.json`) and every plot.
#[derive(Debug, Clone)]
pub struct Trace {
    pub report: TraceReport,
    pub mechanics: MechanicsReport,
    /// The table `lensmold trace` prints.
    pub text: String,
    /// `trace.json` first, then each plot's SVG and JSON, `mechanics.json` and its plots.
    pub files: Vec<OutputFile>,
}

impl Trace {
    /// The bytes of `trace.json` (what `lensmold trace --json` prints).
    pub fn json(&self) -> &[u8] {
        &self.files[0].bytes
    }
}

/// The convergence study: `convergence.json`, its plot and its table.
#[derive(Debug, Clone)]
pub struct Convergence {
    pub report: ConvergenceReport,
    pub text: String,
    pub files: Vec<OutputFile>,
}

/// The `--study fov-gap` run: `fov-gap.json`, its plots and its findings as text.
#[derive(Debug, Clone)]
pub struct FovGap {
    pub report: GapReport,
    pub text: String,
    pub files: Vec<OutputFile>,
}

/// Levels of the convergence study; the reference is `CONV_LEVELS + 2`.
const CONV_LEVELS: u32 = 5;

/// The model `kind`, memoized: the reports ask it the curvatures the tracer asked before.
fn model(kind: ModelKind, config: &ModelConfig) -> Result<Memoized, TraceError> {
    Ok(Memoized::new(build_model(kind, config).map_err(TraceError::Model)?))
}

/// `model` (the FEM unit cell and the closed form beside it) at every κT of `kappa_t`: what
/// `mechanics.json` reports.
fn bend(
    cell: &LensCell,
    kind: ModelKind,
    cfg: &ModelConfig,
    model: &dyn DeformationModel,
    kappa_t: &[f64],
) -> Result<Vec<Bent>, MechanicsError> {
    let fem_cell = FemCell::new(cfg.material, FemOptions::for_accuracy(cfg.accuracy));
    kappa_t
        .iter()
        .map(|&kappa_t| {
            let k = kappa_t / cell.thickness();
            let deformed = model.deform(cell, k)?;
            let r_prime_fem_cell =
                if kind == ModelKind::FemCell { deformed.r_prime } else { fem_cell.deform(cell, k)?.r_prime };
            Ok(Bent { kappa_t, deformed, r_prime_appendix_b: r_prime_appendix_b(cell, k), r_prime_fem_cell })
        })
        .collect()
}

/// Pretty JSON of a report (plain fields: serializing cannot fail).
fn json(name: &str, report: &impl Serialize) -> OutputFile {
    OutputFile::new(name, serde_json::to_vec_pretty(report).expect("a report serializes"))
}

/// Trace `cfg` on the spec `name` with the model `kind`, then report how that model bends the lens at
/// the same curvatures. Progress: one step per κT.
pub fn sweep(
    name: &str,
    cfg: &SweepConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<Trace, TraceError> {
    let model = model(kind, config)?;
    let kts = &cfg.kappa_t;
    progress.stage("tracing κT", Some(kts.len() as u64));
    let result = sweep::sweep(cfg, &model, &mut |_, p| {
        progress.step(&format!("κT {}: FOV_sim {:.3}°, {} rays", p.kappa_t, p.sim.angle.to_degrees(), p.sim.rays_total))
    })
    .map_err(TraceError::Tracing)?;
    let bent = bend(&cfg.cell, kind, config, &model, kts).map_err(TraceError::MechanicsReport)?;
    let mechanics = MechanicsReport::new(&cfg.cell, kind, config, &bent);
    let scene_distance = match cfg.fov.scene {
        Scene::Infinite => None,
        Scene::Finite(z) => Some(z),
    };
    let report =
        TraceReport::new(name, cfg.front, scene_distance, cfg.fov.energy, cfg.fov.rel_tol, cfg.budget_deg, &result);
    let mut files = vec![json("trace.json", &report)];
    files.extend(report.fov_plot().files("fov.svg", "fov.json"));
    files.extend(report.psf_plot().files("psf.svg", "psf.json"));
    files.extend(report.psf_cross_plot().files("psf-cross.svg", "psf-cross.json"));
    files.push(json("mechanics.json", &mechanics));
    files.extend(mechanics.section_plot().files("section.svg", "section.json"));
    files.extend(mechanics.profiles_plot().files("profiles.svg", "profiles.json"));
    files.extend(mechanics.r_prime_plot().files("r_prime.svg", "r_prime.json"));
    Ok(Trace { text: report.table(), report, mechanics, files })
}

/// `FOV_sim` against ray count at each κT of `cfg`: the relative error of each level against a
/// reference two levels finer, and the first level within the target. Progress: one step per level
/// of each κT.
pub fn convergence(
    cfg: &SweepConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<Convergence, TraceError> {
    let model = model(kind, config)?;
    let finest = CONV_LEVELS + 2;
    let steps = cfg.kappa_t.len() as u64 * (u64::from(finest) + 1);
    progress.stage("convergence", Some(steps));
    let mut curves = Vec::with_capacity(cfg.kappa_t.len());
    for &kt in &cfg.kappa_t {
        let sys = system_at(cfg, &model, kt, cfg.front).map_err(TraceError::LensSystem)?;
        let pts = fov_levels(&sys, &cfg.fov, finest, |p| {
            progress.step(&format!("κT {kt}: level {} of {finest}, {} rays", p.level, p.rays))
        })
        .map_err(TraceError::Tracing)?;
        let reference = pts.last().expect("fov_levels returns levels 0..=levels");
        let levels: Vec<ConvergenceLevel> = pts[..pts.len() - 2]
            .iter()
            .map(|p| ConvergenceLevel {
                fov_sim_deg: p.width.to_degrees(),
                level: p.level,
                rays: p.rays,
                rel_error: (p.width - reference.width).abs() / reference.width,
            })
            .collect();
        curves.push(ConvergenceCurve {
            kappa_t: kt,
            rays_for_target: levels.iter().find(|l| l.rel_error <= cfg.fov.rel_tol).map(|l| l.rays),
            levels,
            reference_deg: reference.width.to_degrees(),
            reference_rays: reference.rays,
        });
    }
    let report = ConvergenceReport { curves, front: cfg.front, target: cfg.fov.rel_tol, reference_level: finest };
    let mut files = vec![json("convergence.json", &report)];
    files.extend(report.plot().files("convergence.svg", "convergence-plot.json"));
    Ok(Convergence { text: report.table(), report, files })
}

/// The `FOV_sim` vs `FOV_des` study of `cfg` on the spec `name` ([`crate::optics::gap`]). Progress:
/// one step per stage of the study (each traced point is one), counted as it starts.
pub fn fov_gap(
    name: &str,
    cfg: &GapConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<FovGap, TraceError> {
    let model = model(kind, config)?;
    progress.stage("fov-gap", Some(study_steps(cfg)));
    let result = study(cfg, &model, |stage| progress.step(stage)).map_err(TraceError::Study)?;
    let report = GapReport::new(name, cfg, &result);
    let mut files = vec![json("fov-gap.json", &report)];
    files.extend(report.scene_plot().files("fov-gap-scene.svg", "fov-gap-scene.json"));
    files.extend(report.model_plot().files("fov-gap-model.svg", "fov-gap-model.json"));
    files.extend(report.aperture_plot().files("fov-gap-aperture.svg", "fov-gap-aperture.json"));
    Ok(FovGap { text: report.table(), report, files })
}

/// How long a trace run typically takes, said before it starts (`lensmold trace` prints it unless
/// `--quiet`). A cost model measured on the paper's prototype on this project's 2-core machine, not a
/// measurement of the lens at hand: rays per `FOV_sim` at the target accuracy, rays per second of the
/// front model, the deformation model's time per κT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Typical wall-clock seconds on 2 cores.
    pub typical_s: f64,
    /// Seconds if every `FOV_sim` used its whole ray budget (`max_rays`) before reaching the target;
    /// `None` for the convergence study, whose levels are fixed.
    pub at_most_s: Option<f64>,
}

/// Rays one adaptive `FOV_sim` of the prototype typically traces at the target `rel_tol`: measured
/// ~25 M at 1e-2 and above (the fewest it traces: the support scan and three levels), 42 M on average
/// at 3e-3 and ~100 M at 1e-3 (33 M to 312 M at eleven of the twelve default κT; at κT = −0.085 it ran
/// past the 2e9 budget), with the fitted sphere and the analytic model. Each level traces ~2.8x the
/// rays of the one before and roughly halves the error, hence a power law between the measured points.
fn rays_per_fov_sim(rel_tol: f64) -> f64 {
    25e6 * (1e-2 / rel_tol).max(1.0).powf(0.6)
}

/// Rays per second on 2 cores, whole runs (support scans and cross scans included): ~75 M through
/// the fitted sphere's SIMD filter, ~2.5 M through the exact mapped front (Newton on the model's field).
fn rays_per_second(front: FrontModel) -> f64 {
    match front {
        FrontModel::FittedSphere => 75e6,
        FrontModel::Surrogate => 30e6,
        FrontModel::Exact => 2.5e6,
    }
}

/// Seconds the deformation model takes per κT: `fem-cell` ~20 ms at the default accuracy, `fem-strip`
/// ~1.1 s for 33 lenses (`cargo bench --bench mechanics`), growing with the lenses in the strip.
fn model_seconds(kind: ModelKind, config: &ModelConfig) -> f64 {
    match kind {
        ModelKind::Analytic => 0.0,
        ModelKind::FemCell => 0.02,
        ModelKind::FemStrip => 1.1 * config.strip_lenses as f64 / 33.0,
    }
}

/// The cost of [`sweep`]: one `FOV_sim` per κT (two with `compare_fronts`, bar the flat lens), one
/// more for the flat lens when κT = 0 is not in the list.
pub fn sweep_estimate(cfg: &SweepConfig, kind: ModelKind, config: &ModelConfig) -> Estimate {
    let other = match cfg.front {
        FrontModel::Exact => FrontModel::FittedSphere,
        FrontModel::FittedSphere | FrontModel::Surrogate => FrontModel::Exact,
    };
    let n = cfg.kappa_t.len() as f64;
    let bent = cfg.kappa_t.iter().filter(|&&kt| kt != 0.0).count() as f64;
    let flat_extra = if cfg.kappa_t.contains(&0.0) { 0.0 } else { 1.0 };
    if let Some(b) = cfg.budget_deg {
        // Under a budget: per bent κT the error measurement (the support and levels 0-1 of the three
        // fronts, ~2 M rays of them exact) and the chosen front's FOV_sim, typically the surrogate, at
        // the rel_tol the budget leaves on a ~3.4° FOV_sim (the prototype's at κT = 0.085).
        let rel_tol = (0.5 * b / 3.4).clamp(1e-4, 0.05);
        let per_bent = 2e6 / rays_per_second(FrontModel::Exact)
            + (20e6 + rays_per_fov_sim(rel_tol)) / rays_per_second(FrontModel::Surrogate);
        let flat = (n - bent + flat_extra) * rays_per_fov_sim(rel_tol) / rays_per_second(FrontModel::FittedSphere);
        let model = (n + flat_extra) * model_seconds(kind, config);
        let typical = bent * per_bent + flat + model;
        return Estimate { typical_s: typical, at_most_s: Some(typical + cfg.fov.max_rays as f64 * bent / 30e6) };
    }
    // Seconds per ray of everything traced: the main front at every κT (and the flat lens), the other
    // front at the bent ones when comparing.
    let per_ray = (n + flat_extra) / rays_per_second(cfg.front)
        + if cfg.compare_fronts { bent / rays_per_second(other) } else { 0.0 };
    let model = (n + flat_extra) * model_seconds(kind, config);
    Estimate {
        typical_s: rays_per_fov_sim(cfg.fov.rel_tol) * per_ray + model,
        at_most_s: Some(cfg.fov.max_rays as f64 * per_ray + model),
    }
}

/// The cost of [`convergence`]: levels 0 to 7 at every κT, ~1e9 rays each for the prototype
/// (measured: 0.47 M at level 0, 616 M at level 7), whatever the target.
pub fn convergence_estimate(cfg: &SweepConfig, kind: ModelKind, config: &ModelConfig) -> Estimate {
    let n = cfg.kappa_t.len() as f64;
    Estimate { typical_s: n * (1e9 / rays_per_second(cfg.front) + model_seconds(kind, config)), at_most_s: None }
}

/// The cost of [`fov_gap`]: ~17 s of model curves and aperture scan at the default grids (the
/// measured 23 s of the default study less its 394 M traced rays), then every traced point
/// ([`traced_points`]).
pub fn fov_gap_estimate(cfg: &GapConfig, kind: ModelKind, config: &ModelConfig) -> Estimate {
    let points = traced_points(cfg) as f64;
    let lenses = (cfg.model_kappa_t.len() + cfg.traced_kappa_t.len()) as f64;
    let fixed = 17.0 + lenses * model_seconds(kind, config);
    let per_ray = points / rays_per_second(cfg.front);
    Estimate {
        typical_s: fixed + rays_per_fov_sim(cfg.fov.rel_tol) * per_ray,
        at_most_s: Some(fixed + cfg.fov.max_rays as f64 * per_ray),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optics::psf::FovOptions;
    use crate::spec::Spec;

    /// The default spec's sweep, its model and the study built from it as `lensmold trace` builds them.
    fn prototype() -> (SweepConfig, ModelKind, ModelConfig) {
        let spec = Spec::default_spec();
        let (kind, config) = spec.model().unwrap();
        (spec.sweep_config(spec.optics()), kind, config)
    }

    #[test]
    fn the_default_sweep_is_minutes_and_its_cost_follows_front_target_and_comparison() {
        let (cfg, kind, config) = prototype();
        // The default: 12 κT within the 0.1° budget, under a minute.
        assert_eq!(cfg.budget_deg, Some(0.1));
        let budgeted = sweep_estimate(&cfg, kind, &config);
        assert!((5.0..60.0).contains(&budgeted.typical_s), "{budgeted:?}");
        // 12 κT, exact front, 1e-3 asked for by name: the line a user sees before waiting.
        let cfg = SweepConfig { budget_deg: None, ..cfg };
        let e = sweep_estimate(&cfg, kind, &config);
        assert!((240.0..1200.0).contains(&e.typical_s), "{e:?}");
        assert!(e.at_most_s.unwrap() > 10.0 * e.typical_s, "{e:?}");
        let fitted = sweep_estimate(&SweepConfig { front: FrontModel::FittedSphere, ..cfg.clone() }, kind, &config);
        assert!(fitted.typical_s < e.typical_s / 10.0 && fitted.typical_s > 1.0, "{fitted:?}");
        let loose = SweepConfig { fov: FovOptions { rel_tol: 1e-2, ..cfg.fov }, ..cfg.clone() };
        assert!(sweep_estimate(&loose, kind, &config).typical_s < e.typical_s / 3.0);
        let compared = SweepConfig { compare_fronts: true, ..cfg.clone() };
        assert!(sweep_estimate(&compared, kind, &config).typical_s > e.typical_s);
        // Without κT = 0 the flat lens is traced once more.
        let bent = SweepConfig { kappa_t: vec![0.085], ..cfg.clone() };
        let with_flat = SweepConfig { kappa_t: vec![0.0, 0.085], ..cfg };
        let (a, b) = (sweep_estimate(&bent, kind, &config), sweep_estimate(&with_flat, kind, &config));
        assert!((a.typical_s - b.typical_s).abs() < 1e-9 * a.typical_s, "{a:?} {b:?}");
    }

    #[test]
    fn convergence_is_fixed_work_and_the_fov_gap_study_about_half_a_minute() {
        let (cfg, kind, config) = prototype();
        let two = SweepConfig { kappa_t: vec![0.0, 0.085], ..cfg.clone() };
        let c = convergence_estimate(&two, kind, &config);
        assert!(c.at_most_s.is_none() && c.typical_s > 600.0, "the README's example takes many minutes: {c:?}");
        let tight = SweepConfig { fov: FovOptions { rel_tol: 1e-4, ..two.fov }, ..two.clone() };
        assert_eq!(convergence_estimate(&tight, kind, &config), c, "the levels do not depend on the target");
        let fov = FovOptions { rel_tol: crate::optics::gap::STUDY_REL_TOL, ..cfg.fov };
        let gap = GapConfig::new(cfg.cell, cfg.eta, cfg.aperture, crate::optics::gap::STUDY_FRONT, fov);
        let g = fov_gap_estimate(&gap, kind, &config);
        assert!((15.0..60.0).contains(&g.typical_s), "{g:?}");
    }

    /// The convergence study's progress counts ray levels: `fov_levels` reports each level as it is
    /// done, the same points it returns.
    #[test]
    fn fov_levels_reports_every_level_in_order() {
        let (cfg, _, _) = prototype();
        let cfg = SweepConfig { front: FrontModel::FittedSphere, ..cfg };
        let model = Memoized::new(Box::new(crate::mechanics::Analytic));
        let sys = system_at(&cfg, &model, 0.085, cfg.front).unwrap();
        let mut seen = Vec::new();
        let pts = fov_levels(&sys, &FovOptions { rel_tol: 1e-2, ..cfg.fov }, 2, |p| seen.push(*p)).unwrap();
        assert_eq!(seen, pts);
        assert_eq!(seen.iter().map(|p| p.level).collect::<Vec<_>>(), [0, 1, 2]);
    }
}
