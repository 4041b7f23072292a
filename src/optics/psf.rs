//! Object-side PSF of the centre lens and `FOV_sim`, the scene-angle width holding a given fraction
//! of its energy, computed to an explicit relative accuracy with the ray count reported.
//!
//! Scene model (the paper's): point sources on a surface concentric with the bent sheet, at distance
//! `z` from the base (or at infinity), placed by their angle `ψ` seen from the centre of curvature `o`
//! (eq 1). At infinity a source is a plane wave travelling along `−(sin ψ cos φ, sin φ, cos ψ cos φ)`;
//! `φ` is the angle across the bend. At a finite distance it is an isotropic point at
//! `o + (z + 1/κ)(sin ψ, ·, cos ψ)` (arc coordinate `s = ψ(z + 1/κ)` on the scene surface, written
//! without `1/κ`).
//!
//! PSF: for each scene coordinate on a grid, a jittered-stratified `n × n` grid of rays on a launch
//! plane just above the front covers the centre lens and its ring of neighbours; the detected power
//! is what reaches the detector through the centre hole, whichever lens it entered (cross-talk through
//! a neighbour is counted, and reported separately). Power is normalized by the power a cell's area
//! `w²` receives at normal incidence, so 1 would mean a full cell's worth of light on the detector.
//!
//! `FOV_sim` (stated choice): the equal-tail interval holding `energy` (default 0.85) of the 1-D PSF
//! along the bending direction, taken as a line scan at zero cross angle (the paper's Fig 8 scan);
//! the trapezoid cumulative of the sampled PSF is inverted exactly on each linear piece.

use glam::DVec3;
use rayon::prelude::*;

use super::column::{Column, ColumnPlan, Light, Sink, Tally};
use super::rng::SplitMix64;
use super::trace::{Fate, LensSystem, Ray};
use super::OpticsError;
use crate::mechanics::analytic::sinc;

/// Where the scene is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scene {
    /// Plane waves; PSF coordinate is the angle `ψ` (rad).
    Infinite,
    /// Point sources on the concentric surface at this distance from the base (mm); PSF coordinate
    /// is the arc `s` (mm) on the scene surface, the angle is `sκ/(1 + zκ)` (eq 1).
    Finite(f64),
}

/// Which direction the PSF is scanned in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScanAxis {
    /// Along the bending direction (`ψ`, with `φ = 0`).
    Bending,
    /// Across it (`φ`, with `ψ = 0`).
    Cross,
}

/// Ray counts by fate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FateCounts {
    pub detected: u64,
    pub absorbed_sheet: u64,
    pub absorbed_wall: u64,
    pub missed: u64,
    pub escaped: u64,
    pub bounce_limit: u64,
    pub no_convergence: u64,
}

impl FateCounts {
    /// Add counts indexed by `fate as usize` (declaration order of [`Fate`]).
    fn add_counts(&mut self, c: &[u64; 7]) {
        self.detected += c[Fate::Detected as usize];
        self.absorbed_sheet += c[Fate::AbsorbedSheet as usize];
        self.absorbed_wall += c[Fate::AbsorbedWall as usize];
        self.missed += c[Fate::Missed as usize];
        self.escaped += c[Fate::Escaped as usize];
        self.bounce_limit += c[Fate::BounceLimit as usize];
        self.no_convergence += c[Fate::NoConvergence as usize];
    }
    fn merge(&mut self, o: &Self) {
        self.detected += o.detected;
        self.absorbed_sheet += o.absorbed_sheet;
        self.absorbed_wall += o.absorbed_wall;
        self.missed += o.missed;
        self.escaped += o.escaped;
        self.bounce_limit += o.bounce_limit;
        self.no_convergence += o.no_convergence;
    }
    /// Every ray, whatever its fate.
    pub fn total(&self) -> u64 {
        self.detected
            + self.absorbed_sheet
            + self.absorbed_wall
            + self.missed
            + self.escaped
            + self.bounce_limit
            + self.no_convergence
    }
}

