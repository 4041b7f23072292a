//! What the sheet camera sees: each lens's pixel is the scene weighted by that lens's object-side PSF
//! (the paper's Fig 11 model), for the adaptive array (each lens's PSF at its own curvature) and the
//! rigid one (the flat lens's PSF at every curvature, the paper's Fig 10 model), then reconstructed
//! as the paper does it (each value projected along its principal ray onto the scene surface and
//! interpolated bicubically), with the aliasing figure and the contrast kept at each scene frequency.
//!
//! Above optics: it calls [`crate::optics`] and never the reverse; no IO.
//!
//! Model (stated choices):
//! - Scene coordinates are the PSF's ([`crate::optics::psf`]): along the bend `u` is the angle ψ from
//!   the centre of curvature `o` (rad) for a scene at infinity, the arc on the concentric scene surface
//!   (mm) at a finite distance `z`; across the bend `y` is the angle φ (rad) at infinity, mm at `z`.
//! - Uniform bend κ: lens column `i` (arc `xᵢ = (i − (N−1)/2)w` on the base) looks along its principal
//!   ray at `uᵢ = κxᵢ` (eq 1–2) at infinity, `uᵢ = xᵢ(1 + zκ)` at `z`; row `j` at `yⱼ = ((M−1)/2 − j)w` at
//!   `z` and `yⱼ = 0` at infinity (the sheet is flat across the bend: every row looks the same way).
//! - A bend profile κ(s) ([`Bend`]; the sharp bend of the paper's Fig 2c): there is no one centre of
//!   curvature, so the scene surface is the base's parallel curve at distance `z` along each lens's
//!   normal (for a uniform bend, the concentric surface above). Lens `i`'s normal is turned by
//!   `θᵢ = ∫₀^xᵢ κ ds` and `u` is the arc of that surface, `uᵢ = ∫₀^xᵢ (1 + zκ) ds = xᵢ + zθᵢ` (at infinity
//!   the direction `θᵢ`); the surface folds where `1 + zκ < 0`, which the CLI refuses for a sharp bend.
//!   Each lens's PSF is its uniform-bend PSF at its own κ(sᵢ) (adaptive; rigid: the flat lens's), laid
//!   on that surface about its principal ray: over a footprint the parallel curve is taken as the
//!   local concentric one, and a lens at the hinge as a cell of a uniform bend (the transition's own
//!   mechanics is not modelled). The built-in profiles are piecewise constant, so every distinct
//!   κ(sᵢ) is traced exactly (no quantisation): a sharp bend costs what a uniform one does.
//! - The 2-D PSF is taken separable, `P(u, y) ∝ P_along(u)·P_across(y)`, from the tracer's two line
//!   scans, and normalised to unit energy: a constant scene gives a constant image whatever the lens's
//!   throughput (as a flat-field calibration would).
//! - Aliasing figure: the scene is split at each lens's local Nyquist frequency `1/(2|Δuᵢ|)` along the
//!   bend, `Δuᵢ` the wider of its two gaps to its neighbours' principal rays (a uniform bend: `Δu`
//!   everywhere), into an in-band and an out-of-band part; by linearity the lens's value is the sum of
//!   their captures, and the out-of-band part's capture is all false signal (it lands at its alias
//!   `|f − k/Δu|`). The figure is its share of the captured signal energy (mean removed; luminance for
//!   colour), `E_out/(E_in + E_out)`, over the sheet or over one region of a profile
//!   ([`Captured::aliasing_over`]). Across the bend both arrays sample alike (the sheet stays flat), so
//!   the split is along the bend only.

pub mod raster;
pub mod scene;

use crate::mechanics::{build_model, FemOptions, FemStrip, MechanicsError, Memoized, ModelConfig, ModelKind};
use crate::optics::psf::{fov_sim, trapezoid_weights, Psf, Scene};
use crate::optics::sweep::{self, SweepConfig};
use crate::optics::OpticsError;
use rayon::prelude::*;
use scene::{luminance, SceneTexture};

