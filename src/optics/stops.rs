//! The two-stop model of the object-side PSF: why `FOV_sim` is what it is.
//!
//! The centre lens sees the scene through two stops in series: the top of its hole (at the base, depth
//! `T'` below the apex) and its bottom (the detector, the sheet's far face `t_s` lower). A ray from the
//! scene reaches the detector iff it enters the centre front patch (the pupil, `|x| ≤ a'`, `|y| ≤ w/2`)
//! and lands inside the hole radius `r = d/2` at both stops. To first order every landing height is
//! linear in the pupil point `t` and the source's slope `u₀` (the slope its rays have at the axis):
//! `x_j = A_j t + B_j u₀`, so each stop is a disk of radius `r/|A_j|` in the pupil whose centre moves
//! with the scene coordinate, and the PSF is the pupil's area inside both disks.
//!
//! First-order coefficients (reduced distances: a depth `ℓ` in index `n` counts `ℓ/n`; the front has
//! power `P = (η − 1)/R'`, focal length `f_e = 1/P` in air units; a source at distance `L` above the
//! apex has vergence `v = 1/L`, zero at infinity):
//! - base stop: `A_b = 1 − (T'/η)(P − v)`, `B_b = T'/η`;
//! - detector: `A_d = A_b m − (t_s/n_f)(P − v)`, `B_d = B_b m + t_s/n_f`, where `m = 1 + t_s(η − n_f)κ/n_f`
//!   is the bent base's weak cylindrical power (along the bend only; `m = 1` across it).
//!
//! For a plane wave (`u₀ = −tan ψ`) the detector disk sweeps the pupil over `P_d = 2a'|A_d|/B_d` in ψ
//! and has its own extent `S_d = d/B_d`; the 1-D (slit) version of the model is the trapezoid
//! `box(P_d) ⊗ box(S_d)` ([`box_conv_width`]). `P_d` is the defocus term — `w|1 − D/f_e|/D` with
//! `D = B_d` the detector's reduced depth, zero when the lens focuses on the detector — and with the
//! detector at the base (`t_s → 0`) it is exactly [`super::closed::limiting_ray_fov`], the paper's
//! `FOV_max`; `S_d` is the hole's own angular size. At a finite scene distance `z` the widths in scene
//! arc `s` are `2a'|A_d L + B_d|/B_d` and `dL/B_d` (`L = z − T'`), and the angle from `o` is eq 1's
//! `sκ/(1 + zκ)`: every width vanishes with κ, which is why the flat sheet has `FOV = 0` at any finite
//! `z` and a finite `FOV` only at infinity.
//!
//! Two ray models share the stop geometry ([`Rays`]):
//! - [`Rays::Paraxial`]: the first-order heights above; exact for a small cell (`w ≪ R'`), and then the
//!   PSF is exact too (tested against the tracer in that regime).
//! - [`Rays::Isoplanatic`]: the on-axis bundle traced exactly (sphere `R'`, flat base, hole medium, in
//!   closed form per pupil radius), shifted rigidly by `B_j u₀` for an off-axis source. This keeps the
//!   spherical aberration — which for the paper's prototype (`w/R ≈ 0.93`, LSA 1.06 mm) is larger than
//!   the defocus when flat — and drops only the field dependence of the aberrations (coma etc. over a
//!   few degrees) and the base's sag across the hole.
//!
//! Neither model counts light entering a neighbouring lens (the tracer's `crosstalk`, ~0.3 % here).
//! The integral over the pupil is exact in azimuth (each stop admits an interval of `cos θ` on a ring
//! of pupil radius `h`) and adaptive Gauss–Kronrod in `h` to an explicit tolerance. No IO.

use super::closed::eq1_fov;
use super::psf::{equal_tail, point_source, Scene};
use super::trace::Aperture;
use super::OpticsError;
use crate::mechanics::{CurvatureOutOfRange, DeformedCell};

/// How the model computes where a pupil ray lands on the stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rays {
    /// First order: `x_j = A_j t + B_j u₀`.
    Paraxial,
    /// The on-axis bundle traced exactly, shifted by the first-order `B_j u₀` off axis.
    Isoplanatic,
}

/// One lens cell with its hole, as the two-stop model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopModel {
    rays: Rays,
    pitch: f64,
    eta: f64,
    fill: f64,
    kappa: f64,
    radius: f64,
    t_prime: f64,
    sheet: f64,
    hole_r: f64,
    half_along: f64,
    half_across: f64,
    /// Offset of the hole's axis from the lens axis along the bend (mm, [`StopModel::with_hole_offset`]).
    offset: f64,
}

