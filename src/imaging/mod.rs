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
//! - The 2-D PSF is taken separable, `P(u, y) ∝ P_along(u)·P_across(y)`, from the tracer's two line
//!   scans, and normalised to unit energy: a constant scene gives a constant image whatever the lens's
//!   throughput (as a flat-field calibration would).
//! - Aliasing figure: the scene is split at the array's Nyquist frequency `1/(2|Δu|)` along the bend into
//!   an in-band and an out-of-band part; by linearity the capture is the sum of their captures, and the
//!   out-of-band part's capture is all false signal (it lands at its alias `|f − k/Δu|`). The figure is
//!   its share of the captured signal energy (mean removed; luminance for colour):
//!   `E_out/(E_in + E_out)`. Across the bend both arrays sample alike (the sheet stays flat), so the split
//!   is along the bend only.

pub mod font;
pub mod raster;
pub mod scene;

use crate::mechanics::{build_model, FemOptions, FemStrip, MechanicsError, Memoized, ModelConfig, ModelKind};
use crate::optics::psf::{fov_sim, trapezoid_weights, Psf, Scene};
use crate::optics::sweep::{self, SweepConfig};
use crate::optics::OpticsError;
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
    #[error("{0}")]
    Scene(String),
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

/// Where the lenses look: a uniform grid of principal-ray coordinates on the scene surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampling {
    pub cols: usize,
    pub rows: usize,
    /// `u` of column 0 and the step between columns (negative for a concave sheet; 0 flat at infinity).
    pub u0: f64,
    pub du: f64,
    /// `y` of row 0 (the top row) and the step down the rows (`≤ 0`).
    pub y0: f64,
    pub dy: f64,
}

impl Sampling {
    /// The `cols × rows` array of pitch `w` bent uniformly to `κ`, the scene where `scene` says.
    pub fn uniform(cols: usize, rows: usize, pitch: f64, kappa: f64, scene: Scene) -> Self {
        let (cx, cy) = (0.5 * (cols as f64 - 1.0), 0.5 * (rows as f64 - 1.0));
        let (du, dy) = match scene {
            Scene::Infinite => (pitch * kappa, 0.0),
            Scene::Finite(z) => (pitch * (1.0 + z * kappa), -pitch),
        };
        Self { cols, rows, u0: -cx * du, du, y0: -cy * dy, dy }
    }

    pub fn u(&self, i: usize) -> f64 {
        self.u0 + i as f64 * self.du
    }

    pub fn y(&self, j: usize) -> f64 {
        self.y0 + j as f64 * self.dy
    }

    /// The array's Nyquist frequency along the bend (cycles per unit of `u`; infinite when flat at
    /// infinity, where every lens looks the same way).
    pub fn nyquist(&self) -> f64 {
        0.5 / self.du.abs()
    }

    /// The field along the bend the lenses cover, half a step beyond the outer principal rays.
    pub fn field(&self) -> (f64, f64) {
        let (a, b) = (self.u(0), self.u(self.cols - 1));
        let h = 0.5 * self.du.abs();
        (a.min(b) - h, a.max(b) + h)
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
        let y: Vec<f64> = self.values.chunks(self.channels).map(luminance).collect();
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        y.iter().map(|v| (v - mean).powi(2)).sum()
    }

    fn add(&self, o: &Capture) -> Capture {
        Capture { values: self.values.iter().zip(&o.values).map(|(a, b)| a + b).collect(), ..self.clone() }
    }
}

/// The pixel of every lens: the scene weighted by its PSF around its principal ray.
pub fn capture(scene: &SceneTexture, sampling: &Sampling, psfs: &ArrayPsfs) -> Capture {
    let ch = scene.channels();
    let mut values = vec![0.0; sampling.cols * sampling.rows * ch];
    let mut px = vec![0.0; ch];
    for j in 0..sampling.rows {
        for i in 0..sampling.cols {
            scene.weighted(&psfs.along[psfs.psf_of_column[i]], &psfs.across, sampling.u(i), sampling.y(j), &mut px);
            values[(j * sampling.cols + i) * ch..][..ch].copy_from_slice(&px);
        }
    }
    Capture { cols: sampling.cols, rows: sampling.rows, channels: ch, values }
}

/// A capture with its aliasing figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Captured {
    pub capture: Capture,
    /// Share of the captured signal energy that is alias (module doc), in `[0, 1]`.
    pub aliasing: f64,
}