/// Why an image cannot be rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImagingError {
    #[error("tracing the PSFs")]
    Optics(#[source] OpticsError),
    #[error("deformation model")]
    Mechanics(#[source] MechanicsError),
    #[error("the PSF at κT = {kappa_t} has no energy along the {axis}")]
    NoLight { kappa_t: f64, axis: &'static str },
    #[error("a scene at infinity seen by a flat sheet is one direction: give at least one κT other than 0")]
    NoField,
}

/// A line spread as quadrature: `∫ g(u) P(u) du / ∫P ≈ Σ weights[k]·g(coords[k])`, only points with
/// weight kept.
#[derive(Debug, Clone, PartialEq)]
pub struct LineSpread {
    pub coords: Vec<f64>,
    pub weights: Vec<f64>,
}

impl LineSpread {
    /// The traced PSF's trapezoid quadrature, normalised to unit energy; `None` if it has no energy.
    pub fn from_psf(psf: &Psf) -> Option<Self> {
        let tw = trapezoid_weights(&psf.coords);
        let (mut coords, mut weights) = (Vec::new(), Vec::new());
        for ((&u, &t), &p) in psf.coords.iter().zip(&tw).zip(&psf.power) {
            if t * p > 0.0 {
                coords.push(u);
                weights.push(t * p);
            }
        }
        let total: f64 = weights.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return None;
        }
        weights.iter_mut().for_each(|w| *w /= total);
        Some(Self { coords, weights })
    }

    /// A perfect pinhole (the ideal sampler of the tests).
    pub fn delta() -> Self {
        Self { coords: vec![0.0], weights: vec![1.0] }
    }

    /// The same spread seen from the other side (`u → −u`): the mirror-image lens's.
    pub fn mirrored(&self) -> Self {
        Self {
            coords: self.coords.iter().rev().map(|u| -u).collect(),
            weights: self.weights.iter().rev().copied().collect(),
        }
    }

    /// The modulation kept at frequency `f` (cycles per unit of `u`): `|Σ wₖ e^{2πi f uₖ}|`.
    pub fn mtf(&self, f: f64) -> f64 {
        let (mut re, mut im) = (0.0, 0.0);
        for (&u, &w) in self.coords.iter().zip(&self.weights) {
            let (s, c) = (std::f64::consts::TAU * f * u).sin_cos();
            re += w * c;
            im += w * s;
        }
        re.hypot(im)
    }
}

/// The bend profile along the sheet, `κ(s) = κ·shape(s)` with `s` the arc from the sheet's centre on the
/// base and `κ` the curvature a render row names (its peak).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bend {
    /// `κ(s) = κ` over the whole sheet (the paper's Fig 2b).
    Uniform,
    /// The paper's Fig 2c: `κ(s) = κ` over the middle `width` share of the sheet's length `cols·w`, flat
    /// (`κ = 0`) outside — a hinge between two flat parts. `width` in `(0, 1]`; 1 is the uniform bend.
    Sharp { width: f64 },
}

impl Bend {
    /// The default share of the sheet a sharp bend bends: its middle third.
    pub const SHARP_WIDTH: f64 = 1.0 / 3.0;

    /// Half the bent length on a sheet of `length` (infinite for a uniform bend).
    fn half_bent(&self, length: f64) -> f64 {
        match *self {
            Bend::Uniform => f64::INFINITY,
            Bend::Sharp { width } => 0.5 * width * length,
        }
    }

    /// The local curvature `κ(s)` at arc `s` from the centre.
    pub fn kappa_at(&self, s: f64, length: f64, kappa: f64) -> f64 {
        if s.abs() <= self.half_bent(length) {
            kappa
        } else {
            0.0
        }
    }

    /// The profile at each of `cols` lens centres of pitch `pitch` for the peak `peak` (a curvature or a
    /// κT: the profile scales it), in column order.
    pub fn local(&self, cols: usize, pitch: f64, peak: f64) -> Vec<f64> {
        let (cx, length) = (0.5 * (cols as f64 - 1.0), cols as f64 * pitch);
        (0..cols).map(|i| self.kappa_at((i as f64 - cx) * pitch, length, peak)).collect()
    }

    /// The normal's turn from the centre's, `θ(s) = ∫₀ˢ κ ds` (closed form: the profile is piecewise
    /// constant).
    pub fn angle_at(&self, s: f64, length: f64, kappa: f64) -> f64 {
        let a = self.half_bent(length);
        kappa * s.clamp(-a, a)
    }
}

/// Where the lenses look: each column's principal-ray coordinate on the scene surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    pub cols: usize,
    pub rows: usize,
    /// `u` of each column's principal ray (module doc: angle at infinity, arc of the scene surface at `z`).
    pub u: Vec<f64>,
    /// Each column's local curvature κ(sᵢ) (1/mm).
    pub kappa: Vec<f64>,
    /// `y` of row 0 (the top row) and the step down the rows (`≤ 0`).
    pub y0: f64,
    pub dy: f64,
}

impl Sampling {
    /// The `cols × rows` array of pitch `w` bent uniformly to `κ`, the scene where `scene` says.
    pub fn uniform(cols: usize, rows: usize, pitch: f64, kappa: f64, scene: Scene) -> Self {
        Self::bent(cols, rows, pitch, Bend::Uniform, kappa, scene)
    }

    /// The array bent to the profile `bend` of peak `κ`. Column `i` sits at arc `xᵢ = (i − (N−1)/2)w`
    /// on the base, its normal turned by `θᵢ = ∫₀^xᵢ κ ds`; the scene surface is the base's parallel
    /// curve at distance `z` along the normals, so its arc is `∫(1 + zκ) ds` and `uᵢ = xᵢ + zθᵢ` (at
    /// infinity `uᵢ = θᵢ`, the direction). A uniform bend gives eq 1–2's concentric surface, `uᵢ =
    /// xᵢ(1 + zκ)`.
    pub fn bent(cols: usize, rows: usize, pitch: f64, bend: Bend, kappa: f64, scene: Scene) -> Self {
        let (cx, cy) = (0.5 * (cols as f64 - 1.0), 0.5 * (rows as f64 - 1.0));
        let length = cols as f64 * pitch;
        let x = |i: usize| (i as f64 - cx) * pitch;
        let (u, dy) = match scene {
            Scene::Infinite => ((0..cols).map(|i| bend.angle_at(x(i), length, kappa)).collect(), 0.0),
            Scene::Finite(z) => {
                ((0..cols).map(|i| x(i) + z * bend.angle_at(x(i), length, kappa)).collect::<Vec<f64>>(), -pitch)
            }
        };
        Self { cols, rows, u, kappa: bend.local(cols, pitch, kappa), y0: -cy * dy, dy }
    }

