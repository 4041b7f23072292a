//! The exact 3-D tracer: one lens cell with its ring of neighbours, bent or flat, and its aperture.
//!
//! Surfaces, in the order light meets them:
//! 1. the front patches of the cells `|k|, |j| <= ring` — the fitted sphere of the deformation model
//!    clipped to its (wedge-shaped) cell, or the exact mapped surface `{(map(x, front_z(x, y)), y)}`
//!    intersected by Newton on its parameters; a ray is given to whichever patch it meets first, so
//!    light entering a neighbour is traced through the neighbour;
//! 2. the bent base `κ(X² + Z²) + 2Z = 0` (the plane `Z = 0` when flat), where the aperture sheet is
//!    opaque except in the holes: a hole is a circular cylinder of diameter `hole_diameter` whose axis
//!    is the base normal at its cell centre; light entering it refracts from the silicone into
//!    `fill_index` (total internal reflection is followed back into the silicone);
//! 3. the hole wall (absorbing) and the detector, the sheet's far face at depth `sheet_thickness`,
//!    concentric with the base.
//!
//! The silicone is one body: below the front there are no internal walls, so a ray may reach any hole.
//! Radiometry is geometric with unit transmission by default; [`LensSystem::with_fresnel`] weights
//! each detected ray by the unpolarized Fresnel transmittance of its two refractions (the measured
//! effect on `FOV_sim` is in the tests). Every ray ends in exactly one [`Fate`].

use glam::{DMat2, DVec2, DVec3};
use std::sync::Arc;

use super::surrogate::Surrogate;
use super::{atanc, positive, OpticsError};
use crate::geometry::cell::LensCell;
use crate::mechanics::analytic::sinc;
use crate::mechanics::{check_kappa_t, DeformedCell, Neighbours, PlaneMap};

/// A ray: origin and unit direction (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

/// The aperture sheet under the lens array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aperture {
    sheet_thickness: f64,
    hole_diameter: f64,
    fill_index: f64,
}

impl Aperture {
    /// `fill_index` is the refractive index of what fills the holes (1.0 = air).
    pub fn new(sheet_thickness: f64, hole_diameter: f64, fill_index: f64) -> Result<Self, OpticsError> {
        positive("aperture.sheet_thickness", sheet_thickness)?;
        positive("aperture.hole_diameter", hole_diameter)?;
        if !(fill_index.is_finite() && fill_index >= 1.0) {
            return Err(OpticsError::BadParameter {
                name: "aperture.fill_index",
                value: fill_index,
                constraint: ">= 1",
            });
        }
        Ok(Self { sheet_thickness, hole_diameter, fill_index })
    }
    pub fn sheet_thickness(&self) -> f64 {
        self.sheet_thickness
    }
    pub fn hole_diameter(&self) -> f64 {
        self.hole_diameter
    }
    pub fn fill_index(&self) -> f64 {
        self.fill_index
    }
}

/// Which front surface of a deformed cell the tracer uses: the exact one costs a Newton solve on the
/// surface parameters (to 1e-13 mm) per ray, the fitted sphere one quadratic (~10x faster). The
/// variants' doc comments are the `--front` help text; the names are clap's (kebab-case), the ones the
/// spec's `optics.front` accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum FrontModel {
    /// The deformation model's exact mapped surface (Newton intersection).
    #[default]
    Exact,
    /// The model's fitted sphere (R', apex): faster, approximate.
    FittedSphere,
    /// The fitted sphere plus a polynomial height correction fitted to the exact front, traced in
    /// the SIMD filter: ~10x faster than exact, close to it (its error is measured per run).
    Surrogate,
}

impl FrontModel {
    /// The stable name (as `&'static str` for reports; equal to clap's value name, tested).
    pub fn name(self) -> &'static str {
        match self {
            FrontModel::Exact => "exact",
            FrontModel::FittedSphere => "fitted-sphere",
            FrontModel::Surrogate => "surrogate",
        }
    }
}

/// How a ray ended. Exactly one per ray, so the counts add up to the rays launched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fate {
    /// Reached the detector through a hole (`Outcome::cell` says which).
    Detected,
    /// Met the opaque top face of the aperture sheet.
    AbsorbedSheet,
    /// Met the wall of a hole.
    AbsorbedWall,
    /// Passed outside the modelled ring of front patches (entered a cell the model does not hold).
    Missed,
    /// Left through the front back into the scene (after total internal reflection).
    Escaped,
    /// Still bouncing after [`MAX_EVENTS`] surface events.
    BounceLimit,
    /// Newton on an exact surface did not converge (reported, never silently dropped).
    NoConvergence,
}

/// Surface events after which a ray is given up (`Fate::BounceLimit`).
pub const MAX_EVENTS: usize = 16;

/// The end of a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    pub fate: Fate,
    /// Cell `(k, j)` whose front the ray entered (`k` along the bend); `(i32::MIN, _)` if none.
    pub entry: (i32, i32),
    /// Cell `(k, j)` where the ray ended (its hole for `Detected`/`AbsorbedWall`).
    pub cell: (i32, i32),
    /// End point in the frame of `cell` (for `Detected`: the point on the detector, hole axis at 0).
    pub local: DVec3,
    /// Direction at the end, in the frame of `cell`.
    pub dir: DVec3,
}

/// A ray's path with the aperture sheet made transparent ([`LensSystem::trace_unclipped`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnclippedPath {
    pub front: DVec3,
    pub in_lens: DVec3,
    pub base: DVec3,
    pub in_hole: DVec3,
    pub detector: DVec3,
}

/// Vector Snell refraction of unit `d` at a surface with unit normal `n` facing the incident side
/// (`d·n < 0`), from index `n1` into `n2`. `None` on total internal reflection. The result is unit.
#[inline]
pub fn refract(d: DVec3, n: DVec3, n1: f64, n2: f64) -> Option<DVec3> {
    let r = n1 / n2;
    let c = -d.dot(n);
    let k = 1.0 - r * r * (1.0 - c * c);
    if k < 0.0 {
        None
    } else {
        Some(r * d + (r * c - k.sqrt()) * n)
    }
}

/// Unpolarized Fresnel transmittance `1 − (R_s + R_p)/2` of a refraction from index `n1` into `n2`,
/// with `cos_i`, `cos_t` the cosines of the incidence and refraction angles (both `>= 0`).
#[inline]
pub fn fresnel_transmittance(n1: f64, n2: f64, cos_i: f64, cos_t: f64) -> f64 {
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    1.0 - 0.5 * (rs * rs + rp * rp)
}

/// Mirror reflection of `d` at unit normal `n`.
#[inline]
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    d - 2.0 * d.dot(n) * n
}

/// Smallest root `> eps` of `aλ² + 2bλ + c = 0` (stable: no cancellation, `a = 0` allowed).
#[inline]
fn first_root(a: f64, b: f64, c: f64, eps: f64) -> Option<f64> {
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let q = -(b + disc.sqrt().copysign(b));
    let r1 = if q != 0.0 { c / q } else { f64::INFINITY };
    let r2 = if a != 0.0 { q / a } else { f64::INFINITY };
    let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
    if lo > eps {
        Some(lo)
    } else if hi > eps && hi.is_finite() {
        Some(hi)
    } else {
        None
    }
}

/// First crossing `λ > eps` of the ray with the concentric surface through `(0, h)`:
/// `κ(X² + Z² − h²) + 2(Z − h) = 0` (exact; the plane `Z = h` at `κ = 0`).
#[inline]
fn concentric_hit(kappa: f64, h: f64, p: DVec3, d: DVec3, eps: f64) -> Option<f64> {
    let a = kappa * (d.x * d.x + d.z * d.z);
    let b = kappa * (p.x * d.x + p.z * d.z) + d.z;
    let c = kappa * (p.x * p.x + p.z * p.z - h * h) + 2.0 * (p.z - h);
    first_root(a, b, c, eps)
}