/// Where one ring of the pupil lands: heights at the base stop and at the detector (along / across
/// the bend) for a ray entering at pupil radius `h` from an on-axis source, and the ring's radiometric
/// weight per `dh dθ` (before the scene's normalization).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ring {
    pub base: f64,
    pub det_along: f64,
    pub det_across: f64,
    pub weight: f64,
}

/// The first-order widths of the model in scene coordinates (rad at infinity, mm of scene arc at a
/// finite distance): for each stop the pupil sweep `2a'|A|/B` (the defocus term) and the stop's own
/// extent `d/B`, both along the bend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Widths {
    pub pupil_base: f64,
    pub stop_base: f64,
    pub pupil_detector: f64,
    pub stop_detector: f64,
}

/// A model `FOV`: the equal-tail width in scene coordinates, its angle from `o` (eq 1 at a finite
/// distance), and the interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelFov {
    pub width: f64,
    pub angle: f64,
    pub lo: f64,
    pub hi: f64,
}

/// Default PSF samples over the model's support for [`StopModel::fov`].
pub const FOV_SAMPLES: usize = 1601;

impl StopModel {
    /// A cell of pitch `w` bent to curvature `κ` with apex height `T'` and front radius `R'` (the
    /// fitted sphere of a deformation model; for the flat lens `T' = T`, `R' = R`).
    pub fn new(
        pitch: f64,
        eta: f64,
        aperture: &Aperture,
        kappa: f64,
        t_prime: f64,
        r_prime: f64,
        rays: Rays,
    ) -> Result<Self, OpticsError> {
        super::positive("array.pitch", pitch)?;
        super::positive("deformed.t_prime", t_prime)?;
        super::positive("deformed.r_prime", r_prime)?;
        if !(eta.is_finite() && eta > 1.0) {
            return Err(OpticsError::BadParameter { name: "material.refractive_index", value: eta, constraint: "> 1" });
        }
        if !kappa.is_finite() {
            // a non-finite κ is a non-finite κT whatever the thickness
            return Err(CurvatureOutOfRange { kappa_t: kappa }.into());
        }
        let a = 0.5 * pitch;
        if r_prime <= a {
            return Err(OpticsError::BadParameter {
                name: "deformed.r_prime",
                value: r_prime,
                constraint: "larger than pitch/2",
            });
        }
        // The patch edges are the radial cell walls; a ray meets them at the front's edge height.
        let edge = t_prime - (r_prime - (r_prime * r_prime - a * a).sqrt());
        Ok(Self {
            rays,
            pitch,
            eta,
            fill: aperture.fill_index(),
            kappa,
            radius: r_prime,
            t_prime,
            sheet: aperture.sheet_thickness(),
            hole_r: 0.5 * aperture.hole_diameter(),
            half_along: a * (1.0 + kappa * edge),
            half_across: a,
            offset: 0.0,
        })
    }

    /// The model of a lens a deformation model bent (its `κ`, `T'` and fitted `R'`).
    pub fn deformed(
        pitch: f64,
        eta: f64,
        aperture: &Aperture,
        d: &DeformedCell,
        rays: Rays,
    ) -> Result<Self, OpticsError> {
        Self::new(pitch, eta, aperture, d.kappa, d.t_prime, d.r_prime, rays)
    }

    /// The same lens over a hole whose axis is `offset` mm from the lens axis along the bend (a
    /// misregistered aperture sheet): both stops move with the hole, so each landing condition
    /// `|x_j − offset| ≤ r` shifts the PSF by about `offset/B_d` in source slope.
    pub fn with_hole_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    pub fn rays(&self) -> Rays {
        self.rays
    }
    /// Pupil half-widths along and across the bend (mm).
    pub fn pupil(&self) -> (f64, f64) {
        (self.half_along, self.half_across)
    }
    /// Effective focal length of the front in air units, `R'/(η − 1)`.
    pub fn efl(&self) -> f64 {
        self.radius / (self.eta - 1.0)
    }
    /// Reduced depth of the detector below the apex, `T'/η + t_s/n_f` (the `D` of the defocus term).
    pub fn detector_depth(&self) -> f64 {
        self.t_prime / self.eta + self.sheet / self.fill
    }

    /// `m`, the along-bend factor of the base's cylindrical power on the hole path.
    fn base_power(&self) -> f64 {
        1.0 + self.sheet * (self.eta - self.fill) * self.kappa / self.fill
    }

    /// First-order coefficients `(A_b, A_d along, A_d across)` for source vergence `v` (1/mm).
    pub fn a_coefficients(&self, v: f64) -> (f64, f64, f64) {
        let p = (self.eta - 1.0) / self.radius;
        let ab = 1.0 - self.t_prime / self.eta * (p - v);
        let hole = self.sheet / self.fill * (p - v);
        (ab, ab * self.base_power() - hole, ab - hole)
    }

