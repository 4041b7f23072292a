//! `lensmold trace [SPEC] [--kappa-t LIST] [--json]`: the optics of one lens of the array across a
//! range of sheet curvatures — the paper's closed forms next to the exact traced `FOV_sim` — plus the
//! flat lens's focus figures. Writes `trace.json`, `fov.svg`/`fov.json` (Figs 6 and 9) and
//! `psf.svg`/`psf.json` (Fig 8), and the deformation (`--model`, default the spec's
//! `mechanics.model`): `mechanics.json`, `section.svg` (Fig 7), `profiles.svg`, `r_prime.svg` (each
//! with its `.json`), atomically into the output folder; prints a table, or with `--json` the same
//! document as `trace.json` on stdout. `psf-cross.svg`/`.json` is the PSF across the bend.
//!
//! The work is [`crate::pipeline::trace`]'s; this module resolves the flags over the spec, runs it,
//! draws its progress, writes its files and prints its text.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;

use super::folder::OutputDir;
use super::progress::Spinner;
use super::{CliError, SpecInput};
use crate::mechanics::ModelKind;
use crate::optics::gap::{traced_points, GapConfig, STUDY_FRONT, STUDY_KAPPA_T, STUDY_REL_TOL};
use crate::optics::psf::{FovOptions, Scene};
use crate::optics::sweep::SweepConfig;
use crate::optics::FrontModel;
use crate::pipeline::trace;
use crate::report::trace::front_label;
use crate::run::{OutputFile, Progress};
use crate::spec::{OpticsSpec, Spec};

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

/// An accuracy budget on the command line: degrees of `FOV_sim`, or `none`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BudgetArg(pub Option<f64>);

impl std::str::FromStr for BudgetArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "none" {
            return Ok(Self(None));
        }
        s.parse::<f64>().map(|b| Self(Some(b))).map_err(|_| format!("{s:?} is neither degrees of FOV_sim nor \"none\""))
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
    /// Print the JSON report (trace.json) on stdout instead of the table; the files are written either
    /// way. The sweep only: --convergence and --study print their tables.
    #[arg(long)]
    pub json: bool,
    /// Output folder [default: output/<spec name>/trace]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Accuracy budget of FOV_sim in degrees, or `none`: the cheapest front and ray sampling whose
    /// measured errors fit are chosen per κT and reported (`methods` in trace.json)
    /// [default: optics.fov_budget of the spec; built in: 0.05; none if --front or --rel-tol is given]
    #[arg(long)]
    pub fov_budget: Option<BudgetArg>,
    /// Front surface of the deformed lens, instead of the budget's choice
    /// [default: optics.front of the spec; built in: exact]
    #[arg(long, value_enum)]
    pub front: Option<FrontModel>,
    /// Also trace FOV_sim with the other front surface (shows the fitted sphere's error); the sweep only.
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
    /// Instead of the sweep: the convergence study of FOV_sim with ray count at each --kappa-t (six
    /// fixed levels against a reference two levels finer, ~1 G rays per κT whatever --rel-tol, which
    /// only marks the first level within it); writes convergence.json, convergence.svg and its data
    /// convergence-plot.json. About 5 minutes per κT with the exact front (the built-in default);
    /// --front fitted-sphere traces the same rays over 10x faster.
    #[arg(long)]
    pub convergence: bool,
    /// Deformation model [default: the spec's mechanics.model, fem-cell]
    #[arg(long, value_enum)]
    pub model: Option<ModelKind>,
    /// Instead of the sweep, a study. `fov-gap`: FOV_sim against FOV_des by scene distance, the
    /// two-stop model at infinity and an aperture scan; writes fov-gap.json and
    /// fov-gap-{scene,model,aperture}.svg (+ .json). It traces --kappa-t (default 0,0.05,0.085) with
    /// --rel-tol (default 3e-3) and --front (default fitted-sphere) — its own defaults, not the spec's
    /// [optics] ones, to run in about 25 s; --scene-distance is ignored (it scans distances).
    #[arg(long, value_enum)]
    pub study: Option<StudyArg>,
}

impl TraceArgs {
    /// The optics settings in force: the spec's `[optics]` with the flags given on the command line
    /// applied over it, each flag checked by the spec's own rule; a flag that breaks one is an error
    /// naming it.
    pub fn resolve(&self, spec: &Spec) -> anyhow::Result<OpticsSpec> {
        use crate::spec::optics as rules;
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
        let fov_budget = match self.fov_budget {
            Some(BudgetArg(Some(b))) => {
                flag("fov-budget", b.to_string(), rules::fov_budget_rule(b))?;
                Some(b)
            }
            Some(BudgetArg(None)) => None,
            None if self.front.is_some() || self.rel_tol.is_some() => None,
            None => o.fov_budget,
        };
        let max_rays = self.max_rays.unwrap_or(o.max_rays);
        if max_rays == 0 {
            anyhow::bail!("--max-rays 0: must be a whole number >= 1 (the ray budget of one FOV_sim)");
        }
        Ok(OpticsSpec {
            kappa_t,
            scene_distance,
            fov_energy,
            rel_tol,
            front: self.front.unwrap_or(o.front),
            seed: self.seed.unwrap_or(o.seed),
            max_rays,
            fresnel: self.fresnel.unwrap_or(o.fresnel),
            fov_budget,
        })
    }
}