/// A front-surface hit: the ray parameter λ, the cell `(i, j)` hit, the global outward normal.
type FrontHit = (f64, (i32, i32), DVec3);

/// Rigid placement of cell `k` along the bend: local (cell) coordinates → tracer coordinates,
/// `P = R(θ)p + t` with `θ = κkw`, `R(θ)` taking `+z` to `(sin θ, cos θ)` and `t` the image of the
/// cell's base centre `o + (1/κ)(sin θ, cos θ)`, written through `sinc` so it is exact at `κ = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Frame {
    pub(super) c: f64,
    pub(super) s: f64,
    pub(super) tx: f64,
    pub(super) tz: f64,
}

impl Frame {
    fn new(kappa: f64, pitch: f64, k: i32) -> Self {
        let arc = k as f64 * pitch;
        let theta = kappa * arc;
        let (s, c) = theta.sin_cos();
        let half = 0.5 * theta;
        Self { c, s, tx: arc * sinc(theta), tz: -arc * half.sin() * sinc(half) }
    }
    #[inline]
    fn to_local_p(self, p: DVec3) -> DVec3 {
        let (dx, dz) = (p.x - self.tx, p.z - self.tz);
        DVec3::new(dx * self.c - dz * self.s, p.y, dx * self.s + dz * self.c)
    }
    #[inline]
    pub(super) fn to_local_d(self, d: DVec3) -> DVec3 {
        DVec3::new(d.x * self.c - d.z * self.s, d.y, d.x * self.s + d.z * self.c)
    }
    #[inline]
    pub(super) fn to_global_p(self, p: DVec3) -> DVec3 {
        DVec3::new(p.x * self.c + p.z * self.s + self.tx, p.y, -p.x * self.s + p.z * self.c + self.tz)
    }
    #[inline]
    fn to_global_d(self, d: DVec3) -> DVec3 {
        DVec3::new(d.x * self.c + d.z * self.s, d.y, -d.x * self.s + d.z * self.c)
    }
}

/// The front surface as the tracer holds it (local frame of a cell).
#[derive(Debug, Clone)]
pub(super) enum Front {
    Sphere {
        centre: DVec3,
        radius: f64,
    },
    Mapped {
        map: Arc<dyn PlaneMap>,
        centre: DVec3,
        radius: f64,
    },
    /// The fitted sphere with a height correction ([`super::surrogate`]).
    Surrogate(Arc<Surrogate>),
}

/// Newton settings for exact surfaces: converged when the step is below `NEWTON_TOL` mm.
const NEWTON_TOL: f64 = 1e-13;
const NEWTON_MAX: usize = 40;
/// Samples of the ray's segment between the front's bound levels in the bracketing search that backs
/// Newton up ([`LensSystem::mapped_bracketed`]): its resolution along the ray.
const BRACKET_SAMPLES: usize = 64;

/// What Newton on the mapped front found: a converged `(λ, material x)` with the map's gradient at
/// the last iterate (within the tolerance of the root: the normal is built from it, one map evaluation
/// fewer per hit), or nothing it can vouch for.
enum Newton {
    Hit(f64, f64, DMat2),
    Failed,
}

/// One lens with its `ring` of neighbours on each side (along and across the bend), its aperture
/// and detector, bent to curvature `κ` (or flat). Immutable and `Sync`: trace from many threads.
#[derive(Debug, Clone)]
pub struct LensSystem {
    cell: LensCell,
    eta: f64,
    aperture: Aperture,
    pub(super) kappa: f64,
    pub(super) ring: i32,
    /// The cells along the bend that hold a front patch: `-ring ..= ring`, cut at a strip's free face
    /// ([`Neighbours`]: past the array's last lens there is no silicone and no hole).
    pub(super) k_lo: i32,
    pub(super) k_hi: i32,
    /// The cells along the bend whose hole a ray may reach: one more than the patches on a side that
    /// repeats (a hole just outside the ring is still reachable), the patches' own on a free side.
    pub(super) hole_lo: i32,
    pub(super) hole_hi: i32,
    /// A mapped front's patch per cell `k_lo ..= k_hi` (index `k − k_lo`), each its own lens's field in
    /// its own frame: a strip's real neighbours ([`Neighbours::maps`]). `None`: every patch is a copy
    /// of this lens's.
    pub(super) patch_maps: Option<Arc<[Arc<dyn PlaneMap>]>>,
    pub(super) front: Front,
    front_model: FrontModel,
    /// Frames for `k = -(ring + 2) ..= ring + 2` (holes just outside the ring are still reachable).
    frames: Vec<Frame>,
    pub(super) z_top: f64,
    pub(super) z_bot: f64,
    /// Conservative range of the arc coordinate ([`LensSystem::arc_of`], local frame) of the mapped
    /// front patch over its cell (`(−∞, ∞)` for other fronts): a ray segment or radial line outside it
    /// cannot meet the patch, so Newton and the bracketing search are skipped ([`Self::bound_front`]).
    pub(super) patch_arcs: (f64, f64),
    /// With real neighbours, each patch's own range (index `k − k_lo`; `patch_arcs` is their union).
    patch_arcs_k: Vec<(f64, f64)>,
    /// Wedge test of a local point: inside iff `|x| cos β − z sin β <= wedge_d`, `β = κw/2`.
    pub(super) wedge_c: f64,
    pub(super) wedge_s: f64,
    pub(super) wedge_d: f64,
    pub(super) r_hole2: f64,
    /// Weight detected rays by their Fresnel transmittance ([`LensSystem::with_fresnel`]).
    fresnel: bool,
    /// A height perturbation of the material front (a cast dimple's form error), or `None`.
    pub(super) field: Option<Arc<dyn FrontField>>,
    /// Whether [`LensSystem::column_plan`] may use the `f32` filter (off: every ray in `f64`, the
    /// reference the filter is measured against).
    pub(super) filter: bool,
    /// The filter's plan of the mapped front at the default margin ([`LensSystem::column_plan`] runs per
    /// tile of every scan coordinate; the plan depends only on the front): built on first use.
    pub(super) mapped_cache: std::sync::OnceLock<Option<Arc<super::column::MappedPlan>>>,
    /// The filter's plans of the real neighbours' patches at the default margin, built on first use.
    pub(super) patch_plans_cache: std::sync::OnceLock<Option<Arc<[Arc<super::column::MappedPlan>]>>>,
    /// The filter's wall-band table ([`LensSystem::column_plan`]), built on first use.
    pub(super) band_cache: std::sync::OnceLock<Arc<[f32]>>,
    /// The filter's radial-band table ([`LensSystem::column_plan`]), built on first use.
    pub(super) radial_band_cache: std::sync::OnceLock<Arc<[f32]>>,
}

/// A smooth height perturbation of the undeformed front, `z = front_z(x, y) + δ(x, y)` in the cell's
/// material coordinates (mm; positive = more silicone), with its gradient: a cast lens's form error,
/// carried through the deformation map like the front itself ([`LensSystem::with_front_field`]).
pub trait FrontField: Send + Sync + std::fmt::Debug {
    fn height(&self, x: f64, y: f64) -> f64;
    /// `(∂δ/∂x, ∂δ/∂y)`.
    fn gradient(&self, x: f64, y: f64) -> (f64, f64);
    /// The field as the bilinear grid it is, when it is one ([`FieldGrid`]): the `f32` column filter
    /// then evaluates it as [`FrontField::height`] does. `None` (the default): rays through a front
    /// carrying this field are traced in `f64`.
    fn grid(&self) -> Option<FieldGrid> {
        None
    }
}

/// A [`FrontField`] that is bilinear on a regular grid: at material `(x, y)` the grid coordinates are
/// `f = clamp(a + b·(x, y), 0, n − 1)`, the cell `i = min(⌊f⌋, n − 2)`, `u = f − i`, and
/// `δ = bilinear(values)` with `∂δ/∂x = ∂δ/∂u · b.x` (likewise `y`); `values` row-major, `nx` per row.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldGrid {
    pub a: DVec2,
    pub b: DVec2,
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
}