/// Capture `scene` and measure its aliasing: the in-band and out-of-band parts at the array's Nyquist
/// captured apart (their sum is the capture).
pub fn capture_with_aliasing(scene: &SceneTexture, sampling: &Sampling, psfs: &ArrayPsfs) -> Captured {
    let (inband, outband) = scene.split(sampling.nyquist());
    let a = capture(&inband, sampling, psfs);
    let b = capture(&outband, sampling, psfs);
    let (ea, eb) = (a.energy(), b.energy());
    let aliasing = if ea + eb > 0.0 { eb / (ea + eb) } else { 0.0 };
    Captured { capture: a.add(&b), aliasing }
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

/// The sampling of every κT of `cfg` (uniform bend), checked to cover a field.
pub fn samplings(cfg: &ImagingConfig) -> Result<Vec<(f64, Sampling)>, ImagingError> {
    let (w, t) = (cfg.sweep.cell.pitch(), cfg.sweep.cell.thickness());
    let s: Vec<(f64, Sampling)> = cfg
        .sweep
        .kappa_t
        .iter()
        .map(|&kt| (kt, Sampling::uniform(cfg.cols, cfg.rows, w, kt / t, cfg.sweep.fov.scene)))
        .collect();
    if s.iter().all(|(_, s)| s.du == 0.0) {
        return Err(ImagingError::NoField);
    }
    Ok(s)
}

/// The sampling with the widest step (the highest |κT|): it sets the field every image is drawn over.
pub fn widest(samplings: &[(f64, Sampling)]) -> Sampling {
    samplings.iter().map(|s| s.1).fold(samplings[0].1, |a, b| if b.du.abs() > a.du.abs() { b } else { a })
}

/// The built-in two-sinusoid frequencies `(low, high)` for `cfg`, in the tracer's units (cycles per rad
/// at infinity, per mm at a finite distance), that make the paper's point for the sampling at hand:
/// with `N` the Nyquist frequency at the widest step (the highest |κT|), the high one at `1.3 N` —
/// above it, so the rigid array aliases it to `0.7 N` — unless that is not below the flat array's
/// Nyquist (finite distance, small `zκ`), then halfway (in ratio) between the two; the low one at
/// `N/4`, well below, reproduced by both. The check's scene: `Sinusoids::two(low, high)`.
pub fn default_frequencies(cfg: &ImagingConfig) -> Result<(f64, f64), ImagingError> {
    let n = widest(&samplings(cfg)?).nyquist();
    let flat = match cfg.sweep.fov.scene {
        Scene::Infinite => f64::INFINITY,
        Scene::Finite(_) => 0.5 / cfg.sweep.cell.pitch(),
    };
    let high = if 1.3 * n < flat { 1.3 * n } else { (n * flat).sqrt() };
    Ok((0.25 * n, high))
}

/// Trace the flat lens and each κT's lens with the model `kind` (the adaptive array's PSF; the flat one
/// is the rigid array's at every κT), capture `scene` with both arrays. With `fem-strip` the two edge
/// columns get the strip's edge lens's own PSF (traced for the first lens, mirrored for the last);
/// every other column the centre lens's. `progress(done, total, message)` hears of each traced lens.
pub fn study(
    cfg: &ImagingConfig,
    kind: ModelKind,
    config: &ModelConfig,
    scene: &SceneTexture,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Study, ImagingError> {
    let model = Memoized::new(build_model(kind, config).map_err(ImagingError::Mechanics)?);
    let samplings = samplings(cfg)?;
    let mut traced: Vec<f64> = vec![0.0];
    traced.extend(cfg.sweep.kappa_t.iter().copied().filter(|&k| k != 0.0));
    let edges = kind == ModelKind::FemStrip && cfg.cols > 1;
    let total = traced.len() * if edges { 2 } else { 1 } - usize::from(edges);
    let tcfg = SweepConfig { kappa_t: traced, ..cfg.sweep.clone() };
    let swept = sweep::sweep(&tcfg, &model, &mut |i, p| {
        progress(i + 1, total, &format!("κT {}: centre lens PSF of {} rays", p.kappa_t, p.sim.rays_total))
    })
    .map_err(ImagingError::Optics)?;
    let flat = &swept.curves[0];
    let (flat_along, flat_across) = spreads(flat)?;
    let rigid_psfs = ArrayPsfs::uniform(cfg.cols, flat_along, flat_across);
    let strip = FemStrip::new(config.material, FemOptions::for_accuracy(config.accuracy), config.strip_lenses);
    let mut done = swept.curves.len();
    let mut curvatures = Vec::with_capacity(samplings.len());
    for (kt, sampling) in samplings {
        let p = swept.curves.iter().find(|p| p.kappa_t == kt).expect("every κT was traced");
        let (along, across) = spreads(p)?;
        let mut rays = if kt == 0.0 { 0 } else { p.sim.rays_total + p.psf_cross.rays() };
        let mut adaptive_psfs = ArrayPsfs::uniform(cfg.cols, along, across);
        if edges && kt != 0.0 {
            let (edge, edge_rays) = edge_psf(&cfg.sweep, &strip, kt)?;
            rays += edge_rays;
            done += 1;
            progress(done, total, &format!("κT {kt}: edge lens PSF of {edge_rays} rays"));
            adaptive_psfs.along.extend([edge.clone(), edge.mirrored()]);
            adaptive_psfs.psf_of_column[0] = 1;
            adaptive_psfs.psf_of_column[cfg.cols - 1] = 2;
        }
        curvatures.push(CurvatureImages {
            kappa_t: kt,
            sampling,
            adaptive: capture_with_aliasing(scene, &sampling, &adaptive_psfs),
            rigid: capture_with_aliasing(scene, &sampling, &rigid_psfs),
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
        let s = Sampling { cols: 65, rows: 1, u0: -32.0, du: 1.0, y0: 0.0, dy: 0.0 };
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
        let s = Sampling { cols: 41, rows: 1, u0: -20.0 * 0.25, du: 0.25, y0: 0.0, dy: 0.0 };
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
        assert_eq!(apparent_frequency(3.0, s.du), None);
    }
}
