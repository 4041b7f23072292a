//! `lensmold trace [SPEC] [--kappa-t LIST] [--json]`: the optics of one lens of the array across a
//! range of sheet curvatures — the paper's closed forms next to the exact traced `FOV_sim` — plus the
//! flat lens's focus figures. Writes `trace.json`, `fov.svg`/`fov.json` (Figs 6 and 9) and
//! `psf.svg`/`psf.json` (Fig 8), and the deformation (`--model`, default the spec's
//! `mechanics.model`): `mechanics.json`, `section.svg` (Fig 7), `profiles.svg`, `r_prime.svg` (each
//! with its `.json`), atomically into the output folder; prints a table, or with `--json` the same
//! document as `trace.json` on stdout. `psf-cross.svg`/`.json` is the PSF across the bend.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;

use super::{CliError, SpecInput};
use crate::mechanics::{build_model, DeformationModel, Memoized, ModelConfig, ModelKind};
use crate::optics::psf::{FovOptions, Scene};
use crate::optics::sweep::{sweep, SweepConfig};
use crate::optics::{Aperture, FrontModel};
use crate::report::mechanics::MechanicsReport;
use crate::report::trace::TraceReport;

/// Front surface the tracer uses for a deformed lens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FrontArg {
    /// The deformation model's exact mapped surface (Newton intersection).
    Exact,
    /// The model's fitted sphere (R', apex): faster, approximate.
    FittedSphere,
}

/// Deformation model of the bent lens.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    /// Ideal incompressible closed form (eq 7, eq 13) with Rivlin's flexure field.
    Analytic,
    /// FEM unit cell: an interior lens of the array.
    FemCell,
    /// FEM strip of `mechanics.strip_lenses` lenses with free ends; reports the centre lens.
    FemStrip,
}

/// A study run instead of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StudyArg {
    /// Why FOV_sim differs from FOV_des: scene distance, the two-stop model, aperture scan.
    FovGap,
}

/// A scene distance on the command line: mm from the base, or `infinity`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneDistanceArg(pub Option<f64>);

impl std::str::FromStr for SceneDistanceArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "infinity" || s == "inf" {
            return Ok(Self(None));
        }
        s.parse::<f64>()
            .map(|z| Self(Some(z)))
            .map_err(|_| format!("{s:?} is neither a distance in mm nor \"infinity\""))
    }
}

/// `lensmold trace`: every optics flag overrides the spec's `[optics]` key of the same name (see
/// `lensmold spec`); without the flag the spec's value is used, and the spec's defaults are the
/// built-in ones.
#[derive(Debug, clap::Args)]
pub struct TraceArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// Normalized curvatures κT to evaluate, comma-separated (κT > -0.5)
    /// [default: optics.kappa_t of the spec; built in: -0.085,-0.06,-0.04,-0.02,0,0.0125,…,0.085]
    #[arg(long = "kappa-t", value_delimiter = ',', allow_hyphen_values = true)]
    pub kappa_t: Option<Vec<f64>>,
    /// Print the JSON report on stdout instead of the table (the files are written either way).
    #[arg(long)]
    pub json: bool,
    /// Output folder [default: output/<spec name>/trace]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Front surface of the deformed lens [default: optics.front of the spec; built in: exact]
    #[arg(long, value_enum)]
    pub front: Option<FrontArg>,
    /// Also trace FOV_sim with the other front surface (shows the fitted sphere's error).
    #[arg(long)]
    pub compare_fronts: bool,
    /// Target relative accuracy of FOV_sim; the ray count is chosen to meet it and reported
    /// [default: optics.rel_tol of the spec; built in: 1e-3]
    #[arg(long)]
    pub rel_tol: Option<f64>,
    /// Energy fraction inside FOV_sim [default: optics.fov_energy of the spec; built in: 0.85]
    #[arg(long)]
    pub fov_energy: Option<f64>,
    /// Scene distance from the base in mm, or `infinity`
    /// [default: optics.scene_distance of the spec; built in: infinity]
    #[arg(long)]
    pub scene_distance: Option<SceneDistanceArg>,
    /// Seed of the jittered ray sampling [default: optics.seed of the spec]
    #[arg(long)]
    pub seed: Option<u64>,
    /// Ray budget of one FOV_sim; exceeding it is an error [default: optics.max_rays of the spec]
    #[arg(long)]
    pub max_rays: Option<u64>,
    /// Weight detected rays by their Fresnel transmittance, true or false [default: optics.fresnel of the spec]
    #[arg(long)]
    pub fresnel: Option<bool>,
    /// Instead of the sweep: the convergence study of FOV_sim with ray count at each --kappa-t
    /// (fixed levels against a reference two levels finer); writes convergence.svg/json.
    #[arg(long)]
    pub convergence: bool,
    /// Deformation model [default: the spec's mechanics.model, fem-cell]
    #[arg(long, value_enum)]
    pub model: Option<ModelArg>,
    /// Instead of the sweep, a study. `fov-gap`: FOV_sim against FOV_des by scene distance, the
    /// two-stop model at infinity and an aperture scan; writes fov-gap.json and
    /// fov-gap-{scene,model,aperture}.svg (+ .json). It traces --kappa-t (default 0,0.05,0.085) with
    /// --rel-tol (default 3e-3) and --front (default fitted-sphere) — its own defaults, not the spec's
    /// [optics] ones, to run in about two minutes; --scene-distance is ignored (it scans distances).
    #[arg(long, value_enum)]
    pub study: Option<StudyArg>,
}