impl LensSystem {
    /// The undeformed (flat) lens.
    pub fn flat(cell: LensCell, eta: f64, aperture: Aperture, ring: u32) -> Result<Self, OpticsError> {
        let front = Front::Sphere { centre: DVec3::new(0.0, 0.0, cell.centre_z()), radius: cell.radius() };
        Self::build(cell, eta, aperture, 0.0, ring, &Neighbours::default(), front, FrontModel::FittedSphere)
    }

    /// A lens deformed by a mechanics model, traced with its fitted sphere or its exact surface.
    pub fn deformed(
        cell: LensCell,
        eta: f64,
        aperture: Aperture,
        deformed: &DeformedCell,
        model: FrontModel,
        ring: u32,
    ) -> Result<Self, OpticsError> {
        let kappa = deformed.kappa;
        check_kappa_t(kappa * cell.thickness())?;
        let r = positive("deformed.r_prime", deformed.r_prime)?;
        let apex = deformed.apex;
        // The sphere's axis is the radial line through the apex: direction ∝ (κX, 1 + κZ).
        let axis = DVec2::new(kappa * apex.x, 1.0 + kappa * apex.y).normalize();
        let c2 = apex - r * axis;
        let centre = DVec3::new(c2.x, 0.0, c2.y);
        let front = match model {
            FrontModel::FittedSphere => Front::Sphere { centre, radius: r },
            FrontModel::Exact | FrontModel::Surrogate => Front::Mapped { map: deformed.map.clone(), centre, radius: r },
        };
        let sys = Self::build(cell, eta, aperture, kappa, ring, &deformed.neighbours, front, FrontModel::Exact)?;
        if model == FrontModel::Surrogate {
            return sys.surrogate_of();
        }
        Ok(sys)
    }

    /// This system with its front replaced by the [`Surrogate`] fitted to it (sampled through
    /// [`LensSystem::front_point`], so any front the system holds is fitted as it is).
    pub fn surrogate_of(&self) -> Result<Self, OpticsError> {
        let (centre, radius) = match &self.front {
            Front::Sphere { centre, radius } | Front::Mapped { centre, radius, .. } => (*centre, *radius),
            Front::Surrogate(s) => (s.centre, s.radius),
        };
        let s = Surrogate::fit(&|x, y| self.front_point_local(x, y), self.cell.pitch(), centre, radius).ok_or(
            OpticsError::BadParameter {
                name: "array.lens_radius",
                value: radius,
                constraint: "such that the fitted sphere covers the deformed cell (no surrogate front)",
            },
        )?;
        let front = Front::Surrogate(Arc::new(s));
        let mut sys = Self::build(
            self.cell,
            self.eta,
            self.aperture,
            self.kappa,
            self.ring as u32,
            &self.neighbours(),
            front,
            FrontModel::Surrogate,
        )?;
        sys.fresnel = self.fresnel;
        Ok(sys)
    }

    /// The same lens with its cast front perturbed by `field` (the exact front, Newton on the map of the
    /// perturbed material surface; [`LensSystem::surrogate_of`] then fits the SIMD front to it). Only an
    /// exact front carries a field: for a fitted sphere it is an error.
    pub fn with_front_field(mut self, field: Arc<dyn FrontField>) -> Result<Self, OpticsError> {
        if !matches!(self.front, Front::Mapped { .. }) {
            return Err(OpticsError::BadParameter {
                name: "optics.front",
                value: f64::NAN,
                constraint: "exact, for a front with a form error",
            });
        }
        self.field = Some(field);
        self.mapped_cache = std::sync::OnceLock::new();
        self.patch_plans_cache = std::sync::OnceLock::new();
        self.band_cache = std::sync::OnceLock::new();
        self.radial_band_cache = std::sync::OnceLock::new();
        self.bound_front();
        Ok(self)
    }

    /// The same lens with every column traced ray by ray in `f64` (`filter = false`): the reference the
    /// `f32` filter's fates are measured against (they are the same, ray for ray; tested and benched).
    pub fn with_filter(mut self, filter: bool) -> Self {
        self.filter = filter;
        self
    }

    /// The material front's height at `(x, y)`: the sphere's plus the field's.
    #[inline]
    pub(super) fn material_front(&self, x: f64, y: f64) -> f64 {
        self.cell.front_z(x, y) + self.field.as_ref().map_or(0.0, |f| f.height(x, y))
    }

    /// The surrogate front's fit and its measured geometric error (`None` unless the front model is
    /// [`FrontModel::Surrogate`]).
    pub fn surrogate(&self) -> Option<&Surrogate> {
        match &self.front {
            Front::Surrogate(s) => Some(s),
            _ => None,
        }
    }

    /// `kappa` is in eq 7's domain: [`Self::flat`] passes 0, [`Self::deformed`] checks it.
    #[allow(clippy::too_many_arguments)] // the cell, its optics, its bend and ring, and its front
    fn build(
        cell: LensCell,
        eta: f64,
        aperture: Aperture,
        kappa: f64,
        ring: u32,
        neighbours: &Neighbours,
        front: Front,
        front_model: FrontModel,
    ) -> Result<Self, OpticsError> {
        if !(eta.is_finite() && eta > 1.0) {
            return Err(OpticsError::BadParameter { name: "material.refractive_index", value: eta, constraint: "> 1" });
        }
        if aperture.hole_diameter >= cell.pitch() {
            return Err(OpticsError::HoleTooLarge { hole_diameter: aperture.hole_diameter, pitch: cell.pitch() });
        }
        let ring = ring.min(64) as i32;
        // Per side along the bend: the patches' reach and the holes' (a lens past the ring still has its
        // hole; past a free face there is neither).
        let side = |n: Option<u32>| {
            let n = n.map_or(i32::MAX, |n| n.min(i32::MAX as u32) as i32);
            (ring.min(n), (ring + 1).min(n))
        };
        let ((lo, hole_lo), (hi, hole_hi)) = (side(neighbours.before), side(neighbours.after));
        let w = cell.pitch();
        let frames = (-(ring + 2)..=ring + 2).map(|k| Frame::new(kappa, w, k)).collect();
        let beta = 0.5 * kappa * w;
        let (wedge_s, wedge_c) = beta.sin_cos();
        let mut sys = Self {
            cell,
            eta,
            aperture,
            kappa,
            ring,
            k_lo: -lo,
            k_hi: hi,
            hole_lo: -hole_lo,
            hole_hi,
            patch_maps: match (&front, &neighbours.maps, neighbours.before) {
                (Front::Mapped { .. }, Some(maps), Some(before)) => {
                    Some((-lo..=hi).map(|k| Arc::clone(&maps[(before as i32 + k) as usize])).collect())
                }
                _ => None,
            },
            front,
            front_model,
            frames,
            z_top: 0.0,
            z_bot: 0.0,
            patch_arcs: (f64::NEG_INFINITY, f64::INFINITY),
            patch_arcs_k: Vec::new(),
            wedge_c,
            wedge_s,
            wedge_d: 0.5 * w * sinc(beta),
            r_hole2: 0.25 * aperture.hole_diameter * aperture.hole_diameter,
            fresnel: false,
            field: None,
            filter: true,
            mapped_cache: std::sync::OnceLock::new(),
            patch_plans_cache: std::sync::OnceLock::new(),
            band_cache: std::sync::OnceLock::new(),
            radial_band_cache: std::sync::OnceLock::new(),
        };
        sys.bound_front();
        Ok(sys)
    }