/// A sampled PSF.
#[derive(Debug, Clone, PartialEq)]
pub struct Psf {
    pub axis: ScanAxis,
    pub scene: Scene,
    /// Scene coordinates (rad at infinity, mm of scene arc at a finite distance), ascending.
    pub coords: Vec<f64>,
    /// Detected power through the centre hole, normalized per cell area (see module doc).
    pub power: Vec<f64>,
    /// The part of `power` that entered through a neighbouring lens.
    pub crosstalk: Vec<f64>,
    /// Rays per coordinate (`n²` in the centre tile plus `(n/4)²` in each other tile).
    pub rays_per_coord: u64,
    /// Fates of every ray traced for this PSF (all holes, all lenses).
    pub fates: FateCounts,
}

impl Psf {
    /// Rays traced.
    pub fn rays(&self) -> u64 {
        self.rays_per_coord * self.coords.len() as u64
    }
    /// `∫P` by the trapezoid rule.
    pub fn energy(&self) -> f64 {
        trapezoid(&self.coords, &self.power)
    }
    /// Fraction of the PSF energy that came through a neighbouring lens.
    pub fn crosstalk_fraction(&self) -> f64 {
        let e = self.energy();
        if e > 0.0 {
            trapezoid(&self.coords, &self.crosstalk) / e
        } else {
            0.0
        }
    }
}

/// Gap threshold of a coordinate grid made of uniform runs ([`grid_over`]): a segment longer than 1.5×
/// the shortest one joins two runs and carries no energy (the coarse scan found that stretch dark).
fn gap_limit(x: &[f64]) -> f64 {
    let h = x.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
    1.5 * h
}

/// `∫y dx` by the trapezoid rule within runs (gaps between runs contribute nothing).
fn trapezoid(x: &[f64], y: &[f64]) -> f64 {
    let gap = gap_limit(x);
    x.windows(2)
        .zip(y.windows(2))
        .map(|(x, y)| if x[1] - x[0] > gap { 0.0 } else { 0.5 * (x[1] - x[0]) * (y[0] + y[1]) })
        .sum()
}

/// Trapezoid weights of the samples `x` (ascending) with the gap rule of [`trapezoid`]: `Σ wₖ yₖ`
/// is the PSF's `∫P` for any `y`, so a scene weighted by the PSF uses the same quadrature.
pub fn trapezoid_weights(x: &[f64]) -> Vec<f64> {
    let mut w = vec![0.0; x.len()];
    if x.len() < 2 {
        return w;
    }
    let gap = gap_limit(x);
    for (i, s) in x.windows(2).enumerate() {
        let h = s[1] - s[0];
        if h <= gap {
            w[i] += 0.5 * h;
            w[i + 1] += 0.5 * h;
        }
    }
    w
}

/// Direction (unit, travelling) of the plane wave from scene angles `ψ` (along) and `φ` (across).
pub fn plane_wave_dir(psi: f64, phi: f64) -> DVec3 {
    let (sp, cp) = psi.sin_cos();
    let (sf, cf) = phi.sin_cos();
    -DVec3::new(sp * cf, sf, cp * cf)
}

/// Position of a finite-distance source at scene arc `s` (along) and `y` (across) on the concentric
/// surface at distance `z` from the base: `o + (z + 1/κ)(sin ψ, ·, cos ψ)` with `ψ = sκ/(1 + zκ)`.
pub fn point_source(kappa: f64, z: f64, s: f64, y: f64) -> DVec3 {
    let psi = s * kappa / (1.0 + z * kappa);
    let half = 0.5 * psi;
    // With z + 1/κ = s/ψ: X = s·sinc ψ, Z = z − s·sin(ψ/2)·sinc(ψ/2). Exact, no 1/κ.
    DVec3::new(s * sinc(psi), y, z - s * half.sin() * sinc(half))
}