/// The optics settings in force: the spec's `[optics]` with the flags given on the command line
/// applied over it, each flag checked by the spec's own rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub kappa_t: Vec<f64>,
    pub scene_distance: Option<f64>,
    pub fov_energy: f64,
    pub rel_tol: f64,
    pub front: FrontModel,
    pub seed: u64,
    pub max_rays: u64,
    pub fresnel: bool,
}

impl TraceArgs {
    /// Apply the flags over `spec`'s `[optics]`; a flag that breaks a rule is an error naming it.
    pub fn resolve(&self, spec: &crate::spec::Spec) -> anyhow::Result<Resolved> {
        use crate::spec::optics as rules;
        use clap::ValueEnum;
        let o = spec.optics();
        let flag =
            |name: &str, v: String, rule: Result<(), String>| rule.map_err(|m| anyhow::anyhow!("--{name} {v}: {m}"));
        let kappa_t = match &self.kappa_t {
            Some(list) => {
                for &kt in list {
                    flag("kappa-t", kt.to_string(), rules::kappa_t_rule(kt))?;
                }
                list.clone()
            }
            None => o.kappa_t.clone(),
        };
        let scene_distance = match self.scene_distance {
            Some(SceneDistanceArg(Some(z))) => {
                flag("scene-distance", z.to_string(), rules::scene_distance_rule(z, spec.array().thickness))?;
                Some(z)
            }
            Some(SceneDistanceArg(None)) => None,
            None => o.scene_distance,
        };
        let fov_energy = self.fov_energy.unwrap_or(o.fov_energy);
        flag("fov-energy", fov_energy.to_string(), rules::fov_energy_rule(fov_energy))?;
        let rel_tol = self.rel_tol.unwrap_or(o.rel_tol);
        flag("rel-tol", rel_tol.to_string(), rules::rel_tol_rule(rel_tol))?;
        let front = match self.front {
            Some(f) => f,
            None => FrontArg::from_str(&o.front, false).map_err(|e| anyhow::anyhow!("optics.front: {e}"))?,
        };
        let max_rays = self.max_rays.unwrap_or(o.max_rays);
        if max_rays == 0 {
            anyhow::bail!("--max-rays 0: must be a whole number >= 1 (the ray budget of one FOV_sim)");
        }
        Ok(Resolved {
            kappa_t,
            scene_distance,
            fov_energy,
            rel_tol,
            front: match front {
                FrontArg::Exact => FrontModel::Exact,
                FrontArg::FittedSphere => FrontModel::FittedSphere,
            },
            seed: self.seed.unwrap_or(o.seed),
            max_rays,
            fresnel: self.fresnel.unwrap_or(o.fresnel),
        })
    }
}