    /// Conservative Z bounds of the front over the ring, from a dense sample of every patch plus a
    /// margin: rays are only searched for front hits between these two levels.
    fn bound_front(&mut self) {
        let w = self.cell.pitch();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let n = 12;
        for k in self.k_lo..=self.k_hi {
            let f = self.frame(k);
            for a in 0..=n {
                for b in 0..=n {
                    let x = w * (a as f64 / n as f64 - 0.5);
                    let y = w * (b as f64 / n as f64 - 0.5);
                    let p = self.patch_point_local(k, x, y);
                    let g = f.to_global_p(p);
                    lo = lo.min(g.z);
                    hi = hi.max(g.z);
                }
            }
        }
        let margin = 1e-3 + 0.02 * (hi - lo);
        self.z_top = hi + margin;
        self.z_bot = lo - margin;
        if matches!(self.front, Front::Mapped { .. }) {
            self.patch_arcs_k = self.patch_arc_ranges();
            let union = |(a, b): (f64, f64), &(c, d): &(f64, f64)| (a.min(c), b.max(d));
            self.patch_arcs = self.patch_arcs_k.iter().fold((f64::INFINITY, f64::NEG_INFINITY), union);
            if self.patch_maps.is_none() {
                self.patch_arcs_k.clear();
            }
        }
    }

    /// The arc range of the mapped patch: along the front of an unfolded map the arc coordinate rises
    /// with material `x` ([`Self::height_above_front`] relies on the same fact), so over the cell it
    /// lies between the patch's `x = ±w/2` edges, sampled here densely in `y`. The margin, a thousandth
    /// of the pitch plus twice the largest change between neighbouring samples, covers what the
    /// samples miss of a smooth edge curve; the range only ever skips work that finds nothing.
    /// With real neighbours ([`LensSystem::patch_maps`]) one range per patch, each in its own frame.
    fn patch_arc_ranges(&self) -> Vec<(f64, f64)> {
        let half = 0.5 * self.cell.pitch();
        let n = 64;
        let ks = if self.patch_maps.is_some() { self.k_lo..=self.k_hi } else { 0..=0 };
        let edge = |k: i32, x: f64, b: usize| {
            let q = self.patch_point_local(k, x, half * (2.0 * b as f64 / n as f64 - 1.0));
            self.arc_of(q.x, q.z)
        };
        let step = |v: &[f64]| v.windows(2).fold(0.0f64, |m, p| m.max((p[1] - p[0]).abs()));
        ks.map(|k| {
            let (lo, hi): (Vec<f64>, Vec<f64>) = (0..=n).map(|b| (edge(k, -half, b), edge(k, half, b))).unzip();
            let margin = 1e-3 * half + 2.0 * step(&lo).max(step(&hi));
            let min = lo.iter().fold(f64::INFINITY, |m, &v| m.min(v));
            let max = hi.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
            if min.is_finite() && max.is_finite() {
                (min - margin, max + margin)
            } else {
                (f64::NEG_INFINITY, f64::INFINITY)
            }
        })
        .collect()
    }

    /// A point of the local front surface above material position `(x, y)` of the cell (the one
    /// evaluation of the front: bounds, plots and the surrogate's fit all sample it).
    pub fn front_point(&self, x: f64, y: f64) -> DVec3 {
        self.front_point_local(x, y)
    }

    /// The front patch of cell `k` above material `(x, y)`, in that cell's own frame: this lens's
    /// [`LensSystem::front_point_local`] unless the patch is a real neighbour's.
    pub(super) fn patch_point_local(&self, k: i32, x: f64, y: f64) -> DVec3 {
        match &self.patch_maps {
            Some(maps) => {
                let q = maps[(k - self.k_lo) as usize].map(DVec2::new(x, self.material_front(x, y)));
                DVec3::new(q.x, y, q.y)
            }
            None => self.front_point_local(x, y),
        }
    }

    /// A point of the local front surface above material position `(x, y)` (for bounds and plots).
    pub(super) fn front_point_local(&self, x: f64, y: f64) -> DVec3 {
        match &self.front {
            Front::Sphere { centre, radius } => {
                let (dx, dy) = (x * (1.0 + self.kappa * centre.z.max(0.0)), y);
                let rho2 = (dx - centre.x).powi(2) + dy * dy;
                let z = centre.z + (radius * radius - rho2.min(radius * radius)).sqrt();
                DVec3::new(dx, dy, z)
            }
            Front::Mapped { map, .. } => {
                let q = map.map(DVec2::new(x, self.material_front(x, y)));
                DVec3::new(q.x, y, q.y)
            }
            Front::Surrogate(s) => {
                // Over the fitted sphere's point (the same lateral stretch as the sphere branch).
                let (dx, dy) = (x * (1.0 + self.kappa * s.centre.z.max(0.0)), y);
                let z = s.height_and_normal(dx, dy).map_or(s.centre.z, |(z, _)| z);
                DVec3::new(dx, dy, z)
            }
        }
    }

    pub fn cell(&self) -> &LensCell {
        &self.cell
    }
    /// The same system with Fresnel losses on or off: with them, the PSF weights every detected ray
    /// by [`LensSystem::trace_transmitted`]'s transmittance (unpolarized light); without (the
    /// default), transmission is 1 and only the geometry of the paths counts.
    pub fn with_fresnel(mut self, on: bool) -> Self {
        self.fresnel = on;
        self
    }
    pub fn fresnel(&self) -> bool {
        self.fresnel
    }
    pub fn eta(&self) -> f64 {
        self.eta
    }
    pub fn aperture(&self) -> &Aperture {
        &self.aperture
    }
    pub fn kappa(&self) -> f64 {
        self.kappa
    }
    pub fn ring(&self) -> u32 {
        self.ring as u32
    }
    /// The lenses beside this one along the bend that the system models as a strip's (within the
    /// ring), or unbounded ([`Neighbours::default`]) where the ring repeats.
    pub fn neighbours(&self) -> Neighbours {
        let cut = |patch: i32, hole: i32| (patch == hole).then_some(patch.unsigned_abs());
        Neighbours { before: cut(self.k_lo, self.hole_lo), after: cut(self.k_hi, self.hole_hi), maps: None }
    }
    pub fn front_model(&self) -> FrontModel {
        self.front_model
    }
    /// Upper bound of the front surface over the ring (a launch plane just above it sees every patch).
    pub fn z_top(&self) -> f64 {
        self.z_top
    }
    /// Lower bound of the front surface over the ring.
    pub fn z_bot(&self) -> f64 {
        self.z_bot
    }

    #[inline]
    pub(super) fn frame(&self, k: i32) -> Frame {
        let i = k + self.ring + 2;
        if i >= 0 && (i as usize) < self.frames.len() {
            self.frames[i as usize]
        } else {
            Frame::new(self.kappa, self.cell.pitch(), k)
        }
    }

    /// Arc coordinate along the base of the radial line through `p`: `atan2(κX, 1 + κZ)/κ`, through
    /// `atanc` so it is `X` at `κ = 0` and has no `1/κ`.
    #[inline]
    fn arc_of(&self, x: f64, z: f64) -> f64 {
        let den = 1.0 + self.kappa * z;
        let u = self.kappa * x / den;
        if den > 0.0 {
            x / den * atanc(u)
        } else {
            // Beyond the centre of curvature (only reachable far outside the lens): exact branch.
            (self.kappa * x).atan2(den) / self.kappa
        }
    }

    #[inline]
    pub(super) fn cell_index(&self, p: DVec3) -> (i32, i32) {
        let w = self.cell.pitch();
        (round_i32(self.arc_of(p.x, p.z) / w), round_i32(p.y / w))
    }

    /// Inside the local cell `(0, 0)` prism (walls on radial planes, `|y| <= w/2`)?
    #[inline]
    pub(super) fn in_cell_local(&self, p: DVec3) -> bool {
        p.y.abs() <= 0.5 * self.cell.pitch() && p.x.abs() * self.wedge_c - p.z * self.wedge_s <= self.wedge_d
    }