/// Smallest ring of neighbours that holds every lens whose light can reach the centre hole, from
/// the hole's acceptance: a detected ray crosses the hole at most at `atan(d/t)` in the fill medium,
/// i.e. at `θ_s = asin(n_f sin(atan(d/t))/η)` in the silicone, and light entering ring `r` must travel
/// `(r − ½)w − d/2` sideways within the lens height. The bend's tilt `|κ|(r + 1)w` is added as margin.
/// Returns `None` when the acceptance is not below 90° (no bound; the caller uses a wide ring).
pub fn ring_bound(sys: &LensSystem) -> Option<u32> {
    let ap = sys.aperture();
    let c = sys.cell();
    let sin_f = (ap.hole_diameter() / ap.sheet_thickness()).atan().sin() * ap.fill_index() / sys.eta();
    if sin_f >= 1.0 {
        return None;
    }
    let theta_s = sin_f.asin();
    let height = sys.z_top();
    for r in 1..=16u32 {
        let lateral = (r as f64 - 0.5) * c.pitch() - 0.5 * ap.hole_diameter();
        let need = (lateral / height).atan() - sys.kappa().abs() * (r as f64 + 1.0) * c.pitch();
        if need > theta_s {
            return Some(r - 1);
        }
    }
    None
}

/// Sample the PSF of the centre lens at the scene coordinates `coords` with `n × n` rays each in the
/// centre tile and `(n/4)²` in each neighbour tile.
pub fn scan(sys: &LensSystem, scene: Scene, axis: ScanAxis, coords: &[f64], n: usize, seed: u64) -> Psf {
    scan_with(sys, scene, axis, coords, n, seed, 4)
}

/// [`scan`] with `(n/div)²` rays in each neighbour tile (`div = 1`: uniform density, used by the
/// support search so faint cross-talk lobes through neighbours are not missed).
pub fn scan_with(
    sys: &LensSystem,
    scene: Scene,
    axis: ScanAxis,
    coords: &[f64],
    n: usize,
    seed: u64,
    div: usize,
) -> Psf {
    let n = n.max(1);
    let div = div.max(1);
    let per: Vec<(f64, f64, FateCounts)> =
        coords.par_iter().enumerate().map(|(i, &u)| scan_one(sys, scene, axis, u, n, seed, i as u64, div)).collect();
    let mut fates = FateCounts::default();
    for p in &per {
        fates.merge(&p.2);
    }
    Psf {
        axis,
        scene,
        coords: coords.to_vec(),
        power: per.iter().map(|p| p.0).collect(),
        crosstalk: per.iter().map(|p| p.1).collect(),
        rays_per_coord: rays_per_coord_with(sys, n, div),
        fates,
    }
}

/// Rays one scene coordinate costs at `n` rays per axis.
pub fn rays_per_coord(sys: &LensSystem, n: usize) -> u64 {
    rays_per_coord_with(sys, n, 4)
}

fn rays_per_coord_with(sys: &LensSystem, n: usize, div: usize) -> u64 {
    let tiles = (2 * sys.ring() as u64 + 1).pow(2);
    let m = (n / div).max(2) as u64;
    (n * n) as u64 + (tiles - 1) * m * m
}