    pub fn u(&self, i: usize) -> f64 {
        self.u[i]
    }

    pub fn y(&self, j: usize) -> f64 {
        self.y0 + j as f64 * self.dy
    }

    /// The local sampling interval of column `i`: the wider of its gaps to its neighbours (signed as
    /// `u` runs; one side at the ends, 0 for a single lens). The wider gap is the one the lens's
    /// neighbourhood is sampled no finer than.
    pub fn step_at(&self, i: usize) -> f64 {
        let left = (i > 0).then(|| self.u[i] - self.u[i - 1]);
        let right = (i + 1 < self.cols).then(|| self.u[i + 1] - self.u[i]);
        match (left, right) {
            (Some(a), Some(b)) => {
                if b.abs() > a.abs() {
                    b
                } else {
                    a
                }
            }
            (a, b) => a.or(b).unwrap_or(0.0),
        }
    }

    /// The widest local interval (signed; 0 flat at infinity, where every lens looks the same way).
    pub fn step(&self) -> f64 {
        (0..self.cols).map(|i| self.step_at(i)).fold(0.0, |a, b| if b.abs() > a.abs() { b } else { a })
    }

    /// The local Nyquist frequency of column `i`, `1/(2|Δuᵢ|)` (cycles per unit of `u`; infinite where
    /// its neighbours look the same way).
    pub fn nyquist_at(&self, i: usize) -> f64 {
        0.5 / self.step_at(i).abs()
    }

    /// The array's lowest local Nyquist frequency along the bend.
    pub fn nyquist(&self) -> f64 {
        0.5 / self.step().abs()
    }

    /// The field along the bend the lenses cover, half a local step beyond the outer principal rays.
    pub fn field(&self) -> (f64, f64) {
        let (a, b) = (self.u(0), self.u(self.cols - 1));
        let (ha, hb) = (0.5 * self.step_at(0).abs(), 0.5 * self.step_at(self.cols - 1).abs());
        if a <= b {
            (a - ha, b + hb)
        } else {
            (b - hb, a + ha)
        }
    }

    /// The runs of columns at one local curvature, in order: `(first, last, κ)`.
    pub fn regions(&self) -> Vec<(usize, usize, f64)> {
        let mut out: Vec<(usize, usize, f64)> = Vec::new();
        for (i, &k) in self.kappa.iter().enumerate() {
            match out.last_mut() {
                Some(r) if r.2 == k => r.1 = i,
                _ => out.push((i, i, k)),
            }
        }
        out
    }
}

/// The PSFs of one array at one curvature: one along the bend per column (`along[psf_of_column[i]]`)
/// and the one across it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayPsfs {
    pub along: Vec<LineSpread>,
    pub psf_of_column: Vec<usize>,
    pub across: LineSpread,
}

impl ArrayPsfs {
    /// Every lens alike.
    pub fn uniform(cols: usize, along: LineSpread, across: LineSpread) -> Self {
        Self { along: vec![along], psf_of_column: vec![0; cols], across }
    }
}

/// A captured image: one value per lens and channel, linear intensity, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    pub cols: usize,
    pub rows: usize,
    pub channels: usize,
    /// `values[(j·cols + i)·channels + c]`.
    pub values: Vec<f64>,
}

impl Capture {
    pub fn get(&self, i: usize, j: usize, c: usize) -> f64 {
        self.values[(j * self.cols + i) * self.channels + c]
    }

    /// Energy of the luminance about its mean.
    pub fn energy(&self) -> f64 {
        self.energy_over(0, self.cols - 1)
    }

    /// Energy of the luminance about its mean over columns `first..=last`.
    pub fn energy_over(&self, first: usize, last: usize) -> f64 {
        let y: Vec<f64> = (0..self.rows)
            .flat_map(|j| (first..=last).map(move |i| (i, j)))
            .map(|(i, j)| luminance(&self.values[(j * self.cols + i) * self.channels..][..self.channels]))
            .collect();
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        y.iter().map(|v| (v - mean).powi(2)).sum()
    }

    fn add(&self, o: &Capture) -> Capture {
        Capture { values: self.values.iter().zip(&o.values).map(|(a, b)| a + b).collect(), ..self.clone() }
    }
}

/// The pixel of lens `(i, j)`: the scene weighted by its PSF around its principal ray.
fn pixel(scene: &SceneTexture, sampling: &Sampling, psfs: &ArrayPsfs, i: usize, j: usize, out: &mut [f64]) {
    scene.weighted(&psfs.along[psfs.psf_of_column[i]], &psfs.across, sampling.u(i), sampling.y(j), out);
}