    /// First-order coefficients `(B_b, B_d along)`: a unit source slope moves the landing point by this.
    pub fn b_coefficients(&self) -> (f64, f64) {
        let bb = self.t_prime / self.eta;
        (bb, bb * self.base_power() + self.sheet / self.fill)
    }

    /// Where the ring of pupil radius `h` lands for an on-axis source at `source_z` above the base
    /// (`None`: at infinity). `None` when the ray cannot pass (beyond the sphere, total internal
    /// reflection at the base).
    pub fn ring(&self, h: f64, source_z: Option<f64>) -> Option<Ring> {
        match self.rays {
            Rays::Paraxial => {
                let v = source_z.map_or(0.0, |z| 1.0 / (z - self.t_prime));
                let (ab, ad, ady) = self.a_coefficients(v);
                let weight = source_z.map_or(h, |z| h / (z - self.t_prime).powi(2));
                Some(Ring { base: ab * h, det_along: ad * h, det_across: ady * h, weight })
            }
            Rays::Isoplanatic => self.exact_ring(h, source_z),
        }
    }

    /// The on-axis meridional ray at front height `h`, traced exactly through the sphere `R'` (apex at
    /// `T'`), the flat base and the hole medium; the bent base's first-order power is added along the
    /// bend. The weight is the solid angle per `dh dθ` (`sin α dα/dh`) for a finite source.
    fn exact_ring(&self, h: f64, source_z: Option<f64>) -> Option<Ring> {
        let r = self.radius;
        let root = (r - h) * (r + h);
        if root <= 0.0 {
            return None;
        }
        let zc = self.t_prime - r;
        let zf = zc + root.sqrt();
        let (dx, dz, weight) = match source_z {
            None => (0.0, -1.0, h),
            Some(zs) => {
                let (ex, ez) = (h, zf - zs);
                let l2 = ex * ex + ez * ez;
                let l = l2.sqrt();
                // α = atan2(h, zs − zf(h)); dα/dh = ((zs − zf) + h zf')/l², zf' = −h/√(R² − h²).
                let dalpha = ((zs - zf) - h * h / root.sqrt()) / l2;
                (ex / l, ez / l, h / l * dalpha)
            }
        };
        let (nx, nz) = (h / r, (zf - zc) / r);
        let (d1x, d1z) = refract2(dx, dz, nx, nz, 1.0, self.eta)?;
        if d1z >= 0.0 {
            return None;
        }
        let xb = h + d1x * (zf / -d1z);
        let (d2x, d2z) = refract2(d1x, d1z, 0.0, 1.0, self.eta, self.fill)?;
        let xd = xb + d2x * (self.sheet / -d2z);
        let bend = self.sheet * (self.eta - self.fill) * self.kappa / self.fill * xb;
        Some(Ring { base: xb, det_along: xd + bend, det_across: xd, weight })
    }

    /// Scene coordinate → (source slope `u₀`, on-axis source height or `None`, normalization).
    fn source(&self, scene: Scene, coord: f64) -> (f64, Option<f64>, f64) {
        let w2 = self.pitch * self.pitch;
        match scene {
            Scene::Infinite => (-coord.tan(), None, coord.cos() / w2),
            Scene::Finite(z) => {
                let p = point_source(self.kappa, z, coord, 0.0);
                (-p.x / (p.z - self.t_prime), Some(z), z * z / w2)
            }
        }
    }

    /// PSF value at one scene coordinate (rad at infinity, mm of arc at a finite distance), in the
    /// tracer's units (power per cell area at normal incidence). `tol` is the absolute accuracy of the
    /// pupil integral relative to the whole cell's.
    pub fn power(&self, scene: Scene, coord: f64, tol: f64) -> f64 {
        let (u0, src, norm) = self.source(scene, coord);
        let (bb, bd) = self.b_coefficients();
        let (ax, ay) = (self.half_along, self.half_across);
        let hmax = ax.hypot(ay);
        let r = self.hole_r;
        let integrand = |h: f64| -> f64 {
            let Some(ring) = self.ring(h, src) else { return 0.0 };
            let mut set = CSet::full();
            // Pupil: |h cos θ| ≤ a_x and |h sin θ| ≤ a_y.
            if h > ax {
                let c = ax / h;
                set.intersect(&CSet::one(-c, c));
            }
            if h > ay {
                let cy = ((h - ay) * (h + ay)).sqrt() / h;
                set.intersect(&CSet::two((-1.0, -cy), (cy, 1.0)));
            }
            // Stops: (X_x c + b)² + X_y² (1 − c²) ≤ r².
            set.intersect(&stop_set(ring.base, ring.base, bb * u0 - self.offset, r));
            if !set.is_empty() {
                set.intersect(&stop_set(ring.det_along, ring.det_across, bd * u0 - self.offset, r));
            }
            2.0 * set.theta_measure() * ring.weight
        };
        let whole = match src {
            None => 0.5 * hmax * hmax * 2.0 * std::f64::consts::PI,
            Some(z) => 2.0 * std::f64::consts::PI * (1.0 - (z - self.t_prime) / (z - self.t_prime).hypot(hmax)),
        };
        let mut breaks = vec![0.0, ax.min(ay), ax.max(ay), hmax];
        breaks.extend(self.stop_edges(src, hmax, &[(bb * u0 - self.offset).abs(), (bd * u0 - self.offset).abs()]));
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let mut sum = 0.0;
        for w in breaks.windows(2) {
            let share = tol * whole * (w[1] - w[0]) / hmax;
            sum += adaptive_gk15(&integrand, w[0], w[1], share.max(1e-300), 0);
        }
        norm * sum
    }