/// One scene coordinate: `(power, crosstalk power, fates)`. Allocation-free inner loop.
#[allow(clippy::too_many_arguments)] // one PSF sample: every argument is one of its coordinates
fn scan_one(
    sys: &LensSystem,
    scene: Scene,
    axis: ScanAxis,
    u: f64,
    n: usize,
    seed: u64,
    index: u64,
    div: usize,
) -> (f64, f64, FateCounts) {
    let c = sys.cell();
    let w = c.pitch();
    let kappa = sys.kappa();
    let z_l = sys.z_top() + 0.01;
    let drop = z_l - sys.z_bot();
    let ring = sys.ring() as f64 + 0.5;
    let grow = 1.0 + kappa.max(0.0) * sys.z_top();
    let (source, dir0) = match scene {
        Scene::Infinite => {
            let (psi, phi) = match axis {
                ScanAxis::Bending => (u, 0.0),
                ScanAxis::Cross => (0.0, u),
            };
            (None, plane_wave_dir(psi, phi))
        }
        Scene::Finite(z) => {
            let (s, y) = match axis {
                ScanAxis::Bending => (u, 0.0),
                ScanAxis::Cross => (0.0, u),
            };
            let src = point_source(kappa, z, s, y);
            (Some(src), (DVec3::new(0.0, 0.0, sys.cell().thickness()) - src).normalize())
        }
    };
    // Window: the ring's cells at the launch height, plus the sideways drift down to the lowest patch.
    let xh = ring * w * grow + drop * (dir0.x / dir0.z).abs() + 1e-3;
    let yh = ring * w + drop * (dir0.y / dir0.z).abs() + 1e-3;
    // The window is split into (2·ring + 1)² equal tiles; the centre tile, where nearly all detected
    // light enters, gets n × n jittered-stratified rays, every other tile (n/div)² — still unbiased
    // (each ray carries its tile's area over its tile's count), 6× cheaper for the same accuracy.
    let tiles = 2 * sys.ring() as i64 + 1;
    let (tw, th) = (2.0 * xh / tiles as f64, 2.0 * yh / tiles as f64);
    let mut rng = SplitMix64::new(seed, index);
    let (mut det, mut xt) = (0.0, 0.0);
    let mut fates = FateCounts::default();
    for ti in 0..tiles {
        for tj in 0..tiles {
            let centre = 2 * ti + 1 == tiles && 2 * tj + 1 == tiles;
            let m = if centre { n } else { (n / div).max(2) };
            let (dx, dy) = (tw / m as f64, th / m as f64);
            let (x0, y0) = (-xh + ti as f64 * tw, -yh + tj as f64 * th);
            // Counter-based jitter: stratum (a, b) of this tile gets `jitter(key, a·m + b)`.
            let key = rng.next_u64();
            let column = |a: usize| Column { key, a: a as u32, m: m as u32, x0, dx, y0, dy };
            let mut t = Tally::default();
            let plan = match source {
                Some(src) => sys.column_plan(Light::Point(src), z_l),
                None => sys.column_plan(Light::Parallel(dir0), z_l),
            };
            let (tdet, txt) = if source.is_none() && !sys.fresnel() {
                // Plane wave, unit transmission: every ray of equal weight, counted in bulk.
                for a in 0..m {
                    sys.trace_column(&plan, &column(a), &mut t);
                }
                let weight = dir0.z.abs();
                (t.centre as f64 * weight, t.crosstalk as f64 * weight)
            } else {
                // Each ray detected through the centre hole carries its own weight.
                let point = match scene {
                    Scene::Finite(z) => Some(z),
                    Scene::Infinite => None,
                };
                let mut f = Weighted {
                    tally: t,
                    sys,
                    plan: &plan,
                    col: column(0),
                    z0: z_l,
                    point,
                    centre: 0.0,
                    crosstalk: 0.0,
                };
                for a in 0..m {
                    let col = column(a);
                    f.col = col;
                    sys.trace_column(&plan, &col, &mut f);
                }
                t = f.tally;
                let weight = if point.is_some() { 1.0 } else { dir0.z.abs() };
                (f.centre * weight, f.crosstalk * weight)
            };
            fates.add_counts(&t.fates);
            let norm = dx * dy / (w * w);
            det += tdet * norm;
            xt += txt * norm;
        }
    }
    (det, xt, fates)
}

/// A [`Tally`] whose rays detected through the centre hole also add up their weights: the point
/// source's `cos θ z²/r²` (solid angle of the ray's pupil element, normalized by `w²/z²`) at a finite
/// distance `point = Some(z)`, times the Fresnel transmittance (traced again by
/// [`LensSystem::trace_transmitted`]) if the system has Fresnel losses on.
struct Weighted<'a> {
    tally: Tally,
    sys: &'a LensSystem,
    plan: &'a ColumnPlan,
    col: Column,
    z0: f64,
    point: Option<f64>,
    centre: f64,
    crosstalk: f64,
}

impl Sink for Weighted<'_> {
    fn ray(&mut self, b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32)) {
        self.tally.ray(b, fate, entry, cell);
        if fate == Fate::Detected && cell == (0, 0) {
            let origin = self.col.origin(b, self.z0);
            let dir = self.plan.dir(origin);
            let mut w = match (self.point, self.plan.source()) {
                (Some(z), Some(src)) => dir.z.abs() * z * z / (origin - src).length_squared(),
                _ => 1.0,
            };
            if self.sys.fresnel() {
                w *= self.sys.trace_transmitted(Ray { origin, dir }).1;
            }
            self.centre += w;
            if entry != (0, 0) {
                self.crosstalk += w;
            }
        }
    }
}