/// The pixel of every lens.
pub fn capture(scene: &SceneTexture, sampling: &Sampling, psfs: &ArrayPsfs) -> Capture {
    let ch = scene.channels();
    let mut values = vec![0.0; sampling.cols * sampling.rows * ch];
    // Row by row in parallel: each pixel is its own sum, so the values do not depend on the threads.
    values.par_chunks_mut(sampling.cols * ch).enumerate().for_each(|(j, row)| {
        for (i, out) in row.chunks_mut(ch).enumerate() {
            pixel(scene, sampling, psfs, i, j, out);
        }
    });
    Capture { cols: sampling.cols, rows: sampling.rows, channels: ch, values }
}

/// A capture with its aliasing figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Captured {
    pub capture: Capture,
    /// The capture of the scene's part above each lens's local Nyquist frequency: all false signal.
    pub alias: Capture,
    /// Share of the captured signal energy that is alias (module doc), in `[0, 1]`.
    pub aliasing: f64,
}

impl Captured {
    /// The aliasing figure over columns `first..=last` (a region of one local curvature).
    pub fn aliasing_over(&self, first: usize, last: usize) -> f64 {
        let inband = Capture {
            values: self.capture.values.iter().zip(&self.alias.values).map(|(c, a)| c - a).collect(),
            ..self.capture.clone()
        };
        let (ea, eb) = (inband.energy_over(first, last), self.alias.energy_over(first, last));
        if ea + eb > 0.0 {
            eb / (ea + eb)
        } else {
            0.0
        }
    }
}

/// Local Nyquist frequencies this close (relative) share one band split: they differ by rounding of the
/// principal-ray sums only, and no scene has detail in so thin a band.
const NYQUIST_MATCH: f64 = 1e-9;

/// Capture `scene` and measure its aliasing: each lens's value is the sum of its captures of the
/// scene's part below and above that lens's local Nyquist frequency ([`Sampling::nyquist_at`]; one
/// split per distinct value, a uniform bend has one).
pub fn capture_with_aliasing(scene: &SceneTexture, sampling: &Sampling, psfs: &ArrayPsfs) -> Captured {
    let ch = scene.channels();
    let mut splits: Vec<(f64, SceneTexture, SceneTexture)> = Vec::new();
    let n = sampling.cols * sampling.rows * ch;
    let (mut inband, mut outband) = (vec![0.0; n], vec![0.0; n]);
    // Column i's split of the scene at its Nyquist frequency (one per distinct frequency).
    let mut split_of = Vec::with_capacity(sampling.cols);
    for i in 0..sampling.cols {
        let nyq = sampling.nyquist_at(i);
        let k = match splits.iter().position(|s| s.0 == nyq || (s.0 - nyq).abs() <= NYQUIST_MATCH * nyq) {
            Some(k) => k,
            None => {
                let (a, b) = scene.split(nyq);
                splits.push((nyq, a, b));
                splits.len() - 1
            }
        };
        split_of.push(k);
    }
    // Row by row in parallel: each pixel is its own sum, so the values do not depend on the threads.
    let row_len = sampling.cols * ch;
    inband.par_chunks_mut(row_len).zip(outband.par_chunks_mut(row_len)).enumerate().for_each(|(j, (a, b))| {
        for (i, (a, b)) in a.chunks_mut(ch).zip(b.chunks_mut(ch)).enumerate() {
            pixel(&splits[split_of[i]].1, sampling, psfs, i, j, a);
            pixel(&splits[split_of[i]].2, sampling, psfs, i, j, b);
        }
    });
    let a = Capture { cols: sampling.cols, rows: sampling.rows, channels: ch, values: inband };
    let b = Capture { values: outband, ..a.clone() };
    let (ea, eb) = (a.energy(), b.energy());
    let aliasing = if ea + eb > 0.0 { eb / (ea + eb) } else { 0.0 };
    Captured { capture: a.add(&b), alias: b, aliasing }
}

/// Where a scene frequency lands on the samples: itself below Nyquist, else its alias `|f − k/Δu|`
/// (the sampling theorem). `None` when the lenses all look the same way (`Δu = 0`).
pub fn apparent_frequency(f: f64, du: f64) -> Option<f64> {
    if du == 0.0 {
        return None;
    }
    let fs = 1.0 / du.abs();
    Some((f - (f / fs).round() * fs).abs())
}

/// What an imaging study needs, as plain values (the check calls [`study`] with a design's).
#[derive(Debug, Clone)]
pub struct ImagingConfig {
    /// The lens, aperture, κT list, front model and PSF accuracy (`fov`) of the tracer.
    pub sweep: SweepConfig,
    /// Lenses along the bend (columns) and across it (rows).
    pub cols: usize,
    pub rows: usize,
    /// The bend profile each κT of `sweep.kappa_t` is the peak of.
    pub bend: Bend,
}