    /// First hit of the global ray with the front patches of the ring. `inside`: the ray travels in
    /// the silicone (leaving through the front). Returns `(λ, cell, global normal facing outward)`.
    fn front_hit(&self, p: DVec3, d: DVec3, inside: bool) -> Result<Option<FrontHit>, ()> {
        if d.z.abs() < 1e-300 {
            return Ok(None);
        }
        // The ray segment between the two bound levels (or from its origin if it starts between).
        let lam = |z: f64| (z - p.z) / d.z;
        let (mut l0, mut l1) = (lam(self.z_top), lam(self.z_bot));
        if l0 > l1 {
            std::mem::swap(&mut l0, &mut l1);
        }
        l0 = l0.max(0.0);
        if l1 <= 0.0 {
            return Ok(None);
        }
        // The cells whose patch the segment's arc range (monotone along a line) can meet. A mapped
        // patch spans `k·w + patch_arcs`, which on a strip's lens leans out of its cell's radial walls
        // (`a_strip_lens_s_leaning_patch_is_found_where_it_leans`): a neighbour's patch reaches into this cell's
        // arc range, so the candidates come from the patch's range, not the cell's. Other fronts are
        // clipped to their cell: the cells the segment spans, widened by a hair so a ray exactly on a
        // cell edge (the marginal ray at x = w/2) tries both. Ties go to the cell nearer the centre.
        let w = self.cell.pitch();
        let (pa, pb) = (p + l0 * d, p + l1 * d);
        let (ka, kb) = (self.arc_of(pa.x, pa.z), self.arc_of(pb.x, pb.z));
        let (s0, s1) = (ka.min(kb), ka.max(kb));
        let idx = round_i32;
        let (klo, khi) = match self.front {
            // An unbounded range (as the tests' full search sets it) saturates to every cell of the ring.
            Front::Mapped { .. } => {
                (((s0 - self.patch_arcs.1) / w).ceil() as i32, ((s1 - self.patch_arcs.0) / w).floor() as i32)
            }
            _ => (idx(s0 / w - 1e-9), idx(s1 / w + 1e-9)),
        };
        let (ya, yb) = (pa.y / w, pb.y / w);
        let (jlo, jhi) = (idx(ya.min(yb) - 1e-9), idx(ya.max(yb) + 1e-9));
        let mut best: Option<(f64, (i32, i32), DVec3)> = None;
        for k in klo.max(self.k_lo)..=khi.min(self.k_hi) {
            let f = self.frame(k);
            let dl = f.to_local_d(d);
            for j in jlo.max(-self.ring)..=jhi.min(self.ring) {
                let mut pl = f.to_local_p(p);
                pl.y -= j as f64 * w;
                if let Some((t, n)) = self.front_hit_local(k, pl, dl, inside, (l0, l1))? {
                    let better = best.is_none_or(|(bt, (bk, bj), _)| {
                        t < bt - 1e-12 || (t <= bt + 1e-12 && k.abs() + j.abs() < bk.abs() + bj.abs())
                    });
                    if better {
                        best = Some((t, (k, j), f.to_global_d(n)));
                    }
                }
            }
        }
        Ok(best)
    }

    /// Front hit in a cell's local frame, clipped to that cell. Returns `(λ, outward unit normal)`.
    #[inline]
    fn front_hit_local(
        &self,
        k: i32,
        p: DVec3,
        d: DVec3,
        inside: bool,
        segment: (f64, f64),
    ) -> Result<Option<(f64, DVec3)>, ()> {
        match &self.front {
            Front::Sphere { centre, radius } => {
                let Some(t) = sphere_hit(p, d, *centre, *radius, inside) else { return Ok(None) };
                let q = p + t * d;
                Ok(self.in_cell_local(q).then(|| (t, (q - *centre) / *radius)))
            }
            Front::Mapped { map, centre, radius } => {
                let (map, arcs) = match &self.patch_maps {
                    Some(m) => (&m[(k - self.k_lo) as usize], self.patch_arcs_k[(k - self.k_lo) as usize]),
                    None => (map, self.patch_arcs),
                };
                self.mapped_hit(map.as_ref(), arcs, *centre, *radius, p, d, inside, segment)
            }
            Front::Surrogate(s) => {
                let Some((t, n)) = s.hit(p, d, inside) else { return Ok(None) };
                Ok(self.in_cell_local(p + t * d).then_some((t, n)))
            }
        }
    }

    /// The hit of the ray with the mapped front of this cell: Newton on `map(x, front_z(x, y)) = ray(λ)`
    /// ([`Self::mapped_newton`]); when Newton cannot say (no convergence, an iterate off the sphere's
    /// footprint, a singular step), the bracketing search [`Self::mapped_bracketed`] over the ray's
    /// segment `[l0, l1]` between the front's bound levels decides.
    #[allow(clippy::too_many_arguments)] // the front's parts, the ray and its segment: one call site
    fn mapped_hit(
        &self,
        map: &dyn PlaneMap,
        arcs: (f64, f64),
        centre: DVec3,
        radius: f64,
        p: DVec3,
        d: DVec3,
        inside: bool,
        (l0, l1): (f64, f64),
    ) -> Result<Option<(f64, DVec3)>, ()> {
        // The segment's arc range (monotone along a line: the polar angle about the centre of
        // curvature) outside the patch's: no hit, which Newton would only have found after failing.
        let (a0, a1) = (p + l0 * d, p + l1 * d);
        let (a0, a1) = (self.arc_of(a0.x, a0.z), self.arc_of(a1.x, a1.z));
        if a0.max(a1) < arcs.0 || a0.min(a1) > arcs.1 {
            return Ok(None);
        }
        match self.mapped_newton(map, centre, radius, p, d) {
            Newton::Hit(t, x, f) => {
                let y = p.y + t * d.y;
                let w = self.cell.pitch();
                let inside_cell = t > 1e-12 && x.abs() <= 0.5 * w && y.abs() <= 0.5 * w;
                Ok(inside_cell.then(|| (t, self.normal_from(f, x, y))))
            }
            Newton::Failed => self.mapped_bracketed(map, arcs, p, d, inside, l0, l1),
        }
    }

    /// Newton on `map(x, front_z(x, y)) = ray(λ)` with `y = p.y + λ d.y`, started from the fitted
    /// sphere's hit. Returns the converged `(λ, x)` wherever it lies (the caller clips it to the cell).
    fn mapped_newton(&self, map: &dyn PlaneMap, centre: DVec3, radius: f64, p: DVec3, d: DVec3) -> Newton {
        let w = self.cell.pitch();
        let r = self.cell.radius();
        // Starting guess: the fitted sphere (or the apex level) and the radial line through it.
        let t0 = sphere_hit(p, d, centre, radius, false).unwrap_or((self.cell.thickness() - p.z) / d.z);
        let q0 = p + t0 * d;
        let (mut x, mut t) = (self.arc_of(q0.x, q0.z), t0);
        let lim = 0.75 * w;
        for _ in 0..NEWTON_MAX {
            x = x.clamp(-lim, lim);
            let y = p.y + t * d.y;
            let rho2 = x * x + y * y;
            if rho2 >= r * r {
                return Newton::Failed;
            }
            let root = (r * r - rho2).sqrt();
            let h = self.material_front(x, y);
            let (dx, dy) = self.field.as_ref().map_or((0.0, 0.0), |f| f.gradient(x, y));
            let (hx, hy) = (-x / root + dx, -y / root + dy);
            let (m, f) = map.map_with_gradient(DVec2::new(x, h));
            let g = m - DVec2::new(p.x + t * d.x, p.z + t * d.z);
            let jx = f * DVec2::new(1.0, hx);
            let jt = f * DVec2::new(0.0, hy * d.y) - DVec2::new(d.x, d.z);
            let jac = DMat2::from_cols(jx, jt);
            let det = jac.determinant();
            if det.abs() < 1e-300 {
                return Newton::Failed;
            }
            let step = jac.inverse() * g;
            x -= step.x;
            t -= step.y;
            if step.x.abs() + step.y.abs() < NEWTON_TOL * (1.0 + t.abs()) {
                return Newton::Hit(t, x, f);
            }
        }
        Newton::Failed
    }