/// The equal-tail interval `[lo, hi]` holding `energy` of the PSF, from the trapezoid cumulative.
pub fn equal_tail(coords: &[f64], power: &[f64], energy: f64) -> Option<(f64, f64)> {
    let total = trapezoid(coords, power);
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let tail = 0.5 * (1.0 - energy) * total;
    Some((invert_cumulative(coords, power, tail), invert_cumulative(coords, power, total - tail)))
}

/// Coordinate where the trapezoid cumulative of the piecewise-linear PSF reaches `target`.
fn invert_cumulative(x: &[f64], p: &[f64], target: f64) -> f64 {
    let mut acc = 0.0;
    let gap = gap_limit(x);
    for i in 0..x.len() - 1 {
        let h = x[i + 1] - x[i];
        if h > gap {
            continue;
        }
        let seg = 0.5 * h * (p[i] + p[i + 1]);
        if acc + seg >= target && seg > 0.0 {
            // Solve p_i t + (p_{i+1} − p_i) t²/(2h) = target − acc for t in [0, h] (stable root).
            let r = target - acc;
            let a = (p[i + 1] - p[i]) / (2.0 * h);
            let b = p[i];
            let t = if a.abs() < 1e-300 { r / b } else { 2.0 * r / (b + (b * b + 4.0 * a * r).max(0.0).sqrt()) };
            return x[i] + t.clamp(0.0, h);
        }
        acc += seg;
    }
    *x.last().unwrap()
}

/// Settings for [`fov_sim`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FovOptions {
    /// Energy fraction inside the reported width (paper: 0.85).
    pub energy: f64,
    /// Target relative accuracy of the width.
    pub rel_tol: f64,
    /// Ray budget (all levels together); exceeding it is an error, not a silent answer.
    pub max_rays: u64,
    pub scene: Scene,
    pub axis: ScanAxis,
    pub seed: u64,
    /// Level-0 sampling: coordinates per four coarse support steps (0.25° at infinity), and rays per
    /// axis; level `l` halves the coordinate step and multiplies the rays per axis by 2^(1/4) (about
    /// 2.8× the rays per level). The step dominates the error: the PSF has near-jumps where a caustic
    /// of the aberrated beam crosses the hole edge, so the trapezoid cumulative converges like `h`,
    /// while stratified pupil noise is ~1e-4 relative already at 64² rays.
    pub coords0: usize,
    pub rays0: usize,
}

impl Default for FovOptions {
    fn default() -> Self {
        Self {
            energy: 0.85,
            rel_tol: 1e-3,
            max_rays: 2_000_000_000,
            scene: Scene::Infinite,
            axis: ScanAxis::Bending,
            seed: 0x5EED_1E45,
            coords0: 8,
            rays0: 64,
        }
    }
}

/// Result of [`fov_sim`].
#[derive(Debug, Clone, PartialEq)]
pub struct FovSim {
    /// Width in scene coordinates (rad at infinity, mm of arc at a finite distance).
    pub width: f64,
    /// Width as an angle from `o` (rad): `width` at infinity, eq 1 at a finite distance.
    pub angle: f64,
    pub lo: f64,
    pub hi: f64,
    /// Refinement level chosen (the cheapest meeting `rel_tol`).
    pub level: u32,
    /// Estimated relative error of `width`: `max(|w_l − w_(l−1)|, |w_(l−1) − w_(l−2)|/2)/w_l`.
    pub est_rel_error: f64,
    /// Rays traced in all levels and the support search.
    pub rays_total: u64,
    /// Rays per axis in the centre tile at the chosen level.
    pub rays_per_axis: usize,
    /// The PSF at the chosen level.
    pub psf: Psf,
    /// Per-level widths, for convergence reports: `(rays in that level, width)`.
    pub history: Vec<(u64, f64)>,
}

/// The support search's answer: the intervals (ascending), the coarse step and the rays spent.
pub type Support = (Vec<(f64, f64)>, f64, u64);

/// Rays per axis of the support search's tiles. 96² rays per tile: a cross-talk lobe of ~1e-3 of the
/// main lobe's power still gets ~10 detected rays per coordinate (at 64², one side's lobe was missed
/// now and then, biasing FOV_sim ~0.4 %).
const SUPPORT_RAYS: usize = 96;