/// One curvature: the sampling, both arrays' PSFs and captures.
#[derive(Debug, Clone)]
pub struct CurvatureImages {
    pub kappa_t: f64,
    pub sampling: Sampling,
    pub adaptive_psfs: ArrayPsfs,
    pub rigid_psfs: ArrayPsfs,
    pub adaptive: Captured,
    pub rigid: Captured,
    /// Rays the adaptive PSFs cost (the rigid one is the flat lens's, traced once).
    pub rays: u64,
}

/// The whole study: every κT of `cfg.sweep.kappa_t`.
#[derive(Debug, Clone)]
pub struct Study {
    pub curvatures: Vec<CurvatureImages>,
    /// Rays of the flat lens's PSFs (the rigid array's).
    pub flat_rays: u64,
}

/// The PSFs the tracer gives for one traced κT, as line spreads.
fn spreads(p: &sweep::CurvePoint) -> Result<(LineSpread, LineSpread), ImagingError> {
    let along = LineSpread::from_psf(&p.sim.psf).ok_or(ImagingError::NoLight { kappa_t: p.kappa_t, axis: "bend" })?;
    let across =
        LineSpread::from_psf(&p.psf_cross).ok_or(ImagingError::NoLight { kappa_t: p.kappa_t, axis: "cross" })?;
    Ok((along, across))
}

/// The sampling of every κT of `cfg` (its bend profile at that peak), checked to cover a field.
pub fn samplings(cfg: &ImagingConfig) -> Result<Vec<(f64, Sampling)>, ImagingError> {
    let (w, t) = (cfg.sweep.cell.pitch(), cfg.sweep.cell.thickness());
    let s: Vec<(f64, Sampling)> = cfg
        .sweep
        .kappa_t
        .iter()
        .map(|&kt| (kt, Sampling::bent(cfg.cols, cfg.rows, w, cfg.bend, kt / t, cfg.sweep.fov.scene)))
        .collect();
    if s.iter().all(|(_, s)| s.step() == 0.0) {
        return Err(ImagingError::NoField);
    }
    Ok(s)
}

/// The sampling with the widest local step (the highest |κT|): it sets the frequencies.
pub fn widest(samplings: &[(f64, Sampling)]) -> &Sampling {
    samplings.iter().map(|s| &s.1).fold(&samplings[0].1, |a, b| if b.step().abs() > a.step().abs() { b } else { a })
}