    /// Pupil radii where a ring's landing circle touches a shifted stop (`|X_j(h)| = |b_j| ± r`): the
    /// integrand's kinks, and the ends of its support in `h` — given to the integrator so a small stop
    /// image is never stepped over. Each level is located on a 256-step scan of `h` and bisected on the
    /// exact ring; a level crossed twice within one step (at a turning point of `X_j`) is missed, which
    /// costs at most the ring measure between the two crossings.
    fn stop_edges(&self, src: Option<f64>, hmax: f64, shifts: &[f64; 2]) -> Vec<f64> {
        const N: usize = 256;
        let height =
            |h: f64, j: usize| self.ring(h, src).map(|g| if j == 0 { g.base.abs() } else { g.det_along.abs() });
        let samples: Vec<(f64, Option<Ring>)> = (0..=N)
            .map(|i| {
                let h = hmax * i as f64 / N as f64;
                (h, self.ring(h, src))
            })
            .collect();
        let mut out = Vec::new();
        for (j, &b) in shifts.iter().enumerate() {
            for level in [b - self.hole_r, b + self.hole_r] {
                if level <= 0.0 {
                    continue;
                }
                let g = |x: Option<f64>| x.map(|x| x - level);
                for w in samples.windows(2) {
                    let pick = |r: &Option<Ring>| r.map(|r| if j == 0 { r.base.abs() } else { r.det_along.abs() });
                    let (Some(g0), Some(g1)) = (g(pick(&w[0].1)), g(pick(&w[1].1))) else { continue };
                    if (g0 <= 0.0) == (g1 <= 0.0) {
                        continue;
                    }
                    let (mut lo, mut hi) = (w[0].0, w[1].0);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        match g(height(mid, j)) {
                            Some(gm) if (gm <= 0.0) == (g0 <= 0.0) => lo = mid,
                            _ => hi = mid,
                        }
                    }
                    out.push(0.5 * (lo + hi));
                }
            }
        }
        out
    }

    /// The PSF at `coords`.
    pub fn psf(&self, scene: Scene, coords: &[f64], tol: f64) -> Vec<f64> {
        use rayon::prelude::*;
        coords.par_iter().map(|&c| self.power(scene, c, tol)).collect()
    }

    /// Half-width of the PSF's support (scene coordinates): beyond it some stop's disk has left the
    /// pupil. From the largest landing height over the pupil, with a 2 % margin.
    pub fn support(&self, scene: Scene) -> f64 {
        let src = match scene {
            Scene::Infinite => None,
            Scene::Finite(z) => Some(z),
        };
        let hmax = self.half_along.hypot(self.half_across);
        let (mut xb, mut xd) = (0.0f64, 0.0f64);
        for i in 0..=512 {
            if let Some(g) = self.ring(hmax * i as f64 / 512.0, src) {
                xb = xb.max(g.base.abs());
                xd = xd.max(g.det_along.abs().max(g.det_across.abs()));
            }
        }
        let (bb, bd) = self.b_coefficients();
        let u = ((self.hole_r + xb + self.offset.abs()) / bb).min((self.hole_r + xd + self.offset.abs()) / bd) * 1.02;
        match scene {
            Scene::Infinite => u.atan(),
            Scene::Finite(z) => u * (z - self.t_prime),
        }
    }

    /// The first-order widths (see the module doc), in scene coordinates.
    pub fn widths(&self, scene: Scene) -> Widths {
        let (v, len) = match scene {
            Scene::Infinite => (0.0, 1.0),
            Scene::Finite(z) => (1.0 / (z - self.t_prime), z - self.t_prime),
        };
        let (ab, ad, _) = self.a_coefficients(v);
        let (bb, bd) = self.b_coefficients();
        let d = 2.0 * self.hole_r;
        Widths {
            pupil_base: 2.0 * self.half_along * ab.abs() / bb * len,
            stop_base: d / bb * len,
            pupil_detector: 2.0 * self.half_along * ad.abs() / bd * len,
            stop_detector: d / bd * len,
        }
    }

    /// The slit model's FOV: the equal-tail width of `box(P_d) ⊗ box(S_d)` (detector stop only), as an
    /// angle from `o` (eq 1 at a finite distance).
    pub fn slit_fov(&self, scene: Scene, energy: f64) -> f64 {
        let w = self.widths(scene);
        let width = box_conv_width(w.pupil_detector, w.stop_detector, energy);
        self.angle(scene, width)
    }

    fn angle(&self, scene: Scene, width: f64) -> f64 {
        match scene {
            Scene::Infinite => width,
            Scene::Finite(z) => eq1_fov(width, z, self.kappa),
        }
    }

    /// The model's FOV: the PSF on `samples` uniform points over the support, its equal-tail width
    /// holding `energy` (the same trapezoid cumulative as `FOV_sim`).
    pub fn fov(&self, scene: Scene, energy: f64, samples: usize, tol: f64) -> Result<ModelFov, OpticsError> {
        let half = self.support(scene);
        let n = samples.max(3);
        let coords: Vec<f64> = (0..n).map(|i| -half + 2.0 * half * i as f64 / (n - 1) as f64).collect();
        let p = self.psf(scene, &coords, tol);
        let (lo, hi) =
            equal_tail(&coords, &p, energy).ok_or(OpticsError::NoSignal { half_range_deg: half.to_degrees() })?;
        Ok(ModelFov { width: hi - lo, angle: self.angle(scene, hi - lo), lo, hi })
    }
}