/// The power below which a support's run end counts as dark for [`fov_sim_within`]: what one ray of
/// the search's centre tile carries at normal incidence on a `w × w` tile (the tile is slightly larger,
/// the incidence oblique; the two nearly cancel). Less than that at a coarse coordinate the search
/// could not have seen either, so a borrowed support is held to the search's own detection limit.
const DARK: f64 = 1.0 / (SUPPORT_RAYS * SUPPORT_RAYS) as f64;

/// Support of the PSF: a coarse scan (241 coordinates over ±30° at infinity, the same angle at a
/// finite distance, 96² rays in every tile) finds the lit runs of coordinates; each run is widened by two coarse
/// steps and overlapping runs merged. A lobe whose throughput stays below one coarse ray's weight at
/// every coarse coordinate can be missed (its energy is below ~1e-4 of a cell's). Returns the
/// intervals (ascending), the coarse step and the rays spent.
pub fn support(sys: &LensSystem, opts: &FovOptions) -> Result<Support, OpticsError> {
    let half = match opts.scene {
        Scene::Infinite => 30f64.to_radians(),
        Scene::Finite(z) => (z + sys.cell().thickness()) * 30f64.to_radians().tan(),
    };
    let m = 241;
    let n = SUPPORT_RAYS;
    let coords: Vec<f64> = (0..m).map(|i| -half + 2.0 * half * i as f64 / (m - 1) as f64).collect();
    let psf = scan_with(sys, opts.scene, opts.axis, &coords, n, opts.seed ^ 0x00C0_A25E, 1);
    let step = coords[1] - coords[0];
    let mut runs: Vec<(f64, f64)> = Vec::new();
    for i in (0..m).filter(|&i| psf.power[i] > 0.0) {
        let (a, b) = (coords[i] - 2.0 * step, coords[i] + 2.0 * step);
        match runs.last_mut() {
            Some(last) if a <= last.1 + 1e-12 => last.1 = b,
            _ => runs.push((a, b)),
        }
    }
    if runs.is_empty() {
        return Err(OpticsError::NoSignal { half_range_deg: 30.0 });
    }
    Ok((runs, step, psf.rays()))
}

/// Uniform grid of step `h` (or finer, so each interval has whole steps) over every interval.
pub fn grid_over(runs: &[(f64, f64)], h: f64) -> Vec<f64> {
    let mut v = Vec::new();
    for &(a, b) in runs {
        let m = ((b - a) / h).ceil().max(1.0) as usize;
        v.extend((0..=m).map(|i| a + (b - a) * i as f64 / m as f64));
    }
    v
}

/// One point of a convergence study: `FOV_sim` at a fixed refinement level (no adaptivity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelPoint {
    pub level: u32,
    /// Rays of this level alone (what a run stopping here would have traced at its last level).
    pub rays: u64,
    pub width: f64,
}

/// `FOV_sim` at levels `0..=levels` with the sampling of [`fov_sim`] (same support, steps and ray
/// counts), for measuring its error against a converged reference. `on_level` hears of each level
/// as it is done (the finest cost most: each level traces ~2.8x the rays of the one before).
pub fn fov_levels(
    sys: &LensSystem,
    opts: &FovOptions,
    levels: u32,
    mut on_level: impl FnMut(&LevelPoint),
) -> Result<Vec<LevelPoint>, OpticsError> {
    let (runs, coarse, _) = support(sys, opts)?;
    (0..=levels)
        .map(|l| {
            let (coords, n) = level_grid(&runs, coarse, opts, l);
            let psf = scan(sys, opts.scene, opts.axis, &coords, n, opts.seed.wrapping_add(l as u64));
            let (a, b) = equal_tail(&psf.coords, &psf.power, opts.energy)
                .ok_or(OpticsError::NoSignal { half_range_deg: 30.0 })?;
            let point = LevelPoint { level: l, rays: psf.rays(), width: b - a };
            on_level(&point);
            Ok(point)
        })
        .collect()
}