/// The field every image is drawn over: the union of every κT's (the widest bend covers the most).
pub fn field(samplings: &[(f64, Sampling)]) -> (f64, f64) {
    samplings.iter().map(|s| s.1.field()).fold((f64::INFINITY, f64::NEG_INFINITY), |a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// The built-in two-sinusoid frequencies `(low, high)` for `cfg`, in the tracer's units (cycles per rad
/// at infinity, per mm at a finite distance), that make the paper's point for the sampling at hand:
/// with `N` the lowest local Nyquist frequency at the widest step (the highest |κT|, where the sheet
/// is bent), the high one at `1.3 N` — above it, so the rigid array aliases it to `0.7 N` — unless that
/// is not below the flat array's Nyquist (finite distance, small `zκ`), then halfway (in ratio) between
/// the two; the low one at `N/4`, well below, reproduced by both. The check's scene:
/// `Sinusoids::two(low, high)`.
pub fn default_frequencies(cfg: &ImagingConfig) -> Result<(f64, f64), ImagingError> {
    let n = widest(&samplings(cfg)?).nyquist();
    let flat = match cfg.sweep.fov.scene {
        Scene::Infinite => f64::INFINITY,
        Scene::Finite(_) => 0.5 / cfg.sweep.cell.pitch(),
    };
    let high = if 1.3 * n < flat { 1.3 * n } else { (n * flat).sqrt() };
    Ok((0.25 * n, high))
}

/// The κT values `study` traces — the flat lens's (0) first, then each distinct local κT of the
/// profile at every κT of `cfg` in order — and those of the `fem-strip` edge lens (distinct non-zero κT
/// of column 0). Local κT is the profile applied to the row's κT itself (not κ·T back from κ), so a
/// uniform bend traces exactly the κT asked for.
fn lenses_to_trace(cfg: &ImagingConfig, kind: ModelKind) -> (Vec<f64>, Vec<f64>) {
    let mut traced: Vec<f64> = vec![0.0];
    let mut edges: Vec<f64> = Vec::new();
    for &peak in &cfg.sweep.kappa_t {
        for (i, kt) in cfg.bend.local(cfg.cols, cfg.sweep.cell.pitch(), peak).into_iter().enumerate() {
            if !traced.contains(&kt) {
                traced.push(kt);
            }
            if i == 0 && kind == ModelKind::FemStrip && cfg.cols > 1 && kt != 0.0 && !edges.contains(&kt) {
                edges.push(kt);
            }
        }
    }
    (traced, edges)
}

/// How many lenses [`study`] traces for `cfg` with `kind` (the progress bar's total).
pub fn lens_count(cfg: &ImagingConfig, kind: ModelKind) -> Result<usize, ImagingError> {
    samplings(cfg)?;
    let (a, b) = lenses_to_trace(cfg, kind);
    Ok(a.len() + b.len())
}

/// Trace the flat lens and each distinct local κT of the profile (every κT of `cfg` times the profile;
/// each traced once, through the memoized model: a value shared by rows or columns is solved and
/// traced once), capture `scene` with both arrays: the adaptive array's column `i` gets the PSF at its
/// own κ(sᵢ), the rigid array's every column the flat lens's. With `fem-strip` the two edge columns get
/// the strip's edge lens's own PSF at their local κ (traced for the first lens, mirrored for the last;
/// a flat edge is the flat lens). `progress(done, total, message)` hears of each traced lens.
pub fn study(
    cfg: &ImagingConfig,
    kind: ModelKind,
    config: &ModelConfig,
    scene: &SceneTexture,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Study, ImagingError> {
    let model = Memoized::new(build_model(kind, config).map_err(ImagingError::Mechanics)?);
    let samplings = samplings(cfg)?;
    let (traced, edge_kts) = lenses_to_trace(cfg, kind);
    let total = traced.len() + edge_kts.len();
    let tcfg = SweepConfig { kappa_t: traced.clone(), ..cfg.sweep.clone() };
    let swept = sweep::sweep(&tcfg, &model, &mut |i, p| {
        progress(i + 1, total, &format!("κT {}: lens PSF of {} rays", p.kappa_t, p.sim.rays_total))
    })
    .map_err(ImagingError::Optics)?;
    let mut lenses = Vec::with_capacity(traced.len());
    for p in &swept.curves {
        let rays = if p.kappa_t == 0.0 { 0 } else { p.sim.rays_total + p.psf_cross.rays() };
        lenses.push((spreads(p)?, rays));
    }
    let flat = &swept.curves[0];
    let (flat_along, flat_across) = lenses[0].0.clone();
    let rigid_psfs = ArrayPsfs::uniform(cfg.cols, flat_along, flat_across);
    let strip = FemStrip::new(config.material, FemOptions::for_accuracy(config.accuracy), config.strip_lenses);
    let mut done = swept.curves.len();
    let mut edge_psfs: Vec<(f64, LineSpread, u64)> = Vec::new();
    for &kt in &edge_kts {
        let (edge, edge_rays) = edge_psf(&cfg.sweep, &strip, kt)?;
        done += 1;
        progress(done, total, &format!("κT {kt}: edge lens PSF of {edge_rays} rays"));
        edge_psfs.push((kt, edge, edge_rays));
    }
    let mut curvatures = Vec::with_capacity(samplings.len());
    for (kt, sampling) in samplings {
        let local = cfg.bend.local(cfg.cols, cfg.sweep.cell.pitch(), kt);
        // The adaptive array's PSFs: one per distinct local κT, in column order; one across-the-bend PSF
        // for the array, the centre column's (a stated simplification for a profile: a flat part's
        // lenses keep the bent centre's across spread; a scene that varies only along the bend, as the
        // two sinusoids, is captured alike whatever the across PSF).
        let mut used: Vec<usize> = Vec::new();
        let mut psf_of_column = Vec::with_capacity(sampling.cols);
        for &kt_i in &local {
            let k = traced.iter().position(|&v| v == kt_i).expect("every local κT was traced");
            let at = used.iter().position(|&u| u == k).unwrap_or_else(|| {
                used.push(k);
                used.len() - 1
            });
            psf_of_column.push(at);
        }
        let centre = traced.iter().position(|&v| v == local[cfg.cols / 2]).expect("every local κT was traced");
        let across = lenses[centre].0 .1.clone();
        let mut rays: u64 = used.iter().map(|&k| lenses[k].1).sum();
        let mut adaptive_psfs =
            ArrayPsfs { along: used.iter().map(|&k| lenses[k].0 .0.clone()).collect(), psf_of_column, across };
        if let Some((_, edge, edge_rays)) = edge_psfs.iter().find(|e| e.0 == local[0]) {
            rays += edge_rays;
            adaptive_psfs.along.extend([edge.clone(), edge.mirrored()]);
            adaptive_psfs.psf_of_column[0] = adaptive_psfs.along.len() - 2;
            adaptive_psfs.psf_of_column[cfg.cols - 1] = adaptive_psfs.along.len() - 1;
        }
        curvatures.push(CurvatureImages {
            kappa_t: kt,
            adaptive: capture_with_aliasing(scene, &sampling, &adaptive_psfs),
            rigid: capture_with_aliasing(scene, &sampling, &rigid_psfs),
            sampling,
            adaptive_psfs,
            rigid_psfs: rigid_psfs.clone(),
            rays,
        });
    }
    Ok(Study { curvatures, flat_rays: flat.sim.rays_total + flat.psf_cross.rays() })
}

/// The along-bend PSF of the strip's first lens at `kappa_t` (its own deformed cell, traced with its
/// neighbours taken alike) and the rays it cost.
fn edge_psf(cfg: &SweepConfig, strip: &FemStrip, kappa_t: f64) -> Result<(LineSpread, u64), ImagingError> {
    let kappa = kappa_t / cfg.cell.thickness();
    let lens = strip.solve(&cfg.cell, kappa).and_then(|s| s.lens(&cfg.cell, 0)).map_err(ImagingError::Mechanics)?;
    let sys = sweep::system_of(cfg, &lens.deformed, cfg.front).map_err(ImagingError::Optics)?;
    let sim = fov_sim(&sys, &cfg.fov).map_err(ImagingError::Optics)?;
    let spread = LineSpread::from_psf(&sim.psf).ok_or(ImagingError::NoLight { kappa_t, axis: "bend" })?;
    Ok((spread, sim.rays_total))
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::Sinusoids;

    /// Dominant frequency of `v` sampled at step `h`: the frequency on a fine grid over `[0, 1/(2h)]`
    /// whose least-squares fit `a + b cos + c sin` explains most of `v` — an independent reading of what
    /// the samples contain (exact for one sampled sinusoid, unlike a periodogram's leaky peak).
    fn dominant(v: &[f64], h: f64) -> f64 {
        let n = 20_000;
        let explained = |f: f64| {
            // Normal equations of the fit on (1, cos, sin), solved by Cramer's rule.
            let (mut m, mut r) = ([[0.0; 3]; 3], [0.0; 3]);
            for (i, &x) in v.iter().enumerate() {
                let (s, c) = (std::f64::consts::TAU * f * i as f64 * h).sin_cos();
                let b = [1.0, c, s];
                for p in 0..3 {
                    r[p] += b[p] * x;
                    for q in 0..3 {
                        m[p][q] += b[p] * b[q];
                    }
                }
            }
            let det = |m: &[[f64; 3]; 3]| {
                m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
            };
            let d = det(&m);
            if d.abs() < 1e-9 {
                return f64::NEG_INFINITY;
            }
            let coef: Vec<f64> = (0..3)
                .map(|k| {
                    let mut mk = m;
                    (0..3).for_each(|p| mk[p][k] = r[p]);
                    det(&mk) / d
                })
                .collect();
            // Explained energy beyond the mean: coefᵀ r − mean part.
            coef.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() - r[0] * r[0] / v.len() as f64
        };
        (1..n)
            .map(|k| 0.5 / h * k as f64 / n as f64)
            .map(|f| (f, explained(f)))
            .fold((0.0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
            .0
    }

    /// One row of `cols` lenses at `u₀ + i·du`, unbent (κ only matters to the PSFs, given here).
    fn grid(cols: usize, u0: f64, du: f64) -> Sampling {
        let u = (0..cols).map(|i| u0 + i as f64 * du).collect();
        Sampling { cols, rows: 1, u, kappa: vec![0.0; cols], y0: 0.0, dy: 0.0 }
    }

    fn one_sinusoid(f: f64) -> SceneTexture {
        SceneTexture::Sinusoids(Sinusoids::single(f))
    }

    fn row(c: &Capture) -> Vec<f64> {
        (0..c.cols).map(|i| c.get(i, 0, 0)).collect()
    }

    #[test]
    fn below_nyquist_a_sinusoid_is_reproduced_above_it_appears_at_its_alias() {
        // 65 pinhole lenses 1 unit apart: Nyquist 0.5. The sampling theorem: f = 0.3 stays 0.3, f = 0.7
        // shows as |0.7 − 1| = 0.3, f = 1.18 as |1.18 − 1| = 0.18.
        let s = grid(65, -32.0, 1.0);
        let psfs = ArrayPsfs::uniform(65, LineSpread::delta(), LineSpread::delta());
        for (f, seen) in [(0.3, 0.3), (0.7, 0.3), (1.18, 0.18), (0.12, 0.12)] {
            let c = capture_with_aliasing(&one_sinusoid(f), &s, &psfs);
            let got = dominant(&row(&c.capture), 1.0);
            assert!((got - seen).abs() < 1e-4, "f {f}: seen at {got}, sampling theorem {seen}");
            assert!((apparent_frequency(f, 1.0).unwrap() - seen).abs() < 1e-12);
            // Above Nyquist every bit of the captured signal is alias, below none is.
            assert_eq!(c.aliasing, if f > 0.5 { 1.0 } else { 0.0 }, "f {f}");
            // The bicubic reconstruction on a fine grid carries the same frequency.
            let img = raster::reconstruct(&c.capture, &s, s.field(), 65 * 8, 1);
            let fine: Vec<f64> = (0..img.width).map(|x| img.get(x, 0, 0)).collect();
            let got = dominant(&fine[8..fine.len() - 8], 1.0 / 8.0);
            assert!((got - seen).abs() < 2e-3, "reconstructed f {f}: {got} vs {seen}");
        }
    }

    #[test]
    fn a_box_psf_keeps_the_sinc_contrast() {
        // Box of width b (fine midpoint quadrature): |H(f)| = |sin(πfb)/(πfb)| in closed form, and the
        // captured sinusoid's amplitude is that times the scene's.
        let (b, n) = (0.8, 4000);
        let coords: Vec<f64> = (0..n).map(|k| -0.5 * b + b * (k as f64 + 0.5) / n as f64).collect();
        let psf = LineSpread { weights: vec![1.0 / n as f64; n], coords };
        let s = grid(41, -20.0 * 0.25, 0.25);
        for f in [0.3, 0.9, 1.6] {
            let x = std::f64::consts::PI * f * b;
            let exact = (x.sin() / x).abs();
            assert!((psf.mtf(f) - exact).abs() < 1e-6, "{f}");
            let c = capture(&one_sinusoid(f), &s, &ArrayPsfs::uniform(41, psf.clone(), LineSpread::delta()));
            let amp = row(&c).iter().map(|v| (v - 0.5).abs()).fold(0.0, f64::max);
            // The scene's component has amplitude 0.25 about 0.5; the centre lens sits on a crest.
            assert!((amp - 0.25 * exact).abs() < 1e-6, "{f}: {amp} vs {}", 0.25 * exact);
        }
    }

    #[test]
    fn flat_at_infinity_every_lens_sees_the_same() {
        let s = Sampling::uniform(33, 33, 7.0, 0.0, Scene::Infinite);
        let psf = LineSpread { coords: vec![-0.01, 0.0, 0.02], weights: vec![0.2, 0.5, 0.3] };
        let c = capture(&one_sinusoid(40.0), &s, &ArrayPsfs::uniform(33, psf.clone(), psf));
        assert!(c.values.iter().all(|&v| v == c.values[0]));
        assert_eq!(apparent_frequency(3.0, s.step()), None);
    }

    #[test]
    fn a_bend_of_constant_curvature_is_the_uniform_bend_of_eq_1_2() {
        // Eq 1–2: lens i at arc xᵢ looks at uᵢ = κxᵢ from o (infinity), at xᵢ(1 + zκ) on the concentric
        // scene surface at z; the step is wκ (w(1 + zκ)) everywhere.
        let (w, kappa) = (7.0, 0.085 / 23.0);
        for scene in [Scene::Infinite, Scene::Finite(120.0), Scene::Finite(1000.0)] {
            let factor = match scene {
                Scene::Infinite => kappa,
                Scene::Finite(z) => 1.0 + z * kappa,
            };
            for bend in [Bend::Uniform, Bend::Sharp { width: 1.0 }] {
                let s = Sampling::bent(33, 5, w, bend, kappa, scene);
                for i in 0..33 {
                    let x = (i as f64 - 16.0) * w;
                    assert!((s.u(i) - x * factor).abs() < 1e-12, "{bend:?} {scene:?} lens {i}");
                    assert!((s.step_at(i) - w * factor).abs() < 1e-12);
                }
                assert_eq!(s.regions(), vec![(0, 32, kappa)]);
            }
        }
    }

    #[test]
    fn a_sharp_bend_aliases_only_where_it_is_bent() {
        // Sharp bend over the middle third of 33 lenses (11 bent), scene 1 m away: the flat parts sample
        // at w = 7 mm (Nyquist 1/14), the bent part at w(1 + zκ) = 32.87 mm (Nyquist 0.0152). A sinusoid
        // of 0.025 cycles/mm lies between: the sampling theorem says the flat lenses reproduce it and
        // the bent ones show it at |0.025 − 1/32.87|.
        let (w, kappa, z, f) = (7.0, 0.085 / 23.0, 1000.0, 0.025);
        let s = Sampling::bent(33, 1, w, Bend::Sharp { width: Bend::SHARP_WIDTH }, kappa, Scene::Finite(z));
        let regions = s.regions();
        assert_eq!(regions, vec![(0, 10, 0.0), (11, 21, kappa), (22, 32, 0.0)]);
        let bent_step = w * (1.0 + z * kappa);
        assert!((s.step_at(16) - bent_step).abs() < 1e-9 && (s.step_at(5) - w).abs() < 1e-12);
        // The hinge gap (lenses 10 and 11) is half bent; lens 10, on the flat side, takes it as its step.
        assert!(s.step_at(10) > w && s.step_at(10) < bent_step);
        let psfs = ArrayPsfs::uniform(33, LineSpread::delta(), LineSpread::delta());
        let c = capture_with_aliasing(&one_sinusoid(f), &s, &psfs);
        let v = row(&c.capture);
        let alias = (f - 1.0 / bent_step).abs();
        let seen_flat = dominant(&v[0..=10], w);
        let seen_bent = dominant(&v[11..=21], bent_step);
        assert!((seen_flat - f).abs() < 1e-5, "flat part sees {seen_flat}, the scene has {f}");
        assert!((seen_bent - alias).abs() < 1e-5, "bent part sees {seen_bent}, the sampling theorem {alias}");
        // The figure per region: none of the flat parts' signal is alias, all of the bent part's.
        assert_eq!((c.aliasing_over(0, 10), c.aliasing_over(22, 32)), (0.0, 0.0));
        assert!((c.aliasing_over(11, 21) - 1.0).abs() < 1e-12, "{}", c.aliasing_over(11, 21));
    }
}