    /// Outward unit normal of the mapped front above material point `(x, y)`.
    fn mapped_normal(&self, map: &dyn PlaneMap, x: f64, y: f64) -> DVec3 {
        self.normal_from(map.gradient(DVec2::new(x, self.material_front(x, y))), x, y)
    }

    /// The outward unit normal above material point `(x, y)` from the map's gradient `f` there.
    fn normal_from(&self, f: DMat2, x: f64, y: f64) -> DVec3 {
        let d = self.field.as_ref().map_or((0.0, 0.0), |f| f.gradient(x, y));
        self.normal_with(f, x, y, d)
    }

    /// [`LensSystem::normal_from`] with the field's gradient `(dx, dy)` given (zero: the map's own).
    pub(super) fn normal_with(&self, f: DMat2, x: f64, y: f64, (dx, dy): (f64, f64)) -> DVec3 {
        let r = self.cell.radius();
        let root = (r * r - x * x - y * y).sqrt();
        let su = f * DVec2::new(1.0, -x / root + dx);
        let sy = f * DVec2::new(0.0, -y / root + dy);
        let n = DVec3::new(su.x, 0.0, su.y).cross(DVec3::new(sy.x, 1.0, sy.y)).normalize();
        if n.z < 0.0 {
            -n
        } else {
            n
        }
    }

    /// Signed radial height of the ray point `q` (local frame) above the mapped front of this cell, and
    /// the material `x` of the front point on the same radial line, or `None` when that line or `q.y`
    /// is outside the cell. The front point is found by regula falsi on the arc coordinate, which
    /// rises monotonically with `x` along the front of an unfolded map (so the bracket is the cell).
    fn height_above_front(&self, map: &dyn PlaneMap, arcs: (f64, f64), q: DVec3) -> Option<(f64, f64)> {
        let half = 0.5 * self.cell.pitch();
        if q.y.abs() > half {
            return None;
        }
        let target = self.arc_of(q.x, q.z);
        if target < arcs.0 || target > arcs.1 {
            return None;
        }
        let front = |x: f64| map.map(DVec2::new(x, self.material_front(x, q.y)));
        let g = |x: f64| {
            let m = front(x);
            self.arc_of(m.x, m.y) - target
        };
        let x = illinois(g, -half, half, 1e-14 * half)?;
        let m = front(x);
        Some((self.radial_height(q.x, q.z) - self.radial_height(m.x, m.y), x))
    }

    /// Height above the bent base along its normal (local frame): `(κ(X² + Z²) + 2Z)/(1 + √(κ²X² + (1 + κZ)²))`,
    /// `|P − o| − 1/κ` without the `1/κ` (exactly `Z` at `κ = 0`).
    fn radial_height(&self, x: f64, z: f64) -> f64 {
        let k = self.kappa;
        (k * (x * x + z * z) + 2.0 * z) / (1.0 + (k * k * x * x + (1.0 + k * z).powi(2)).sqrt())
    }

    /// The first crossing of the mapped front by the ray within `[l0, l1]`, by sampling the signed
    /// height above the front at [`BRACKET_SAMPLES`] points and refining the first sign change from
    /// outside to inside (or inside to outside for a ray in the silicone) by regula falsi. Stable where
    /// Newton is not (rays that pass a patch's edge or graze it); a sliver of the patch that the ray
    /// enters and leaves between two samples is not seen. `Err` if the refinement of a sign change
    /// fails (the ray's fate is then `NoConvergence`).
    #[allow(clippy::too_many_arguments)] // the patch (map, arcs), the ray and its segment
    fn mapped_bracketed(
        &self,
        map: &dyn PlaneMap,
        arcs: (f64, f64),
        p: DVec3,
        d: DVec3,
        inside: bool,
        l0: f64,
        l1: f64,
    ) -> Result<Option<(f64, DVec3)>, ()> {
        // Entering: height above the front goes from > 0 to <= 0; leaving: from < 0 to >= 0.
        let s = if inside { -1.0 } else { 1.0 };
        let f = |t: f64| self.height_above_front(map, arcs, p + t * d).map(|(h, _)| s * h);
        let mut prev: Option<(f64, f64)> = None;
        for i in 0..=BRACKET_SAMPLES {
            let t = l0 + (l1 - l0) * i as f64 / BRACKET_SAMPLES as f64;
            let here = f(t);
            if let (Some((ta, fa)), Some(fb)) = (prev, here) {
                if fa > 0.0 && fb <= 0.0 {
                    let g = |t: f64| f(t).unwrap_or(fa);
                    let t = illinois(g, ta, t, NEWTON_TOL * (1.0 + t.abs())).ok_or(())?;
                    let (_, x) = self.height_above_front(map, arcs, p + t * d).ok_or(())?;
                    let y = p.y + t * d.y;
                    return Ok((t > 1e-12).then(|| (t, self.mapped_normal(map, x, y))));
                }
            }
            prev = here.map(|v| (t, v));
        }
        Ok(None)
    }

    /// Trace one ray like [`LensSystem::trace`], through a specialised path for the common case: a
    /// sphere front, and a ray that enters one cell's patch and meets the base inside the same cell.
    /// Everything else (cell edges, cross-talk, total reflection, exact fronts) is handed to `trace`,
    /// so the two agree ray for ray (to rounding; tested).
    #[inline]
    pub fn trace_fast(&self, ray: Ray) -> Outcome {
        let Front::Sphere { centre, radius } = &self.front else { return self.trace(ray) };
        let (o, d) = (ray.origin, ray.dir);
        if d.z >= 0.0 {
            return self.trace(ray);
        }
        let w = self.cell.pitch();
        let (k, j) = self.cell_index(o);
        if k < self.k_lo || k > self.k_hi || j.abs() > self.ring {
            return self.trace(ray);
        }
        let f = self.frame(k);
        let mut p = f.to_local_p(o);
        p.y -= j as f64 * w;
        let dl = f.to_local_d(d);
        // The segment between the launch point and the lowest front level must stay inside the cell
        // (a convex prism), with a margin: then this patch is the only candidate.
        let end = p + ((self.z_bot - o.z) / d.z) * dl;
        let margin = 1e-9;
        let inside = |q: DVec3| {
            q.y.abs() <= 0.5 * w - margin && q.x.abs() * self.wedge_c - q.z * self.wedge_s <= self.wedge_d - margin
        };
        if o.z < self.z_top || !inside(p) || !inside(end) {
            return self.trace(ray);
        }
        let Some(t) = sphere_hit(p, dl, *centre, *radius, false) else { return self.trace(ray) };
        let hit = p + t * dl;
        let n = (hit - *centre) / *radius;
        let Some(d1) = refract(dl, n, 1.0, self.eta) else { return self.trace(ray) };
        if self.kappa * hit.x * d1.x + (1.0 + self.kappa * hit.z) * d1.z >= 0.0 {
            return self.trace(ray);
        }
        let Some(tb) = concentric_hit(self.kappa, 0.0, hit, d1, 1e-9) else { return self.trace(ray) };
        let q = hit + tb * d1;
        let r2 = q.x * q.x + q.y * q.y;
        if r2 >= self.r_hole2 {
            if inside(q) {
                return Outcome { fate: Fate::AbsorbedSheet, entry: (k, j), cell: (k, j), local: q, dir: d1 };
            }
            return self.trace(ray);
        }
        let nb = DVec3::new(self.kappa * q.x, 0.0, 1.0 + self.kappa * q.z).normalize();
        let Some(dh) = refract(d1, nb, self.eta, self.aperture.fill_index) else { return self.trace(ray) };
        self.through_hole(q, dh, (k, j), (k, j))
    }

    /// Trace one ray that starts in the scene medium (index 1) above the array.
    pub fn trace(&self, ray: Ray) -> Outcome {
        self.trace_impl::<false>(ray).0
    }

    /// [`LensSystem::trace`] and the ray's Fresnel transmittance: the product of the unpolarized
    /// [`fresnel_transmittance`] of every refraction on its path (the reflected parts are not
    /// followed; total internal reflections keep all the power).
    pub fn trace_transmitted(&self, ray: Ray) -> (Outcome, f64) {
        self.trace_impl::<true>(ray)
    }