/// The equal-tail interval `(lo, hi)` and the PSF at one fixed refinement level `level` of [`fov_sim`]'s
/// sampling, on a given support (no support search, no adaptivity). Two systems scanned with the same
/// support, level and seed see the same jittered rays (common random numbers), so the difference of
/// their intervals is far less noisy than either; the tolerance check builds its response surfaces so.
pub fn fov_at_level(
    sys: &LensSystem,
    opts: &FovOptions,
    support: &Support,
    level: u32,
) -> Result<(f64, f64, Psf), OpticsError> {
    let (runs, coarse, _) = support;
    let (coords, n) = level_grid(runs, *coarse, opts, level);
    let psf = scan(sys, opts.scene, opts.axis, &coords, n, opts.seed.wrapping_add(level as u64));
    let (a, b) =
        equal_tail(&psf.coords, &psf.power, opts.energy).ok_or(OpticsError::NoSignal { half_range_deg: 30.0 })?;
    Ok((a, b, psf))
}

/// `FOV_sim` width at refinement level `l` on a given support (as [`support`] returns it): the rung
/// chooser compares fronts on the same coordinates and the same jittered rays (common random numbers),
/// so their difference is not swamped by sampling noise. Returns `(width, rays)`.
pub fn width_at_level(
    sys: &LensSystem,
    opts: &FovOptions,
    runs: &[(f64, f64)],
    coarse: f64,
    l: u32,
) -> Result<(f64, u64), OpticsError> {
    let (a, b, psf) = fov_at_level(sys, opts, &(runs.to_vec(), coarse, 0), l)?;
    Ok((b - a, psf.rays()))
}

/// Coordinates and rays per axis of refinement level `l`.
fn level_grid(runs: &[(f64, f64)], coarse: f64, opts: &FovOptions, l: u32) -> (Vec<f64>, usize) {
    let n = (opts.rays0 as f64 * 2f64.powf(0.25 * l as f64)).round() as usize;
    let h = coarse / (opts.coords0 as f64 / 4.0) / (1u64 << l) as f64;
    (grid_over(runs, h), n)
}

/// `FOV_sim` to relative accuracy `rel_tol`: refine until two successive levels agree, report the
/// level, the rays and the estimate. Deterministic for a given seed, whatever the thread count.
pub fn fov_sim(sys: &LensSystem, opts: &FovOptions) -> Result<FovSim, OpticsError> {
    let found = support(sys, opts)?;
    // A lit run end is not expected here (the search widens every run two coarse steps past its
    // last lit coordinate); should it happen, the answer still stands on the search's own runs.
    Ok(refine(sys, opts, &found, found.2, &[])?.0)
}

/// [`fov_sim`] on a support found for a nearby system (a deviated lens on its nominal's support,
/// widened for the deviation: [`support`] costs ~20 M rays, several times the levels of a loose
/// `FOV_sim`). The support is trusted only while every run's two end coordinates stay dark ([`DARK`])
/// at every level traced; a lit end means this system's PSF reaches past it, and the search is done
/// afresh.
/// `rays_total` counts only this call's rays (the hint's search was paid for where it was made).
///
/// `known[l]`, where given, is this system's PSF at level `l` on `hint` ([`fov_at_level`] with the same
/// options but `rel_tol`, which the levels do not depend on): the same rays, so it is used as traced.
pub fn fov_sim_within(
    sys: &LensSystem,
    opts: &FovOptions,
    hint: &Support,
    known: &[Psf],
) -> Result<FovSim, OpticsError> {
    match refine(sys, opts, hint, 0, known)? {
        (sim, false) => Ok(sim),
        (_, true) => fov_sim(sys, opts),
    }
}