/// Equal-tail width holding `energy` of `box(p) ⊗ box(s)` (full widths `p`, `s ≥ 0`): the trapezoid
/// with base `p + s` and top `|p − s|`. With `τ = (1 − energy)/2`, `P = max`, `S = min`: if the tail
/// lies on the ramp (`τP ≤ S/2`) the width is `P + S − 2√(2τPS)`, else `(1 − 2τ)P`.
pub fn box_conv_width(p: f64, s: f64, energy: f64) -> f64 {
    let (big, small) = if p >= s { (p, s) } else { (s, p) };
    let tau = 0.5 * (1.0 - energy);
    if tau * big <= 0.5 * small {
        big + small - 2.0 * (2.0 * tau * big * small).sqrt()
    } else {
        (1.0 - 2.0 * tau) * big
    }
}

/// 2-D vector Snell (unit `d`, unit normal `n` facing the incident side), `None` on total reflection.
fn refract2(dx: f64, dz: f64, nx: f64, nz: f64, n1: f64, n2: f64) -> Option<(f64, f64)> {
    let ratio = n1 / n2;
    let c = -(dx * nx + dz * nz);
    let k = 1.0 - ratio * ratio * (1.0 - c * c);
    if k < 0.0 {
        return None;
    }
    let f = ratio * c - k.sqrt();
    Some((ratio * dx + f * nx, ratio * dz + f * nz))
}

/// A subset of `cos θ ∈ [−1, 1]` as at most four sorted disjoint intervals.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CSet {
    iv: [(f64, f64); 4],
    n: usize,
}

impl CSet {
    fn empty() -> Self {
        Self { iv: [(0.0, 0.0); 4], n: 0 }
    }
    fn full() -> Self {
        Self::one(-1.0, 1.0)
    }
    fn one(lo: f64, hi: f64) -> Self {
        let mut s = Self::empty();
        s.push(lo, hi);
        s
    }
    fn two(a: (f64, f64), b: (f64, f64)) -> Self {
        let mut s = Self::empty();
        s.push(a.0, a.1);
        s.push(b.0, b.1);
        s
    }
    /// Add `[lo, hi] ∩ [−1, 1]` if not empty. Four slots suffice: the integrand intersects the full
    /// set with one interval, then sets of at most two, and `n` disjoint intervals ∩ `m` make at most
    /// `n + m − 1`.
    fn push(&mut self, lo: f64, hi: f64) {
        let (lo, hi) = (lo.max(-1.0), hi.min(1.0));
        debug_assert!(!(lo < hi && self.n >= 4), "CSet overflow");
        if lo < hi && self.n < 4 {
            self.iv[self.n] = (lo, hi);
            self.n += 1;
        }
    }
    fn is_empty(&self) -> bool {
        self.n == 0
    }
    fn intersect(&mut self, other: &CSet) {
        let mut out = CSet::empty();
        for &(a, b) in &self.iv[..self.n] {
            for &(c, d) in &other.iv[..other.n] {
                out.push(a.max(c), b.min(d));
            }
        }
        *self = out;
    }
    /// Measure in `θ ∈ [0, π]` of the set (`θ = acos c`).
    fn theta_measure(&self) -> f64 {
        self.iv[..self.n].iter().map(|&(lo, hi)| lo.acos() - hi.acos()).sum()
    }
}