    fn trace_impl<const FRESNEL: bool>(&self, ray: Ray) -> (Outcome, f64) {
        let mut power = 1.0;
        let o = self.trace_path::<FRESNEL>(ray, &mut power);
        (o, power)
    }

    #[inline(always)]
    fn trace_path<const FRESNEL: bool>(&self, ray: Ray, power: &mut f64) -> Outcome {
        let eps = 1e-9;
        let mut p = ray.origin;
        let mut d = ray.dir;
        let mut entry = (i32::MIN, 0);
        let mut in_silicone = false;
        for _ in 0..MAX_EVENTS {
            if !in_silicone {
                match self.front_hit(p, d, false) {
                    Err(()) => return self.finish(Fate::NoConvergence, entry, (0, 0), p, d),
                    Ok(None) => return self.finish(Fate::Missed, entry, self.cell_index(p), p, d),
                    Ok(Some((t, c, n))) => {
                        p += t * d;
                        if entry.0 == i32::MIN {
                            entry = c;
                        }
                        match refract(d, n, 1.0, self.eta) {
                            Some(dn) => {
                                if FRESNEL {
                                    *power *= fresnel_transmittance(1.0, self.eta, -d.dot(n), -dn.dot(n));
                                }
                                d = dn;
                                in_silicone = true;
                            }
                            None => d = reflect(d, n),
                        }
                    }
                }
                continue;
            }
            // In the silicone: upward rays leave through the front, downward ones meet the base.
            let radial_up = self.kappa * p.x * d.x + (1.0 + self.kappa * p.z) * d.z > 0.0;
            if radial_up {
                match self.front_hit(p, d, true) {
                    Err(()) => return self.finish(Fate::NoConvergence, entry, (0, 0), p, d),
                    Ok(Some((t, _c, n))) => {
                        p += t * d;
                        let n_in = -n;
                        match refract(d, n_in, self.eta, 1.0) {
                            Some(dn) => return self.finish(Fate::Escaped, entry, self.cell_index(p), p, dn),
                            None => d = reflect(d, n_in),
                        }
                        continue;
                    }
                    Ok(None) => {}
                }
            }
            let Some(t) = concentric_hit(self.kappa, 0.0, p, d, eps) else {
                return self.finish(Fate::Missed, entry, self.cell_index(p), p, d);
            };
            p += t * d;
            let cell = self.cell_index(p);
            if cell.0 < self.hole_lo || cell.0 > self.hole_hi || cell.1.abs() > self.ring + 1 {
                return self.finish(Fate::Missed, entry, cell, p, d);
            }
            let f = self.frame(cell.0);
            let mut q = f.to_local_p(p);
            q.y -= cell.1 as f64 * self.cell.pitch();
            if q.x * q.x + q.y * q.y >= self.r_hole2 {
                return self.finish(Fate::AbsorbedSheet, entry, cell, p, d);
            }
            // Into the hole medium; the base normal (facing the silicone) is ∝ (κX, 0, 1 + κZ).
            let n = DVec3::new(self.kappa * p.x, 0.0, 1.0 + self.kappa * p.z).normalize();
            let Some(dh) = refract(d, n, self.eta, self.aperture.fill_index) else {
                d = reflect(d, n);
                continue;
            };
            if FRESNEL {
                *power *= fresnel_transmittance(self.eta, self.aperture.fill_index, -d.dot(n), -dh.dot(n));
            }
            let dl = f.to_local_d(dh);
            return self.through_hole(q, dl, entry, cell);
        }
        self.finish(Fate::BounceLimit, entry, self.cell_index(p), p, d)
    }

    /// The same surfaces with the sheet made transparent: front → base → detector surface, ignoring
    /// holes and walls (for focus figures and tracer cross-checks). Tracer coordinates; `None` if the
    /// ray misses the front or is totally reflected.
    pub fn trace_unclipped(&self, ray: Ray) -> Option<UnclippedPath> {
        let (t, _, n) = self.front_hit(ray.origin, ray.dir, false).ok()??;
        let front = ray.origin + t * ray.dir;
        let d1 = refract(ray.dir, n, 1.0, self.eta)?;
        let tb = concentric_hit(self.kappa, 0.0, front, d1, 1e-9)?;
        let base = front + tb * d1;
        let nb = DVec3::new(self.kappa * base.x, 0.0, 1.0 + self.kappa * base.z).normalize();
        let d2 = refract(d1, nb, self.eta, self.aperture.fill_index)?;
        let td = concentric_hit(self.kappa, -self.aperture.sheet_thickness, base, d2, 0.0)?;
        Some(UnclippedPath { front, in_lens: d1, base, in_hole: d2, detector: base + td * d2 })
    }

    /// An outcome that ended at global `p`, expressed in the frame of `cell`.
    fn finish(&self, fate: Fate, entry: (i32, i32), cell: (i32, i32), p: DVec3, d: DVec3) -> Outcome {
        let f = self.frame(cell.0);
        let mut local = f.to_local_p(p);
        local.y -= cell.1 as f64 * self.cell.pitch();
        Outcome { fate, entry, cell, local, dir: f.to_local_d(d) }
    }

    /// From the hole entrance `q` (local frame of `cell`) to the wall or the detector.
    #[inline]
    fn through_hole(&self, q: DVec3, d: DVec3, entry: (i32, i32), cell: (i32, i32)) -> Outcome {
        let s = self.aperture.sheet_thickness;
        let t_det = concentric_hit(self.kappa, -s, q, d, 0.0).unwrap_or(f64::INFINITY);
        // Wall x² + y² = r²: the ray starts inside, so the exit root is the positive one.
        let a = d.x * d.x + d.y * d.y;
        let b = q.x * d.x + q.y * d.y;
        let c = (q.x * q.x + q.y * q.y - self.r_hole2).min(0.0);
        let disc = (b * b - a * c).max(0.0).sqrt();
        let t_wall = if b >= 0.0 {
            if b + disc > 0.0 {
                -c / (b + disc)
            } else {
                f64::INFINITY
            }
        } else {
            (-b + disc) / a
        };
        if t_det <= t_wall {
            Outcome { fate: Fate::Detected, entry, cell, local: q + t_det * d, dir: d }
        } else {
            Outcome { fate: Fate::AbsorbedWall, entry, cell, local: q + t_wall * d, dir: d }
        }
    }
}

/// `v.round() as i32` (half away from zero), clamped to ±1e6, without the libm call `round` is on
/// baseline x86-64 (no SSE4.1): truncation of `|v| + 0.5` is the same rounding.
#[inline]
pub(super) fn round_i32(v: f64) -> i32 {
    let a = (v.abs().min(1e6) + 0.5) as i32;
    if v < 0.0 {
        -a
    } else {
        a
    }
}

