//! `lensmold render` as a library: what the adaptive and the rigid arrays capture of a scene at each κT
//! ([`crate::imaging`]), reconstructed, as PNGs, the Fig-11 sheet `render.png` and `render.json` with
//! each capture's aliasing figure and contrast. No IO: returns the report, its table and the files.

use serde::Serialize;

use crate::export::png::{write_png, Channels};
use crate::imaging::raster::{across_half, reconstruct, scene_panel, sheet, Raster, SheetRow};
use crate::imaging::scene::{Decoded, SceneImage, SceneTexture, Sinusoids};
use crate::imaging::{
    apparent_frequency, default_frequencies, field as field_of, lens_count, samplings, study, ArrayPsfs, Bend,
    Captured, ImagingConfig, ImagingError, LineSpread,
};
use crate::mechanics::{ModelConfig, ModelKind};
use crate::optics::psf::Scene;
use crate::report::render::{
    ArrayRow, BendRow, ContrastRow, CurvatureRow, RegionArray, RegionRow, RenderReport, SceneRow,
};
use crate::run::{OutputFile, Progress};

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("imaging")]
    Imaging(#[source] ImagingError),
}

/// The scene a render looks at.
#[derive(Debug, Clone)]
pub enum SceneChoice {
    /// The paper's two sinusoids; a frequency left `None` gets its default ([`crate::imaging::default_frequencies`]),
    /// in cycles per degree at infinity, per mm of scene arc at a finite distance.
    TwoSinusoids { low: Option<f64>, high: Option<f64> },
    /// A user image (its file name, for the report, and its pixels).
    Image { file: String, image: Decoded },
}

/// Everything a render takes.
#[derive(Debug, Clone)]
pub struct RenderConfig {
    pub imaging: ImagingConfig,
    pub scene: SceneChoice,
    /// Width and height of every reconstruction and of `scene.png`.
    pub size: (usize, usize),
}

/// A finished render.
#[derive(Debug, Clone)]
pub struct Render {
    pub report: RenderReport,
    pub text: String,
    /// `render.json`, `render.png`, `scene.png`, then per κT the adaptive and rigid reconstructions and
    /// lens images.
    pub files: Vec<OutputFile>,
}

/// Degrees per unit of `u` at infinity (the tracer works in radians), 1 at a finite distance (mm).
pub(crate) fn unit_scale(scene: Scene) -> (f64, &'static str) {
    match scene {
        Scene::Infinite => (180.0 / std::f64::consts::PI, "deg"),
        Scene::Finite(_) => (1.0, "mm"),
    }
}

/// Pretty JSON of a report.
fn json(name: &str, report: &impl Serialize) -> OutputFile {
    OutputFile::new(name, serde_json::to_vec_pretty(report).expect("a report serializes"))
}

/// A raster as an sRGB PNG file.
pub(crate) fn png_file(name: String, r: &Raster) -> OutputFile {
    let ch = if r.channels == 1 { Channels::Grey } else { Channels::Rgb };
    let mut bytes = Vec::new();
    write_png(&mut bytes, r.width as u32, r.height as u32, ch, &r.srgb8()).expect("a raster has its own size");
    OutputFile::new(name, bytes)
}