pub fn run(args: &TraceArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    let dir = args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()).join("trace"));
    let o = args.resolve(&spec)?;
    let ap = spec.aperture();
    let aperture = Aperture::new(ap.sheet_thickness, ap.hole_diameter, ap.fill_index).context("aperture")?;
    let front = o.front;
    let scene = o.scene_distance.map_or(Scene::Infinite, Scene::Finite);
    let cfg = SweepConfig {
        cell: spec.cell(),
        eta: spec.material().refractive_index,
        aperture,
        kappa_t: o.kappa_t.clone(),
        front,
        fov: FovOptions {
            energy: o.fov_energy,
            rel_tol: o.rel_tol,
            scene,
            seed: o.seed,
            max_rays: o.max_rays,
            ..FovOptions::default()
        },
        compare_fronts: args.compare_fronts,
        fresnel: o.fresnel,
    };
    let (spec_kind, mcfg) = ModelConfig::from_spec(&spec).context("mechanics model")?;
    let kind = match args.model {
        None => spec_kind,
        Some(ModelArg::Analytic) => ModelKind::Analytic,
        Some(ModelArg::FemCell) => ModelKind::FemCell,
        Some(ModelArg::FemStrip) => ModelKind::FemStrip,
    };
    // memoized: the mechanics report below asks the model the same curvatures again
    let model = Memoized::new(build_model(kind, &mcfg).context("mechanics model")?);
    if args.convergence {
        return convergence(&cfg, &model, &dir, quiet);
    }
    if let Some(StudyArg::FovGap) = args.study {
        return fov_gap(args, &spec, &o, aperture, &model, &dir, quiet);
    }
    let t0 = Instant::now();
    let bar = super::progress::steps(quiet, cfg.kappa_t.len() as u64);
    bar.set_message(format!("tracing κT = {} to {:.0e} relative", cfg.kappa_t[0], cfg.fov.rel_tol));
    let result = sweep(&cfg, &model, &mut |i, p| {
        bar.inc(1);
        let next = cfg.kappa_t.get(i + 1).map_or(String::new(), |k| format!("; tracing κT = {k}"));
        bar.set_message(format!(
            "κT = {}: FOV_sim {:.3}° ({} rays){next}",
            p.kappa_t,
            p.sim.angle.to_degrees(),
            p.sim.rays_total
        ));
    })
    .context("tracing")?;
    bar.finish_and_clear();
    let mech = MechanicsReport::new(&cfg.cell, kind, &mcfg, &model, &cfg.kappa_t).context("mechanics report")?;
    let report = TraceReport::new(spec.name(), front, o.scene_distance, o.fov_energy, o.rel_tol, &result);
    if !quiet {
        let rays: u64 = report.curves.iter().map(|c| c.fov_sim_rays).sum();
        eprintln!(
            "traced {rays} rays in {:.1} s ({} front)",
            t0.elapsed().as_secs_f64(),
            crate::report::trace::front_name(front)
        );
    }

    let json = serde_json::to_vec_pretty(&report).context("serializing trace.json")?;
    let mut files: Vec<(&str, Vec<u8>)> = vec![("trace.json", json.clone())];
    for (svg_name, json_name, plot) in [
        ("fov.svg", "fov.json", report.fov_plot()),
        ("psf.svg", "psf.json", report.psf_plot()),
        ("psf-cross.svg", "psf-cross.json", report.psf_cross_plot()),
    ] {
        let mut svg = Vec::new();
        plot.write_svg(&mut svg).context("rendering plot")?;
        let mut data = Vec::new();
        plot.write_json(&mut data).context("rendering plot data")?;
        files.push((svg_name, svg));
        files.push((json_name, data));
    }
    files.push(("mechanics.json", serde_json::to_vec_pretty(&mech).context("serializing mechanics.json")?));
    for (svg_name, json_name, plot) in [
        ("section.svg", "section.json", mech.section_plot()),
        ("profiles.svg", "profiles.json", mech.profiles_plot()),
        ("r_prime.svg", "r_prime.json", mech.r_prime_plot()),
    ] {
        let (mut svg, mut data) = (Vec::new(), Vec::new());
        plot.write_svg(&mut svg).context("rendering plot")?;
        plot.write_json(&mut data).context("rendering plot data")?;
        files.push((svg_name, svg));
        files.push((json_name, data));
    }
    std::fs::create_dir_all(&dir).with_context(|| format!("creating output folder {}", dir.display()))?;
    super::atomic::write_files(&dir, &files).with_context(|| format!("writing {}", dir.display()))?;

    let mut out = std::io::stdout().lock();
    // A closed pipe (`lensmold trace | head`) is not an error worth a message.
    let _ = if args.json {
        out.write_all(&json).and_then(|_| out.write_all(b"\n"))
    } else {
        out.write_all(table(&report, &dir).as_bytes())
    };
    Ok(())
}