/// A root of `g` in `[a, b]` by the Illinois variant of regula falsi (superlinear, never leaves the
/// bracket), to `|b − a| <= tol` or an exact zero; `None` if `g(a)` and `g(b)` have the same sign.
fn illinois(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> Option<f64> {
    let (mut fa, mut fb) = (g(a), g(b));
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() || fa.is_nan() || fb.is_nan() {
        return None;
    }
    let (mut side, mut last) = (0, f64::NAN);
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = g(c);
        if fc == 0.0 || (b - a).abs() <= tol || (c - last).abs() <= tol {
            return Some(c);
        }
        last = c;
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Some(0.5 * (a + b))
}

/// Entering (`inside = false`) or leaving root of a ray with a sphere.
#[inline]
fn sphere_hit(p: DVec3, d: DVec3, centre: DVec3, radius: f64, inside: bool) -> Option<f64> {
    let oc = p - centre;
    let b = oc.dot(d);
    let c = oc.length_squared() - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = if inside { -b + sq } else { -b - sq };
    (t > 1e-12).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_roots() {
        // (λ − 1)(λ − 3) = λ² − 4λ + 3: a = 1, b = −2, c = 3.
        assert_eq!(first_root(1.0, -2.0, 3.0, 0.0), Some(1.0));
        // Linear: 2bλ + c = 0 with b = −1, c = 4 → λ = 2.
        assert_eq!(first_root(0.0, -1.0, 4.0, 0.0), Some(2.0));
        // Tiny a: the near root stays accurate ((λ − 2)(1e-12 λ − 1) expanded).
        let r = first_root(1e-12, -0.5 * (1.0 + 2e-12), 2.0, 0.0).unwrap();
        assert!((r - 2.0).abs() < 1e-15, "{r}");
    }

    /// Counts the map evaluations of the wrapped field.
    #[derive(Debug)]
    struct Counted(Arc<dyn PlaneMap>, Arc<std::sync::atomic::AtomicU64>);
    impl PlaneMap for Counted {
        fn map(&self, p: DVec2) -> DVec2 {
            self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.0.map(p)
        }
        fn gradient(&self, p: DVec2) -> DMat2 {
            self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.0.gradient(p)
        }
        fn map_with_gradient(&self, p: DVec2) -> (DVec2, DMat2) {
            self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.0.map_with_gradient(p)
        }
    }

    #[test]
    fn arc_range_skip_changes_no_ray_and_saves_the_edge_lens_work() {
        // The outermost lens of a bent FEM strip leans: rays past the free face, or through a gap
        // between patches, meet none, and without the skip each cost a failed Newton (40 steps) and a
        // bracketing search. The same system with the range opened to (−∞, ∞) is the full search (every
        // cell of the ring tried): every ray must end identically, bit for bit, for fewer map
        // evaluations (measured: 2 505 of 8000 rays missed, 55 892 evaluations with the skip, 1 471 618
        // without).
        use crate::mechanics::fem::{FemOptions, FemStrip};
        use crate::mechanics::NeoHookean;
        let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
        let silicone = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
        let kappa = 0.085 / 23.0;
        let strip = FemStrip::new(silicone, FemOptions::for_accuracy(1e-3), 33).solve(&cell, kappa).unwrap();
        let mut d = strip.lens(&cell, 0).unwrap().deformed;
        // Every lens's field counted (the patches of the ring are the strip's own lenses).
        let count = Arc::new(std::sync::atomic::AtomicU64::new(0));
        fn wrap(m: &Arc<dyn PlaneMap>, count: &Arc<std::sync::atomic::AtomicU64>) -> Arc<dyn PlaneMap> {
            Arc::new(Counted(m.clone(), count.clone()))
        }
        d.map = wrap(&d.map, &count);
        d.neighbours.maps = d.neighbours.maps.as_ref().map(|m| m.iter().map(|m| wrap(m, &count)).collect());
        let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
        let skip = LensSystem::deformed(cell, 1.41, ap, &d, FrontModel::Exact, 1).unwrap();
        assert!(skip.patch_arcs.0.is_finite() && skip.patch_arcs.1.is_finite());
        let open = (f64::NEG_INFINITY, f64::INFINITY);
        let full = LensSystem { patch_arcs: open, patch_arcs_k: vec![open; skip.patch_arcs_k.len()], ..skip.clone() };
        let evaluations = |sys: &LensSystem| {
            let before = count.load(std::sync::atomic::Ordering::Relaxed);
            let mut out = Vec::new();
            for psi_deg in [-8.0f64, -3.0, 0.0, 2.0, 6.0] {
                let (s, c) = psi_deg.to_radians().sin_cos();
                let dir = DVec3::new(s, 0.1 * s, -c).normalize();
                for a in 0..40 {
                    for b in 0..40 {
                        let x = -3.4 + 6.8 * (a as f64 + 0.5) / 40.0;
                        let y = -3.4 + 6.8 * (b as f64 + 0.5) / 40.0;
                        out.push(sys.trace(Ray { origin: DVec3::new(x, y, sys.z_top() + 0.01), dir }));
                    }
                }
            }
            (out, count.load(std::sync::atomic::Ordering::Relaxed) - before)
        };
        let ((a, n_skip), (b, n_full)) = (evaluations(&skip), evaluations(&full));
        assert_eq!(a, b);
        let missed = a.iter().filter(|o| o.fate == Fate::Missed).count();
        assert!(missed > a.len() / 20, "{missed} of {} rays missed: the gap is not exercised", a.len());
        assert!(2 * n_skip < n_full, "{n_skip} map evaluations with the skip, {n_full} without; {missed} missed");
    }

    /// A strip's lenses traced with their real neighbours describe one body: a ray traced in lens 1's
    /// system and, moved into lens 0's frame, in lens 0's system ends in the same cell at the same
    /// point (lens 0 is lens 1's cell −1), whichever lens's patch it entered. With copies for
    /// neighbours (each lens's ring of itself) the two systems disagree on rays through the other lens.
    #[test]
    fn a_strip_s_lenses_see_one_body_through_their_real_neighbours() {
        use crate::mechanics::fem::{FemOptions, FemStrip};
        use crate::mechanics::NeoHookean;
        let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
        let silicone = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
        let kappa = 0.085 / 23.0;
        let strip = FemStrip::new(silicone, FemOptions::for_accuracy(1e-3), 9).solve(&cell, kappa).unwrap();
        let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
        let systems = |real: bool| {
            [0, 1].map(|i| {
                let mut d = strip.lens(&cell, i).unwrap().deformed;
                if !real {
                    d.neighbours.maps = None;
                }
                LensSystem::deformed(cell, 1.41, ap, &d, FrontModel::Exact, 2).unwrap()
            })
        };
        let differ = |[s0, s1]: &[LensSystem; 2]| {
            let to0 = s1.frame(-1);
            let (mut checked, mut differ) = (0, 0);
            for psi_deg in [-10.0f64, -4.0, 0.0, 4.0, 10.0] {
                let (sn, c) = psi_deg.to_radians().sin_cos();
                let dir = DVec3::new(sn, 0.05, -c).normalize();
                for a in 0..120 {
                    let origin = DVec3::new(-10.5 + 14.0 * (a as f64 + 0.5) / 120.0, 0.3, s1.z_top() + 0.01);
                    let o1 = s1.trace(Ray { origin, dir });
                    let o0 = s0.trace(Ray { origin: to0.to_local_p(origin), dir: to0.to_local_d(dir) });
                    if o1.entry.0 == i32::MIN || o1.entry.0 > 0 || o1.fate == Fate::Missed {
                        continue;
                    }
                    checked += 1;
                    let same = o0.fate == o1.fate
                        && o0.entry == (o1.entry.0 + 1, o1.entry.1)
                        && o0.cell == (o1.cell.0 + 1, o1.cell.1)
                        && (o0.local - o1.local).length() < 1e-7;
                    differ += usize::from(!same);
                }
            }
            (checked, differ)
        };
        let (checked, real) = differ(&systems(true));
        assert!(checked > 300, "{checked} rays through lens 0 or 1");
        assert_eq!(real, 0, "{real} of {checked} rays end differently in lens 0's and lens 1's systems");
        let (_, copies) = differ(&systems(false));
        assert!(copies > checked / 4, "copies: {copies} of {checked} rays differ (the test would not see a copy)");
    }

    #[test]
    fn frame_round_trip_and_base_centre() {
        let kappa = 0.085 / 23.0;
        for k in [-3, -1, 0, 2] {
            let f = Frame::new(kappa, 7.0, k);
            let p = DVec3::new(0.3, -1.2, 4.0);
            assert!((f.to_global_p(f.to_local_p(p)) - p).length() < 1e-13);
            // The cell's base centre lies on the bent base at arc 7k.
            let b = f.to_global_p(DVec3::ZERO);
            let th = kappa * 7.0 * k as f64;
            let exact = DVec3::new(th.sin() / kappa, 0.0, (th.cos() - 1.0) / kappa);
            assert!((b - exact).length() < 1e-12);
        }
    }
}