/// Render `cfg` on the spec `name` with the deformation model `kind`. Progress: one step per traced
/// lens (the flat one and each κT's), then the images.
pub fn render(
    name: &str,
    cfg: &RenderConfig,
    kind: ModelKind,
    config: &ModelConfig,
    progress: &mut dyn Progress,
) -> Result<Render, RenderError> {
    let sweep = &cfg.imaging.sweep;
    let scene_at = sweep.fov.scene;
    let (scale, unit) = unit_scale(scene_at);
    let samps = samplings(&cfg.imaging).map_err(RenderError::Imaging)?;
    let field = field_of(&samps);
    let (width, height) = cfg.size;
    let half_across = |aspect: f64| across_half(scene_at, cfg.imaging.rows, sweep.cell.pitch(), field, aspect);
    let (texture, frequencies, scene_row) = match &cfg.scene {
        SceneChoice::TwoSinusoids { low, high } => {
            let (dl, dh) = default_frequencies(&cfg.imaging).map_err(RenderError::Imaging)?;
            let (lo, hi) = (low.map_or(dl, |f| f * scale), high.map_or(dh, |f| f * scale));
            let row = SceneRow {
                kind: "two-sinusoids".into(),
                file: None,
                width,
                height,
                channels: 1,
                field: [field.0 * scale, field.1 * scale],
                png: "scene.png".into(),
            };
            (SceneTexture::Sinusoids(Sinusoids::two(lo, hi)), Some([lo / scale, hi / scale]), row)
        }
        SceneChoice::Image { file, image } => {
            let half = half_across(image.height as f64 / image.width as f64);
            let row = SceneRow {
                kind: "image".into(),
                file: Some(file.clone()),
                width: image.width,
                height: image.height,
                channels: image.channels,
                field: [field.0 * scale, field.1 * scale],
                png: "scene.png".into(),
            };
            (SceneTexture::Image(SceneImage::new(image.clone(), field, (half, -half))), None, row)
        }
    };
    let panel_half = half_across(height as f64 / width as f64);
    let traced = lens_count(&cfg.imaging, kind).map_err(RenderError::Imaging)?;
    progress.stage("tracing PSFs", Some(traced as u64));
    let result =
        study(&cfg.imaging, kind, config, &texture, &mut |_, _, m| progress.step(m)).map_err(RenderError::Imaging)?;
    progress.stage("rendering images", Some(result.curvatures.len() as u64));
    let scene_png = scene_panel(&texture, field, (panel_half, -panel_half), width, height);
    let mut images = Vec::new();
    let mut curvatures = Vec::new();
    let mut sheet_rows = Vec::new();
    for c in &result.curvatures {
        let tag = format!("kt{}", c.kappa_t);
        let contrast = |psf: &LineSpread, step: f64| match frequencies {
            Some(fs) => fs
                .iter()
                .map(|&f| ContrastRow {
                    frequency: f,
                    kept: psf.mtf(f * scale),
                    appears_at: apparent_frequency(f * scale, step).map(|a| a / scale),
                })
                .collect(),
            None => Vec::new(),
        };
        let step = c.sampling.step();
        let mut array = |which: &str, cap: &Captured, psf: &LineSpread, rays: u64| {
            let png = format!("{which}-{tag}.png");
            let lenses_png = format!("{which}-{tag}-lenses.png");
            let recon = reconstruct(&cap.capture, &c.sampling, field, width, height);
            images.push(png_file(png.clone(), &recon));
            images.push(png_file(lenses_png.clone(), &Raster::of_capture(&cap.capture)));
            (ArrayRow { aliasing: cap.aliasing, contrast: contrast(psf, step), png, lenses_png, rays }, recon)
        };
        let centre = c.sampling.cols / 2;
        let (adaptive, ra) =
            array("adaptive", &c.adaptive, &c.adaptive_psfs.along[c.adaptive_psfs.psf_of_column[centre]], c.rays);
        let (rigid, rr) =
            array("rigid", &c.rigid, &c.rigid_psfs.along[c.rigid_psfs.psf_of_column[centre]], result.flat_rays);
        let nyquist = c.sampling.nyquist();
        let (a, b) = c.sampling.field();
        let region_psf = |p: &ArrayPsfs, i: usize| p.along[p.psf_of_column[i]].clone();
        let regions = c
            .sampling
            .regions()
            .into_iter()
            .map(|(first, last, kappa)| {
                // Interior columns of the run (the sheet's edge columns may carry the fem-strip edge lens).
                let mid = (first + last) / 2;
                let region_step = c.sampling.step_at(mid);
                let ny = 0.5 / region_step.abs();
                let of = |cap: &Captured, p: &ArrayPsfs| RegionArray {
                    aliasing: cap.aliasing_over(first, last),
                    contrast: contrast(&region_psf(p, mid), region_step),
                };
                RegionRow {
                    kind: if kappa == 0.0 { "flat" } else { "bent" }.into(),
                    columns: [first, last],
                    kappa_t: kappa * sweep.cell.thickness(),
                    step: region_step * scale,
                    nyquist: ny.is_finite().then_some(ny / scale),
                    adaptive: of(&c.adaptive, &c.adaptive_psfs),
                    rigid: of(&c.rigid, &c.rigid_psfs),
                }
            })
            .collect();
        let label = match cfg.imaging.bend {
            Bend::Uniform => format!("κT {}", c.kappa_t),
            Bend::Sharp { .. } => format!("bend κT {}", c.kappa_t),
        };
        sheet_rows.push((label, ra, rr, adaptive.aliasing, rigid.aliasing));
        curvatures.push(CurvatureRow {
            kappa_t: c.kappa_t,
            step: step * scale,
            nyquist: nyquist.is_finite().then_some(nyquist / scale),
            fov: (b - a) * scale,
            adaptive,
            rigid,
            regions,
        });
        progress.step(&format!(
            "κT {}: aliasing {:.4} adaptive, {:.4} rigid",
            c.kappa_t,
            curvatures.last().unwrap().adaptive.aliasing,
            curvatures.last().unwrap().rigid.aliasing
        ));
    }
    let caption = match frequencies {
        Some([lo, hi]) => format!("two sinusoids {lo:.3} and {hi:.3} cycles/{unit}"),
        None => format!("image over {:.2} to {:.2} {unit}", field.0 * scale, field.1 * scale),
    };
    let rows: Vec<SheetRow> = sheet_rows
        .iter()
        .map(|(label, ra, rr, aa, ar)| SheetRow::captured(label.clone(), (ra, *aa), (rr, *ar)))
        .collect();
    let sheet_png = sheet(&scene_png, &caption, &rows).expect("a sheet of its own panels is drawn");
    let report = RenderReport {
        spec_name: name.to_string(),
        model: kind.name().to_string(),
        front: sweep.front,
        rel_tol: sweep.fov.rel_tol,
        scene_distance_mm: match scene_at {
            Scene::Infinite => None,
            Scene::Finite(z) => Some(z),
        },
        unit: unit.to_string(),
        scene: scene_row,
        frequencies,
        size: [width, height],
        lenses: [cfg.imaging.cols, cfg.imaging.rows],
        bend: match cfg.imaging.bend {
            Bend::Uniform => BendRow { profile: "uniform".into(), width: 1.0 },
            Bend::Sharp { width } => BendRow { profile: "sharp".into(), width },
        },
        curvatures,
        render_png: "render.png".into(),
    };
    let mut files = vec![
        json("render.json", &report),
        OutputFile::new("render.png", sheet_png),
        png_file("scene.png".into(), &scene_png),
    ];
    files.extend(images);
    Ok(Render { text: report.table(), report, files })
}