/// The human-readable summary: one row per κT, then the flat-lens focus figures.
fn table(r: &TraceReport, dir: &Path) -> String {
    let mut s = format!(
        "lensmold trace: {} (model {}, {} front, FOV at {:.0} % energy, target {:.0e} relative)\n",
        r.spec_name,
        r.model,
        r.front,
        100.0 * r.fov_energy,
        r.rel_tol
    );
    s.push_str("    κT  f_des/T  f_act/T  FOV_des  FOV_max  FOV_fix  FOV_sim    T'/T     R'/mm   rays      xtalk\n");
    for c in &r.curves {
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
    let f = &r.flat;
    s.push_str(&format!(
        "flat lens (mm from apex): paraxial focus {:.4}, marginal (h = w/2) {:.4}, corner {:.4}, LSA {:.4}; \
         detector at {:.4}; rigid-array FOV_sim {:.3}°\n",
        f.paraxial_focus_mm, f.marginal_focus_mm, f.corner_focus_mm, f.lsa_mm, f.detector_mm, f.fov_sim_deg
    ));
    s.push_str(&format!(
        "wrote {}/{{trace.json, fov.svg, psf.svg, psf-cross.svg, mechanics.json, section.svg, profiles.svg, r_prime.svg}} \
         (+ .json data of each plot)\n",
        dir.display()
    ));
    s
}

/// Levels of the convergence study; the reference is `CONV_LEVELS + 2`.
const CONV_LEVELS: u32 = 5;

/// FOV_sim against ray count per κT: relative error of each level against a reference two levels
/// finer, and the first level whose error is within the target. Prints a table, writes the plot.
fn convergence(cfg: &SweepConfig, model: &dyn DeformationModel, dir: &Path, quiet: bool) -> Result<(), CliError> {
    use crate::optics::psf::fov_levels;
    use crate::optics::sweep::system_at;
    use crate::report::plot::{LinePlot, Series, Style};
    let mut plot =
        LinePlot::new("FOV_sim convergence with ray count", "rays (level alone)", "relative error vs reference");
    plot.log_y = true;
    let mut text = format!(
        "FOV_sim convergence ({} front, target {:.0e}; reference = level {})\n",
        crate::report::trace::front_name(cfg.front),
        cfg.fov.rel_tol,
        CONV_LEVELS + 2
    );
    let mut rows = Vec::new();
    for &kt in &cfg.kappa_t {
        let sys = system_at(cfg, model, kt, cfg.front).context("building the lens system")?;
        let t0 = Instant::now();
        let pts = fov_levels(&sys, &cfg.fov, CONV_LEVELS + 2).context("tracing")?;
        if !quiet {
            eprintln!("κT {kt}: {} levels in {:.1} s", pts.len(), t0.elapsed().as_secs_f64());
        }
        let reference = pts.last().unwrap().width;
        let body = &pts[..pts.len() - 2];
        let err: Vec<f64> = body.iter().map(|p| (p.width - reference).abs() / reference).collect();
        let first = body.iter().zip(&err).find(|(_, e)| **e <= cfg.fov.rel_tol).map(|(p, _)| p.rays);
        text.push_str(&format!(
            "κT {kt}: reference {:.6}° from {} rays\n",
            reference.to_degrees(),
            pts.last().unwrap().rays
        ));
        for (p, e) in body.iter().zip(&err) {
            text.push_str(&format!(
                "  level {}  rays {:>11}  FOV_sim {:.6}°  rel. error {:.2e}\n",
                p.level,
                p.rays,
                p.width.to_degrees(),
                e
            ));
        }
        text.push_str(&match first {
            Some(r) => format!("  first level within {:.0e}: {r} rays\n", cfg.fov.rel_tol),
            None => format!("  no level within {:.0e}\n", cfg.fov.rel_tol),
        });
        plot = plot.with(Series::new(
            format!("κT = {kt}"),
            body.iter().map(|p| p.rays as f64).collect(),
            err.clone(),
            Style::LinePoints,
        ));
        rows.push(serde_json::json!({
            "kappa_t": kt,
            "reference_deg": reference.to_degrees(),
            "reference_rays": pts.last().unwrap().rays,
            "levels": body.iter().zip(&err).map(|(p, e)| serde_json::json!({"level": p.level, "rays": p.rays, "fov_sim_deg": p.width.to_degrees(), "rel_error": e})).collect::<Vec<_>>(),
            "rays_for_target": first,
        }));
    }
    let target = cfg.fov.rel_tol;
    let xs: Vec<f64> = plot.series.iter().flat_map(|s| s.x.clone()).collect();
    let (lo, hi) = (xs.iter().cloned().fold(f64::INFINITY, f64::min), xs.iter().cloned().fold(0.0, f64::max));
    plot = plot.with(Series::new("target", vec![lo, hi], vec![target, target], Style::Dashed));
    let mut svg = Vec::new();
    plot.write_svg(&mut svg).context("rendering plot")?;
    let mut data = Vec::new();
    plot.write_json(&mut data).context("rendering plot data")?;
    let doc = serde_json::to_vec_pretty(
        &serde_json::json!({ "front": crate::report::trace::front_name(cfg.front), "target": target, "curves": rows }),
    )
    .context("serializing convergence")?;
    std::fs::create_dir_all(dir).with_context(|| format!("creating output folder {}", dir.display()))?;
    super::atomic::write_files(
        dir,
        &[("convergence.json", doc), ("convergence-plot.json", data), ("convergence.svg", svg)],
    )
    .with_context(|| format!("writing {}", dir.display()))?;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}

/// `--study fov-gap`: run [`crate::optics::gap::study`], write `fov-gap.json` and its plots, print the
/// findings.
fn fov_gap(
    args: &TraceArgs,
    spec: &crate::spec::Spec,
    o: &Resolved,
    aperture: Aperture,
    model: &dyn DeformationModel,
    dir: &Path,
    quiet: bool,
) -> Result<(), CliError> {
    use crate::optics::gap::{study, GapConfig, STUDY_FRONT, STUDY_KAPPA_T, STUDY_REL_TOL};
    use crate::report::gap::GapReport;
    let rel_tol = args.rel_tol.unwrap_or(STUDY_REL_TOL);
    let front = if args.front.is_some() { o.front } else { STUDY_FRONT };
    let fov = FovOptions { energy: o.fov_energy, rel_tol, seed: o.seed, max_rays: o.max_rays, ..FovOptions::default() };
    let mut cfg = GapConfig::new(spec.cell(), spec.material().refractive_index, aperture, front, fov);
    cfg.traced_kappa_t = args.kappa_t.clone().unwrap_or_else(|| STUDY_KAPPA_T.to_vec());
    let t0 = Instant::now();
    let result = study(&cfg, model, |stage| {
        if !quiet {
            eprintln!("[{:>5.1} s] {stage}", t0.elapsed().as_secs_f64());
        }
    })
    .context("fov-gap study")?;
    let front_label = crate::report::trace::front_name(front);
    let report = GapReport::new(
        spec.name(),
        front_label,
        rel_tol,
        o.fov_energy,
        cfg.model_samples,
        cfg.model_tol,
        &cfg.model_kappa_t,
        &result,
    );
    let mut files: Vec<(&str, Vec<u8>)> =
        vec![("fov-gap.json", serde_json::to_vec_pretty(&report).context("serializing fov-gap.json")?)];
    for (svg_name, json_name, plot) in [
        ("fov-gap-scene.svg", "fov-gap-scene.json", report.scene_plot()),
        ("fov-gap-model.svg", "fov-gap-model.json", report.model_plot()),
        ("fov-gap-aperture.svg", "fov-gap-aperture.json", report.aperture_plot()),
    ] {
        let (mut svg, mut data) = (Vec::new(), Vec::new());
        plot.write_svg(&mut svg).context("rendering plot")?;
        plot.write_json(&mut data).context("rendering plot data")?;
        files.push((svg_name, svg));
        files.push((json_name, data));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating output folder {}", dir.display()))?;
    super::atomic::write_files(dir, &files).with_context(|| format!("writing {}", dir.display()))?;
    if !quiet {
        eprintln!("study done in {:.1} s", t0.elapsed().as_secs_f64());
    }
    let _ = std::io::stdout().lock().write_all(gap_table(&report, dir).as_bytes());
    Ok(())
}

/// The study's findings as text.
fn gap_table(r: &crate::report::gap::GapReport, dir: &Path) -> String {
    let z = |d: Option<f64>| d.map_or("∞".to_string(), |z| format!("{z:.0} mm"));
    let mut s = format!(
        "lensmold trace --study fov-gap: {} (model {}, {} front, FOV_sim at {:.0} % energy to {:.0e})\n",
        r.spec_name,
        r.model,
        r.front,
        100.0 * r.fov_energy,
        r.rel_tol
    );
    s.push_str("1. scene distance — z* where the (isoplanatic) model FOV from o equals FOV_des:\n  ");
    s.push_str(
        &r.z_star
            .iter()
            .map(|p| format!("κT {}: {}", p.kappa_t, p.z_mm.map_or("none".into(), |v| format!("{v:.0} mm"))))
            .collect::<Vec<_>>()
            .join(", "),
    );
    s.push_str("\n      κT         z   FOV_sim     model   FOV_des  (angles from o; flat at finite z is 0 by eq 1)\n");
    for t in &r.traced {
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
    for d in &r.decomposition {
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
    let best = |f: fn(&crate::report::gap::ApertureRow) -> f64| {
        r.apertures.iter().filter(|a| f(a).is_finite()).min_by(|a, b| f(a).total_cmp(&f(b)))
    };
    s.push_str("3. aperture scan (model; RMS over κT > 0 of the deviation from FOV_des):\n");
    if let Some(b) = best(|a| a.rms_increment_inf_deg) {
        s.push_str(&format!(
            "  FOV(κT) − FOV(0) at infinity: best hole {} mm, sheet {} mm, RMS {:.3}°",
            b.hole_mm, b.sheet_mm, b.rms_increment_inf_deg
        ));
    }
    if let Some(p) = r.apertures.iter().find(|a| a.hole_mm == 0.5 && a.sheet_mm == 2.0) {
        s.push_str(&format!(" (prototype 0.5 / 2 mm: {:.3}°)\n", p.rms_increment_inf_deg));
    } else {
        s.push('\n');
    }
    if let Some(b) = best(|a| a.rms_zstar_deg.unwrap_or(f64::NAN)) {
        s.push_str(&format!(
            "  FOV(κT) at z = {}: best hole {} mm, sheet {} mm, RMS {:.3}°\n",
            z(r.z_design_mm),
            b.hole_mm,
            b.sheet_mm,
            b.rms_zstar_deg.unwrap_or(f64::NAN)
        ));
    }
    if r.best_traced.len() == 2 {
        let (a, b) = (&r.best_traced[0], &r.best_traced[1]);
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
    s.push_str(&format!(
        "wrote {}/{{fov-gap.json, fov-gap-scene.svg, fov-gap-model.svg, fov-gap-aperture.svg}} (+ .json data of each plot)\n",
        dir.display()
    ));
    s
}
