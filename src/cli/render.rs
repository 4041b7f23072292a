//! `lensmold render [SPEC] [--scene two-sinusoids|FILE.png] [--kappa-t LIST] [--bend uniform|sharp]
//! [-o DIR]`: what the adaptive and the rigid arrays capture of a scene as the sheet bends (the paper's
//! Fig 11), uniformly or with a sharp bend (Fig 2c). Writes
//! `render.json`, the sheet `render.png`, `scene.png` and per κT `adaptive-ktK.png`, `rigid-ktK.png`
//! (reconstructions) and `…-lenses.png` (one pixel per lens), atomically; prints a table.
//!
//! The work is [`crate::pipeline::render`]'s; this module checks the flags, reads the user's PNG, runs
//! it, draws its progress and writes its files.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};

use super::folder::OutputDir;
use super::progress::Spinner;
use super::trace::SceneDistanceArg;
use super::{CliError, SpecInput};
use crate::imaging::scene::decode_png;
use crate::imaging::{Bend, ImagingConfig};
use crate::mechanics::ModelKind;
use crate::optics::psf::Scene;
use crate::optics::FrontModel;
use crate::pipeline::render::{render, RenderConfig, SceneChoice};
use crate::spec::optics as rules;

/// The built-in κT rows: increasing curvature up to the paper's maximum.
pub const DEFAULT_KAPPA_T: [f64; 4] = [0.02, 0.04, 0.06, 0.085];
/// The built-in PSF accuracy: `FOV_sim` to 1 % with the fitted-sphere front, about 2 s a lens; at 1e-3
/// no figure moves by more than 0.002, and the front model is the larger error (README, measured).
pub const DEFAULT_REL_TOL: f64 = 1e-2;
pub const DEFAULT_FRONT: FrontModel = FrontModel::FittedSphere;
/// The largest user scene, in pixels.
pub const MAX_SCENE_PIXELS: usize = 4096 * 4096;

/// `lensmold render`: the optics settings are the spec's `[optics]` (scene distance, seed, ray budget,
/// Fresnel) but for the PSF accuracy, whose defaults are render's own (a picture needs less than a
/// FOV_sim curve); the flags override them.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// The scene: `two-sinusoids` (the paper's Fig 11 texture) or a PNG file mapped over the field the
    /// sheet covers at the highest κT
    #[arg(long, default_value = "two-sinusoids")]
    pub scene: String,
    /// Normalized curvatures κT, one row each, comma-separated (κT > -0.5) [default: 0.02,0.04,0.06,0.085]
    #[arg(long = "kappa-t", value_delimiter = ',', allow_hyphen_values = true)]
    pub kappa_t: Option<Vec<f64>>,
    /// Low frequency of the two sinusoids, cycles per degree (per mm of scene at a finite distance)
    /// [default: a quarter of the Nyquist frequency at the highest κT]
    #[arg(long, allow_hyphen_values = true)]
    pub low_frequency: Option<f64>,
    /// High frequency of the two sinusoids, same unit [default: 1.3x the Nyquist frequency at the highest
    /// κT, where the rigid array aliases it; below the flat array's]
    #[arg(long, allow_hyphen_values = true)]
    pub high_frequency: Option<f64>,
    /// Size of every reconstruction, WIDTHxHEIGHT pixels (8 to 4096 each; 264x264 is the paper's)
    #[arg(long, default_value = "264x264")]
    pub size: String,
    /// Output folder [default: output/<spec name>/render]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Front surface of the deformed lens [default: fitted-sphere]
    #[arg(long, value_enum)]
    pub front: Option<FrontModel>,
    /// Target relative accuracy of each PSF's FOV_sim [default: 1e-2]
    #[arg(long)]
    pub rel_tol: Option<f64>,
    /// Scene distance from the base in mm, or `infinity` [default: optics.scene_distance of the spec]
    #[arg(long)]
    pub scene_distance: Option<SceneDistanceArg>,
    /// Deformation model [default: the spec's mechanics.model]
    #[arg(long, value_enum)]
    pub model: Option<ModelKind>,
    /// Bend profile along the sheet: `uniform` (every lens at the row's κT) or `sharp` (the paper's Fig
    /// 2c: the middle of the sheet bent at the row's κT, flat on both sides)
    #[arg(long, value_enum, default_value = "uniform")]
    pub bend: BendArg,
    /// With --bend sharp: the share of the sheet's length that is bent, centred (0 < width <= 1; 1 is
    /// the uniform bend) [default: 1/3]
    #[arg(long)]
    pub bend_width: Option<f64>,
}

/// `--bend`: the built-in bend profiles ([`crate::imaging::Bend`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BendArg {
    Uniform,
    Sharp,
}

/// The profile `--bend` and `--bend-width` ask for, checked.
fn bend_of(args: &RenderArgs) -> anyhow::Result<Bend> {
    match (args.bend, args.bend_width) {
        (BendArg::Uniform, None) => Ok(Bend::Uniform),
        (BendArg::Uniform, Some(_)) => bail!("--bend-width: only for --bend sharp (a uniform bend bends it all)"),
        (BendArg::Sharp, w) => {
            let width = w.unwrap_or(Bend::SHARP_WIDTH);
            if !(width > 0.0 && width <= 1.0) {
                bail!("--bend-width {width}: must be a share of the sheet's length, 0 < width <= 1 (e.g. 0.333)");
            }
            Ok(Bend::Sharp { width })
        }
    }
}