/// `{c ∈ [−1, 1] : (X_x c + b)² + X_y²(1 − c²) ≤ r²}`: a ring of landing radius `X_x` (along) and
/// `X_y` (across), shifted by `b` along the bend, inside a stop of radius `r`. The quadratic is
/// `αc² + 2βc + γ` with `α = X_x² − X_y²` (tiny: the base power), `β = X_x b`, `γ = X_y² + b² − r²`.
fn stop_set(xx: f64, xy: f64, b: f64, r: f64) -> CSet {
    let alpha = (xx - xy) * (xx + xy);
    let beta = xx * b;
    let gamma = (xy - r) * (xy + r) + b * b;
    let scale = xx * xx + xy * xy + b * b + r * r;
    if alpha.abs() <= 1e-15 * scale {
        // Linear: 2βc + γ ≤ 0.
        if beta == 0.0 {
            return if gamma <= 0.0 { CSet::full() } else { CSet::empty() };
        }
        let c0 = -gamma / (2.0 * beta);
        return if beta > 0.0 { CSet::one(-1.0, c0) } else { CSet::one(c0, 1.0) };
    }
    let disc = beta * beta - alpha * gamma;
    if disc < 0.0 {
        return if alpha < 0.0 { CSet::full() } else { CSet::empty() };
    }
    let q = -(beta + disc.sqrt().copysign(beta));
    let (mut c1, mut c2) = (q / alpha, if q != 0.0 { gamma / q } else { 0.0 });
    if c1 > c2 {
        std::mem::swap(&mut c1, &mut c2);
    }
    if alpha > 0.0 {
        CSet::one(c1, c2)
    } else {
        CSet::two((-1.0, c1), (c2, 1.0))
    }
}

const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights of the 7-point rule on the odd Kronrod nodes `XGK[1], XGK[3], XGK[5], XGK[7]`.
const WG: [f64; 4] =
    [0.129_484_966_168_869_7, 0.279_705_391_489_276_7, 0.381_830_050_505_118_9, 0.417_959_183_673_469_4];

/// Gauss–Kronrod 7/15 on `[a, b]`: (Kronrod estimate, |Kronrod − Gauss|).
fn gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let fc = f(c);
    let (mut k, mut g) = (WGK[7] * fc, WG[3] * fc);
    for i in 0..7 {
        let s = f(c - h * XGK[i]) + f(c + h * XGK[i]);
        k += WGK[i] * s;
        if i % 2 == 1 {
            g += WG[i / 2] * s;
        }
    }
    (k * h, ((k - g) * h).abs())
}