pub fn run(args: &TraceArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    let optics = args.resolve(&spec)?;
    // Before the work: a folder that cannot take the outputs fails now, not after the tracing.
    let dir =
        OutputDir::prepare(&args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()).join("trace")))
            .map_err(anyhow::Error::from)?;
    let (spec_model, config) = spec.model().context("mechanics model")?;
    let kind = args.model.unwrap_or(spec_model);
    let cfg = SweepConfig { compare_fronts: args.compare_fronts, ..spec.sweep_config(&optics) };
    let mut progress = Spinner::new(quiet);
    let t0 = Instant::now();
    if args.convergence {
        let what = format!(
            "lensmold trace --convergence: {}, {} front",
            count(cfg.kappa_t.len(), "κT value"),
            cfg.front.name()
        );
        progress.note(&estimate_line(&what, trace::convergence_estimate(&cfg, kind, &config)));
        let result = trace::convergence(&cfg, kind, &config, &mut progress);
        progress.finish();
        let run = result.map_err(anyhow::Error::from)?;
        write(&dir, &run.files, &mut progress)?;
        print(run.text.as_bytes());
    } else if let Some(StudyArg::FovGap) = args.study {
        // The study's own defaults where no flag is given (see --study), not the spec's [optics].
        let fov = FovOptions { rel_tol: args.rel_tol.unwrap_or(STUDY_REL_TOL), scene: Scene::Infinite, ..cfg.fov };
        let gap = GapConfig {
            traced_kappa_t: args.kappa_t.clone().unwrap_or_else(|| STUDY_KAPPA_T.to_vec()),
            ..GapConfig::new(cfg.cell, cfg.eta, cfg.aperture, args.front.unwrap_or(STUDY_FRONT), fov)
        };
        let what = format!(
            "lensmold trace --study fov-gap: {} to {:e} relative, {} front",
            count(traced_points(&gap) as usize, "traced point"),
            gap.fov.rel_tol,
            gap.front.name()
        );
        progress.note(&estimate_line(&what, trace::fov_gap_estimate(&gap, kind, &config)));
        let result = trace::fov_gap(spec.name(), &gap, kind, &config, &mut progress);
        progress.finish();
        let run = result.map_err(anyhow::Error::from)?;
        write(&dir, &run.files, &mut progress)?;
        if !quiet {
            eprintln!("study done in {:.1} s", t0.elapsed().as_secs_f64());
        }
        print((run.text + &wrote(dir.path(), &run.files)).as_bytes());
    } else {
        let what = match cfg.budget_deg {
            Some(b) => format!(
                "lensmold trace: {} within {b}° of FOV_sim (front and sampling chosen per κT)",
                count(cfg.kappa_t.len(), "κT value")
            ),
            None => format!(
                "lensmold trace: {} to {:e} relative, {} front",
                count(cfg.kappa_t.len(), "κT value"),
                cfg.fov.rel_tol,
                cfg.front.name()
            ),
        };
        progress.note(&estimate_line(&what, trace::sweep_estimate(&cfg, kind, &config)));
        let result = trace::sweep(spec.name(), &cfg, kind, &config, &mut progress);
        progress.finish();
        let run = result.map_err(anyhow::Error::from)?;
        if !quiet {
            let rays: u64 = run.report.curves.iter().map(|c| c.fov_sim_rays).sum();
            eprintln!(
                "traced {rays} rays in {:.1} s ({} front)",
                t0.elapsed().as_secs_f64(),
                front_label(run.report.front)
            );
        }
        write(&dir, &run.files, &mut progress)?;
        if args.json {
            print(&[run.json(), b"\n"].concat());
        } else {
            print((run.text + &wrote(dir.path(), &run.files)).as_bytes());
        }
    }
    Ok(())
}

/// Write `files` into `dir` as one set ([`super::atomic`]); its errors name the file.
fn write(dir: &OutputDir, files: &[OutputFile], progress: &mut dyn Progress) -> anyhow::Result<()> {
    Ok(super::atomic::write_files(dir, files, progress)?)
}

/// Print on stdout; a closed pipe (`lensmold trace | head`) is not an error worth a message.
fn print(bytes: &[u8]) {
    let _ = std::io::stdout().lock().write_all(bytes);
}

/// The closing line: `wrote DIR/{trace.json, fov.svg, ...} (+ .json data of each plot)`, naming every
/// file but the JSON beside each plot.
fn wrote(dir: &Path, files: &[OutputFile]) -> String {
    let plot_data = |f: &OutputFile| {
        f.name.strip_suffix(".json").is_some_and(|stem| files.iter().any(|g| g.name == format!("{stem}.svg")))
    };
    let names: Vec<&str> = files.iter().filter(|f| !plot_data(f)).map(|f| f.name.as_str()).collect();
    format!("wrote {}/{{{}}} (+ .json data of each plot)\n", dir.display(), names.join(", "))
}

/// The up-front line of a run: `what` it traces, how long that typically takes and, when the ray
/// budget allows much more, how long it could take.
fn estimate_line(what: &str, e: trace::Estimate) -> String {
    let mut line = format!("{what}: typically {} on 2 cores", duration(e.typical_s));
    if let Some(most) = e.at_most_s.filter(|&m| m > 2.0 * e.typical_s) {
        line += &format!(", up to {} if FOV_sim converges slowly (within --max-rays)", duration(most));
    }
    line
}

/// A rough duration: whole seconds below 90 s, minutes below 90 min, hours with one decimal above.
fn duration(seconds: f64) -> String {
    if seconds < 90.0 {
        format!("{:.0} s", seconds.max(1.0))
    } else if seconds < 5400.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

/// `n` and `noun`, plural unless `n` is 1.
fn count(n: usize, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}