/// The levels of [`fov_sim`] on `support`, `rays_total` rays already spent; with the answer, whether
/// any level lit a run's end coordinate (the support may be too narrow for this system).
fn refine(
    sys: &LensSystem,
    opts: &FovOptions,
    support: &Support,
    mut rays_total: u64,
    known: &[Psf],
) -> Result<(FovSim, bool), OpticsError> {
    let (runs, coarse, _) = support;
    let (runs, coarse) = (runs.as_slice(), *coarse);
    let mut edge_lit = false;
    let mut prev: Option<f64> = None;
    let mut history: Vec<(u64, f64)> = Vec::new();
    for l in 0..16u32 {
        let (coords, n) = level_grid(runs, coarse, opts, l);
        let level_rays = coords.len() as u64 * rays_per_coord(sys, n);
        if rays_total + level_rays > opts.max_rays {
            let est = match (prev, history.len()) {
                (Some(p), k) if k >= 2 => (p - history[k - 2].1).abs() / p,
                _ => f64::INFINITY,
            };
            return Err(OpticsError::AccuracyNotReached {
                target: opts.rel_tol,
                max_rays: opts.max_rays,
                estimate: est,
            });
        }
        let psf = match known.get(l as usize) {
            Some(p) => p.clone(),
            None => scan(sys, opts.scene, opts.axis, &coords, n, opts.seed.wrapping_add(l as u64)),
        };
        rays_total += psf.rays();
        edge_lit |= runs.iter().any(|&(lo, hi)| {
            let end = |c: f64| (c - lo).abs().min((c - hi).abs()) <= 1e-9 * (1.0 + c.abs());
            psf.coords.iter().zip(&psf.power).any(|(&c, &p)| p >= DARK && end(c))
        });
        let (a, b) =
            equal_tail(&psf.coords, &psf.power, opts.energy).ok_or(OpticsError::NoSignal { half_range_deg: 30.0 })?;
        let width = b - a;
        history.push((psf.rays(), width));
        if let (Some(p), k) = (prev, history.len()) {
            // Error estimate: the last change, but at least half the change before it, so one lucky
            // small difference is not taken for convergence (first-order convergence in the step
            // halves the error per level; the estimate is checked against references in the tests
            // and the convergence study).
            let before = if k >= 3 { (p - history[k - 3].1).abs() / 2.0 } else { f64::INFINITY };
            let est = (width - p).abs().max(before) / width;
            if est <= opts.rel_tol {
                let angle = match opts.scene {
                    Scene::Infinite => width,
                    Scene::Finite(z) => super::closed::eq1_fov(width, z, sys.kappa()),
                };
                let sim = FovSim {
                    width,
                    angle,
                    lo: a,
                    hi: b,
                    level: l,
                    est_rel_error: est,
                    rays_total,
                    rays_per_axis: n,
                    psf,
                    history,
                };
                return Ok((sim, edge_lit));
            }
        }
        prev = Some(width);
    }
    Err(OpticsError::AccuracyNotReached { target: opts.rel_tol, max_rays: opts.max_rays, estimate: f64::NAN })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_tail_of_a_triangle() {
        // Triangle on [−1, 1], peak 1: the 85 % central interval is ±(1 − √0.15) by hand.
        let x: Vec<f64> = (0..=200).map(|i| -1.0 + i as f64 / 100.0).collect();
        let p: Vec<f64> = x.iter().map(|v| 1.0 - v.abs()).collect();
        let (a, b) = equal_tail(&x, &p, 0.85).unwrap();
        let exact = 1.0 - 0.15f64.sqrt();
        assert!((b - exact).abs() < 1e-12 && (a + exact).abs() < 1e-12, "{a} {b}");
    }

    #[test]
    fn gaps_between_runs_carry_no_energy() {
        // Two unit boxes sampled on separate runs with nonzero ends: the 8-wide gap must not count.
        let mut x: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect();
        x.extend((0..=10).map(|i| 9.0 + i as f64 * 0.1));
        let p = vec![1.0; x.len()];
        assert!((trapezoid(&x, &p) - 2.0).abs() < 1e-12);
        let (a, b) = equal_tail(&x, &p, 0.5).unwrap();
        assert!((a - 0.5).abs() < 1e-12 && (b - 9.5).abs() < 1e-12, "{a} {b}");
    }

    #[test]
    fn point_source_matches_polar_form() {
        let (kappa, z) = (0.004, 500.0);
        for s in [-40.0, 3.0, 100.0] {
            let p = point_source(kappa, z, s, 0.0);
            let psi = s * kappa / (1.0 + z * kappa);
            let r = z + 1.0 / kappa;
            let exact = DVec3::new(r * psi.sin(), 0.0, r * psi.cos() - 1.0 / kappa);
            assert!((p - exact).length() < 1e-9, "{p} {exact}");
        }
        // Flat: the plane z above the base.
        assert_eq!(point_source(0.0, 300.0, 5.0, 1.0), DVec3::new(5.0, 1.0, 300.0));
    }
}