/// Adaptive bisection of [`gk15`] until the error estimate of each piece is within its share of `tol`.
fn adaptive_gk15(f: &impl Fn(f64) -> f64, a: f64, b: f64, tol: f64, depth: u32) -> f64 {
    let (k, err) = gk15(f, a, b);
    if err <= tol || depth >= 40 || b - a < 1e-13 {
        return k;
    }
    let m = 0.5 * (a + b);
    adaptive_gk15(f, a, m, 0.5 * tol, depth + 1) + adaptive_gk15(f, m, b, 0.5 * tol, depth + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ETA: f64 = 1.41;

    fn ap(sheet: f64, hole: f64) -> Aperture {
        Aperture::new(sheet, hole, 1.0).unwrap()
    }

    #[test]
    fn kronrod_nodes_are_exact_to_degree_22() {
        // A 15-point Kronrod rule integrates polynomials of degree 3·7 + 1 = 22 exactly, the 7-point
        // Gauss rule degree 13: ∫₀¹ x²² = 1/23, ∫₀¹ x¹³ = 1/14.
        let (k, _) = gk15(&|x: f64| x.powi(22), 0.0, 1.0);
        assert!((k - 1.0 / 23.0).abs() < 1e-15, "{k}");
        let (k, e) = gk15(&|x: f64| x.powi(13), 0.0, 1.0);
        assert!((k - 1.0 / 14.0).abs() < 1e-15 && e < 1e-15, "{k} {e}");
        // Adaptive on a √-kink (the stop edges): ∫₀¹ √|x − 0.3| = (0.3^1.5 + 0.7^1.5)·2/3.
        let v = adaptive_gk15(&|x: f64| (x - 0.3f64).abs().sqrt(), 0.0, 1.0, 1e-12, 0);
        assert!((v - (0.3f64.powf(1.5) + 0.7f64.powf(1.5)) * 2.0 / 3.0).abs() < 1e-11, "{v}");
    }

    #[test]
    fn box_conv_width_limits() {
        // Two equal boxes: a triangle of base 2, whose 85 % interval is ±(1 − √0.15).
        assert!((box_conv_width(1.0, 1.0, 0.85) - 2.0 * (1.0 - 0.15f64.sqrt())).abs() < 1e-15);
        // A box with a negligible partner: 85 % of its width.
        assert!((box_conv_width(2.0, 0.0, 0.85) - 1.7).abs() < 1e-15);
        assert_eq!(box_conv_width(0.3, 2.0, 0.85), box_conv_width(2.0, 0.3, 0.85));
        // Against the sampled trapezoid.
        let (p, s) = (1.0, 0.4);
        let x: Vec<f64> = (0..=20000).map(|i| -1.0 + i as f64 / 10000.0).collect();
        let f: Vec<f64> = x.iter().map(|&x| ((0.5 * (p + s) - x.abs()).min(s).min(p)).max(0.0)).collect();
        let (lo, hi) = equal_tail(&x, &f, 0.85).unwrap();
        assert!((hi - lo - box_conv_width(p, s, 0.85)).abs() < 1e-6, "{}", hi - lo);
    }

    #[test]
    fn on_axis_power_is_the_disk_in_the_square() {
        // Flat, paraxial, on axis: the pupil square (side w) inside the smaller stop disk of radius
        // R = r/max|A_j|; area πR² if inside, the square minus four segments if it crosses, w² if it
        // covers the square. R = 7.5, T = 23: A_b = 0.1082, A_d ≈ −0.0011 (the base stop is the limit).
        for (w, sheet, hole) in [(7.0, 2.0, 0.5), (1.0, 2.0, 0.5), (4.0, 2.0, 0.5), (7.0, 0.5, 2.0)] {
            let m = StopModel::new(w, ETA, &ap(sheet, hole), 0.0, 23.0, 7.5, Rays::Paraxial).unwrap();
            let (ab, ad, _) = m.a_coefficients(0.0);
            let rr = 0.5 * hole / ab.abs().max(ad.abs());
            let a = 0.5 * w;
            let area = if rr <= a {
                std::f64::consts::PI * rr * rr
            } else if rr >= a * 2f64.sqrt() {
                w * w
            } else {
                std::f64::consts::PI * rr * rr - 4.0 * (rr * rr * (a / rr).acos() - a * (rr * rr - a * a).sqrt())
            };
            let got = m.power(Scene::Infinite, 0.0, 1e-12);
            assert!((got - area / (w * w)).abs() < 1e-10, "w {w}: {got} vs {}", area / (w * w));
        }
    }

    #[test]
    fn off_axis_disk_inside_the_pupil_keeps_its_area() {
        // A defocused flat lens (R = 6: focus inside the silicone) has both stop disks small; shifted
        // off axis but still inside the square and inside each other, the power is π R_min²/w².
        let m = StopModel::new(7.0, ETA, &ap(2.0, 0.5), 0.0, 23.0, 6.0, Rays::Paraxial).unwrap();
        let (ab, ad, _) = m.a_coefficients(0.0);
        let (bb, bd) = m.b_coefficients();
        let psi: f64 = 0.002;
        let u = -psi.tan();
        let (cb, cd) = (-bb * u / ab, -bd * u / ad);
        let (rb, rd) = (0.25 / ab.abs(), 0.25 / ad.abs());
        assert!(rd + (cd - cb).abs() < rb && cd.abs() + rd < 3.5, "geometry of the check");
        let got = m.power(Scene::Infinite, psi, 1e-12);
        let want = psi.cos() * std::f64::consts::PI * rd * rd / 49.0;
        assert!((got - want).abs() < 1e-10, "{got} vs {want}");
    }

    #[test]
    fn point_detector_at_the_base_gives_the_limiting_ray_fov() {
        // With the detector at the base (t_s → 0) and a hole → 0 the PSF is a box of width
        // 2a'|A_b|/B_b = limiting_ray_fov: for the flat prototype FOV_fix, for the lens eq 5 designs
        // (f = f_des) at κT = 0.085 exactly FOV_des = wκ. The 85 % width is 0.85 of it, up to the
        // hole's relative size.
        let flat = StopModel::new(7.0, ETA, &ap(1e-6, 1e-3), 0.0, 23.0, 7.5, Rays::Paraxial).unwrap();
        let want = 0.85 * crate::optics::closed::fov_fix(ETA, 7.0, 7.5, 23.0);
        let got = flat.fov(Scene::Infinite, 0.85, 4001, 1e-10).unwrap().width;
        assert!((got / want - 1.0).abs() < 2e-3, "{got} vs {want}");
        let (t, kt) = (23.0_f64, 0.085_f64);
        let kappa = kt / t;
        let t1 = 2.0 * t / ((1.0 + 2.0 * kt).sqrt() + 1.0);
        let f = crate::optics::closed::f_des(ETA, kappa, t1);
        let r_des = f * (ETA - 1.0) / ETA;
        let m = StopModel::new(7.0, ETA, &ap(1e-6, 1e-3), kappa, t1, r_des, Rays::Paraxial).unwrap();
        // The model's pupil edge sits at the front's edge height, not the apex: scale by hand.
        let edge = t1 - (r_des - (r_des * r_des - 12.25_f64).sqrt());
        let want = 0.85 * 7.0 * kappa * (1.0 + kappa * edge) / (1.0 + kappa * t1);
        let got = m.fov(Scene::Infinite, 0.85, 4001, 1e-10).unwrap().width;
        assert!((got / want - 1.0).abs() < 2e-3, "{got} vs {want} (FOV_des {})", 7.0 * kappa);
    }

    #[test]
    fn isoplanatic_tends_to_paraxial_for_small_cells() {
        // Spherical aberration shrinks like (w/R)²: the two ray models' FOV differ less and less.
        let mut last = f64::INFINITY;
        for w in [4.0, 2.0, 1.0] {
            let fov = |rays| {
                StopModel::new(w, ETA, &ap(2.0, 0.5), 0.0, 23.0, 6.0, rays)
                    .unwrap()
                    .fov(Scene::Infinite, 0.85, 801, 1e-9)
                    .unwrap()
                    .width
            };
            let d = (fov(Rays::Isoplanatic) / fov(Rays::Paraxial) - 1.0).abs();
            assert!(d < last / 2.5, "w {w}: {d} (previous {last})");
            last = d;
        }
        assert!(last < 5e-3, "{last}");
    }

    #[test]
    fn exact_ring_matches_hand_refraction() {
        // A ray parallel to the axis at h: incidence asin(h/R), refraction asin(h/(ηR)), then the
        // plane base into air (sin γ = η sin δ), 2 mm to the detector.
        let m = StopModel::new(7.0, ETA, &ap(2.0, 0.5), 0.0, 23.0, 7.5, Rays::Isoplanatic).unwrap();
        for h in [0.5, 2.0, 3.5, 4.9] {
            let delta = (h / 7.5f64).asin() - (h / (ETA * 7.5)).asin();
            let zh = 23.0 - (7.5 - (7.5f64 * 7.5 - h * h).sqrt());
            let xb = h - zh * delta.tan();
            let xd = xb - 2.0 * (ETA * delta.sin()).asin().tan();
            let g = m.ring(h, None).unwrap();
            assert!((g.base - xb).abs() < 1e-12 && (g.det_along - xd).abs() < 1e-12, "h {h}: {g:?} vs {xb} {xd}");
        }
    }

    #[test]
    fn finite_scene_converges_to_infinity_like_one_over_z() {
        // Bent (κT = 0.05 with eq 7's T' and a stiff R'): the angle from o at distance z approaches the
        // plane-wave width with an error ∝ 1/z — doubling z halves it.
        let kappa = 0.05 / 23.0;
        let t1 = 2.0 * 23.0 / (1.1f64.sqrt() + 1.0);
        let m = StopModel::new(7.0, ETA, &ap(2.0, 0.5), kappa, t1, 8.3, Rays::Paraxial).unwrap();
        let inf = m.fov(Scene::Infinite, 0.85, 2001, 1e-10).unwrap().angle;
        // The 1/z² term is visible too: the ratio approaches 2 with a deviation that halves.
        let e: Vec<f64> = [2000.0, 4000.0, 8000.0, 16000.0]
            .iter()
            .map(|&z| m.fov(Scene::Finite(z), 0.85, 2001, 1e-10).unwrap().angle - inf)
            .collect();
        let dev: Vec<f64> = (0..3).map(|k| e[k] / e[k + 1] - 2.0).collect();
        assert!(dev.iter().all(|d| d.abs() < 0.2), "{e:?} {dev:?}");
        assert!((dev[0] / dev[1] - 2.0).abs() < 0.3 && (dev[1] / dev[2] - 2.0).abs() < 0.3, "{e:?} {dev:?}");
        // Flat at a finite distance: the angle from o is 0 (eq 1), the arc width is not.
        let flat = StopModel::new(7.0, ETA, &ap(2.0, 0.5), 0.0, 23.0, 7.5, Rays::Paraxial).unwrap();
        let f = flat.fov(Scene::Finite(500.0), 0.85, 801, 1e-9).unwrap();
        assert_eq!(f.angle, 0.0);
        assert!(f.width > 1.0, "{}", f.width);
    }
}
