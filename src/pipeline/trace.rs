//! `lensmold trace` as a library: the κT sweep with its mechanics report ([`sweep`]), the `FOV_sim`
//! convergence study ([`convergence`]) and the `FOV_sim` vs `FOV_des` study ([`fov_gap`]). Each takes
//! plain settings — the lens as a [`SweepConfig`] or [`GapConfig`] (`Spec::sweep_config` builds the
//! first from a spec) and the deformation model (`Spec::model`) — and returns the report, the text
//! `lensmold trace` prints and the encoded files, in the order they are written.

use std::time::Instant;

use serde::Serialize;

use super::{OutputFile, Progress};
use crate::mechanics::{build_model, MechanicsError, Memoized, ModelConfig, ModelKind};
use crate::optics::gap::{study, GapConfig};
use crate::optics::psf::{fov_levels, Scene};
use crate::optics::sweep::{self, system_at, SweepConfig};
use crate::optics::OpticsError;
use crate::report::gap::GapReport;
use crate::report::mechanics::MechanicsReport;
use crate::report::trace::{ConvergenceCurve, ConvergenceLevel, ConvergenceReport, TraceReport};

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
    progress.stage(&format!("tracing κT = {} to {:.0e} relative", kts[0], cfg.fov.rel_tol), Some(kts.len() as u64));
    let result = sweep::sweep(cfg, &model, &mut |i, p| {
        let next = kts.get(i + 1).map_or(String::new(), |k| format!("; tracing κT = {k}"));
        progress.step(&format!(
            "κT = {}: FOV_sim {:.3}° ({} rays){next}",
            p.kappa_t,
            p.sim.angle.to_degrees(),
            p.sim.rays_total
        ));
    })
    .map_err(TraceError::Tracing)?;
    let mechanics = MechanicsReport::new(&cfg.cell, kind, config, &model, kts).map_err(TraceError::MechanicsReport)?;
    let scene_distance = match cfg.fov.scene {
        Scene::Infinite => None,
        Scene::Finite(z) => Some(z),
    };
    let report = TraceReport::new(name, cfg.front, scene_distance, cfg.fov.energy, cfg.fov.rel_tol, &result);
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
/// reference two levels finer, and the first level within the target. Progress: one step per κT.
pub fn convergence(
    cfg: &SweepConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<Convergence, TraceError> {
    let model = model(kind, config)?;
    progress.stage("FOV_sim convergence", Some(cfg.kappa_t.len() as u64));
    let mut curves = Vec::with_capacity(cfg.kappa_t.len());
    for &kt in &cfg.kappa_t {
        let sys = system_at(cfg, &model, kt, cfg.front).map_err(TraceError::LensSystem)?;
        let t0 = Instant::now();
        let pts = fov_levels(&sys, &cfg.fov, CONV_LEVELS + 2).map_err(TraceError::Tracing)?;
        progress.step(&format!("κT {kt}: {} levels in {:.1} s", pts.len(), t0.elapsed().as_secs_f64()));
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
    let report = ConvergenceReport {
        curves,
        front: cfg.front.name().to_string(),
        target: cfg.fov.rel_tol,
        reference_level: CONV_LEVELS + 2,
    };
    let mut files = vec![json("convergence.json", &report)];
    files.extend(report.plot().files("convergence.svg", "convergence-plot.json"));
    Ok(Convergence { text: report.table(), report, files })
}

/// The `FOV_sim` vs `FOV_des` study of `cfg` on the spec `name` ([`crate::optics::gap`]). Progress:
/// one stage per step of the study.
pub fn fov_gap(
    name: &str,
    cfg: &GapConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<FovGap, TraceError> {
    let model = model(kind, config)?;
    let result = study(cfg, &model, |stage| progress.stage(stage, None)).map_err(TraceError::Study)?;
    let report = GapReport::new(name, cfg, &result);
    let mut files = vec![json("fov-gap.json", &report)];
    files.extend(report.scene_plot().files("fov-gap-scene.svg", "fov-gap-scene.json"));
    files.extend(report.model_plot().files("fov-gap-model.svg", "fov-gap-model.json"));
    files.extend(report.aperture_plot().files("fov-gap-aperture.svg", "fov-gap-aperture.json"));
    Ok(FovGap { text: report.table(), report, files })
}