/// `WxH` with each side in 8..=4096.
fn parse_size(s: &str) -> anyhow::Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--size {s}: must be WIDTHxHEIGHT in pixels, each 8 to 4096 (e.g. 264x264)");
    let (a, b) = s.split_once('x').ok_or_else(bad)?;
    let (w, h): (usize, usize) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    if !(8..=4096).contains(&w) || !(8..=4096).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn frequency(name: &str, v: Option<f64>) -> anyhow::Result<Option<f64>> {
    match v {
        Some(f) if !(f.is_finite() && f > 0.0) => {
            bail!("--{name} {f}: must be a positive frequency (cycles per degree, per mm at a finite distance)")
        }
        v => Ok(v),
    }
}

pub fn run(args: &RenderArgs, quiet: bool) -> Result<(), CliError> {
    Ok(run_checked(args, quiet)?)
}

fn run_checked(args: &RenderArgs, quiet: bool) -> anyhow::Result<()> {
    let spec = args.input.load()?;
    // Every flag checked before any work or any folder.
    let kappa_t = args.kappa_t.clone().unwrap_or_else(|| DEFAULT_KAPPA_T.to_vec());
    for &kt in &kappa_t {
        rules::kappa_t_rule(kt).map_err(|m| anyhow::anyhow!("--kappa-t {kt}: {m}"))?;
    }
    let rel_tol = args.rel_tol.unwrap_or(DEFAULT_REL_TOL);
    rules::rel_tol_rule(rel_tol).map_err(|m| anyhow::anyhow!("--rel-tol {rel_tol}: {m}"))?;
    let scene_distance = match args.scene_distance {
        Some(SceneDistanceArg(Some(z))) => {
            rules::scene_distance_rule(z, spec.array().thickness)
                .map_err(|m| anyhow::anyhow!("--scene-distance {z}: {m}"))?;
            Some(z)
        }
        Some(SceneDistanceArg(None)) => None,
        None => spec.optics().scene_distance,
    };
    let size = parse_size(&args.size)?;
    let bend = bend_of(args)?;
    if let (Bend::Sharp { .. }, Some(z)) = (bend, scene_distance) {
        let t = spec.array().thickness;
        if let Some(&kt) = kappa_t.iter().find(|&&kt| 1.0 + z * kt / t <= 0.0) {
            bail!(
                "--kappa-t {kt}: with --bend sharp and the scene {z} mm away, 1 + zκ = {:.3} <= 0 folds the scene \
                 surface in the bend while the flat parts see it upright; use κT > {:.4}, a nearer scene or --bend \
                 uniform",
                1.0 + z * kt / t,
                -t / z
            );
        }
    }
    let (low, high) =
        (frequency("low-frequency", args.low_frequency)?, frequency("high-frequency", args.high_frequency)?);
    let scene = if args.scene == "two-sinusoids" {
        SceneChoice::TwoSinusoids { low, high }
    } else {
        if low.is_some() || high.is_some() {
            bail!("--low-frequency/--high-frequency: only for --scene two-sinusoids, not a PNG scene");
        }
        let path = Path::new(&args.scene);
        let bytes = std::fs::read(path).with_context(|| {
            format!("--scene {}: reading the scene (give two-sinusoids or a PNG file)", path.display())
        })?;
        let image = decode_png(&bytes).map_err(|m| anyhow::anyhow!("--scene {}: {m}", path.display()))?;
        // 16 M pixels (4096²) in f64 linear light is ~400 MB per RGB copy, and the band split makes two.
        if image.width * image.height > MAX_SCENE_PIXELS {
            bail!(
                "--scene {}: {}x{} pixels is more than {MAX_SCENE_PIXELS} (4096x4096); scale it down (the 33 lenses \
                 see far less detail)",
                path.display(),
                image.width,
                image.height
            );
        }
        SceneChoice::Image { file: path.file_name().map_or(args.scene.clone(), |n| n.to_string_lossy().into()), image }
    };
    let mut optics = spec.optics().clone();
    optics.kappa_t = kappa_t;
    optics.rel_tol = rel_tol;
    optics.scene_distance = scene_distance;
    optics.front = args.front.unwrap_or(DEFAULT_FRONT);
    // The render states its own accuracy (--front, --rel-tol: measured against the exact front in the
    // README), so the trace's degree budget, which asks for far finer sampling of the small footprints
    // at a finite scene distance, does not apply.
    optics.fov_budget = None;
    let sweep = spec.sweep_config(&optics);
    if sweep.fov.scene == Scene::Infinite && sweep.kappa_t.iter().all(|&k| k == 0.0) {
        bail!("--kappa-t: a flat sheet looking at infinity sees one direction; give at least one κT other than 0");
    }
    let (spec_model, config) = spec.model().context("mechanics model")?;
    let kind = args.model.unwrap_or(spec_model);
    let a = spec.array();
    let cfg = RenderConfig {
        imaging: ImagingConfig { sweep, cols: a.cols as usize, rows: a.rows as usize, bend },
        scene,
        size,
    };
    let dir =
        OutputDir::prepare(&args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()).join("render")))?;
    let mut progress = Spinner::new(quiet);
    let t0 = Instant::now();
    let result = render(spec.name(), &cfg, kind, &config, &mut progress);
    progress.finish();
    let run = result?;
    if !quiet {
        eprintln!("rendered in {:.1} s", t0.elapsed().as_secs_f64());
    }
    super::atomic::write_files(&dir, &run.files, &mut progress)?;
    let names: Vec<&str> = run.files.iter().take(3).map(|f| f.name.as_str()).collect();
    let line =
        format!("wrote {}/{{{}}} and {} capture PNGs\n", dir.path().display(), names.join(", "), run.files.len() - 3);
    let _ = std::io::stdout().lock().write_all((run.text + &line).as_bytes());
    Ok(())
}
