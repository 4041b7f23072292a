//! The PSF scan's inner loop: a column of jittered strata on the launch plane, traced by a
//! single-precision SIMD filter that settles the rays whose fate is certain and hands every other
//! ray to the double-precision [`LensSystem::trace_fast`].
//!
//! A plane-wave PSF sample traces ~10⁵ parallel rays through one lens cell and its neighbours. Per
//! ray the exact tracer does a sphere hit, a refraction, the bent-base root and, in the hole, a second
//! refraction and the detector root: about 40 `f64` operations with six square roots and three
//! divisions, on one ray at a time. Here the same chain runs in `f32`, 8 rays per AVX2 instruction
//! with FMA. Every decision on the way (the launch point and the sphere hit lie in one cell's prism,
//! so no other patch was met first — or the ray crossed into the next prism, or out of the ring, above
//! every patch point it could have met, by the band tables; the sphere is hit, not grazed; refraction, no total
//! reflection; heading down; the near base root; outside or inside the hole; inside the cell; the
//! detector point inside or outside the hole, which decides detector vs. wall because the hole is
//! convex; which cell's base and hole the ray reaches; whether that cell is outside the modelled
//! ring) is accepted only when it holds with the margin `guard` (default [`FILTER_GUARD`]), far above
//! the measured `f32` error of the chain, so `f64` would take the same branch. Rays within the margin
//! of an edge (about 1 % of them) are traced in `f64`. The fates are therefore exactly those of
//! `trace_fast`, ray for ray (tested at the default margin and at a tenth of it, on rays crowded at
//! the hole edges and tilted up to 30° across cell walls).
//!
//! The kernel is built four times from the same source: for the bent lens and for the flat one
//! (plane base and detector, the κ terms dropped; `const BENT`), each for a plane wave and for a
//! point source (per-lane directions; `const POINT`).
//!
//! Written with `std::arch` intrinsics because no maintained crate offers runtime-dispatched
//! 256-bit `f32` SIMD with FMA on stable Rust (`wide` picks its instruction set at compile time, so a
//! portable build would run it 4 wide without FMA, 3× slower here). On CPUs without AVX2 + FMA the
//! column is traced ray by ray with `trace_fast`: the same fates, slower.

use std::sync::Arc;

use glam::{DVec2, DVec3};

use super::atanc;
use super::rng::jitter;
use super::surrogate::{FILTER_NEWTON, SURROGATE_DEGREE};
use super::trace::{round_i32, Fate, FieldGrid, Frame, Front, LensSystem, Ray};
use crate::mechanics::analytic::sinc;

/// Margin (mm) of every positional decision of the `f32` filter (and its square analogue for the
/// squared radii). The chain has ~70 operations on values below 40 mm with no ill-conditioned step
/// once grazing rays go to `f64` ([`FILTER_DISC`]); the largest error of its base and detector points
/// measured against `f64` is 2.6e-5 mm (test `column_filter_agrees_with_double_precision_ray_by_ray`,
/// which asserts it stays below a tenth of this margin; the margin is 19x it).
pub const FILTER_GUARD: f64 = 5e-4;

/// Smallest `b² − c` (mm²) of the front-sphere quadratic the filter accepts: below it the ray is
/// within 0.5 mm of grazing the sphere, where the root loses precision, and `f64` decides.
const FILTER_DISC: f32 = 0.25;

/// Rays per SIMD batch.
pub const LANES: u32 = 16;

/// The front kinds the kernel is built for (its `FRONT` parameter).
const SPHERE: u8 = 0;
const SURR: u8 = 1;
const MAPPED: u8 = 2;

/// One column of jittered strata on the launch plane `Z = z0`: ray `b` (`0 <= b < m`) starts at
/// `(x0 + (a + u)·dx, y0 + (b + v)·dy, z0)` with `(u, v) = jitter(key, a·m + b)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    pub key: u64,
    pub a: u32,
    pub m: u32,
    pub x0: f64,
    pub dx: f64,
    pub y0: f64,
    pub dy: f64,
}

impl Column {
    /// Launch point of stratum `b` (the `f64` formula the SIMD path reproduces bit for bit).
    #[inline]
    pub fn origin(&self, b: u32, z0: f64) -> DVec3 {
        let (u, v) = jitter(self.key, self.a * self.m + b);
        DVec3::new(self.x0 + (self.a as f64 + u) * self.dx, self.y0 + (b as f64 + v) * self.dy, z0)
    }
}

/// The cells of one settled batch, lane by lane: lane `i` entered through the front patch
/// `(entry_k[i], entry_j[i])` and ended in cell `(end_k[i], end_j[i])`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaneCells {
    pub entry_k: [i32; LANES as usize],
    pub entry_j: [i32; LANES as usize],
    pub end_k: [i32; LANES as usize],
    pub end_j: [i32; LANES as usize],
    /// Bit `i`: lane `i` entered through the centre lens `(0, 0)`.
    pub entry_centre: u32,
    /// Bit `i`: lane `i` ended in the centre cell `(0, 0)`.
    pub end_centre: u32,
}

/// The filter's `f32` positions of one batch, for measuring its error against `f64` (tests): per
/// lane, the base point and (where the hole stage ran) the detector point, each as `(x, y)` in the
/// frame of the cell the base point lies in (hole axis at the origin), as `Outcome::local` has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    pub base: [[f32; LANES as usize]; 2],
    pub det: Option<[[f32; LANES as usize]; 2]>,
    /// The factor each lane's margins after the front took (1 but in a fast-turning element of a mapped
    /// front: [`MAPPED_BEND`]).
    pub scale: [f32; LANES as usize],
}

/// Where a column's ray fates go.
pub trait Sink {
    /// Whether [`Sink::probe`] wants the filter's positions (costs stores; off in production).
    const PROBE: bool = false;
    /// The `f32` positions of the batch starting at stratum `b0` (called only if `PROBE`).
    fn probe(&mut self, _b0: u32, _p: &Probe) {}
    /// Stratum `b` ended with `fate`, having entered through `entry` and ended in `cell`.
    fn ray(&mut self, b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32));
    /// The strata `b0 + i` for the set bits `i` of `mask` all ended with `fate`, in the cells `lanes`.
    #[inline]
    fn settled(&mut self, b0: u32, mut mask: u32, fate: Fate, lanes: &LaneCells) {
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            self.ray(b0 + i as u32, fate, (lanes.entry_k[i], lanes.entry_j[i]), (lanes.end_k[i], lanes.end_j[i]));
            mask &= mask - 1;
        }
    }
}

/// Counts by fate (indexed by `fate as usize`), and the rays detected through the centre hole,
/// split by whether they entered through the centre lens.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    pub fates: [u64; 7],
    /// Detected through the hole of cell (0, 0).
    pub centre: u64,
    /// Of those, entered through a neighbouring lens (cross-talk).
    pub crosstalk: u64,
}

impl Sink for Tally {
    #[inline]
    fn ray(&mut self, _b: u32, fate: Fate, entry: (i32, i32), cell: (i32, i32)) {
        self.fates[fate as usize] += 1;
        if fate == Fate::Detected && cell == (0, 0) {
            self.centre += 1;
            if entry != (0, 0) {
                self.crosstalk += 1;
            }
        }
    }
    #[inline]
    fn settled(&mut self, _b0: u32, mask: u32, fate: Fate, lanes: &LaneCells) {
        self.fates[fate as usize] += mask.count_ones() as u64;
        if fate == Fate::Detected {
            let centre = mask & lanes.end_centre;
            self.centre += centre.count_ones() as u64;
            self.crosstalk += (centre & !lanes.entry_centre).count_ones() as u64;
        }
    }
}

/// Where a column's rays come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A plane wave travelling along this unit direction.
    Parallel(DVec3),
    /// An isotropic point source at this position (above the launch plane).
    Point(DVec3),
}

impl ColumnPlan {
    /// The point source, if the light is one.
    pub fn source(&self) -> Option<DVec3> {
        match self.light {
            Light::Point(src) => Some(src),
            Light::Parallel(_) => None,
        }
    }

    /// Direction of the ray launched at `origin`: the plane wave's, or `(origin − source)/|…|`.
    #[inline]
    pub fn dir(&self, origin: DVec3) -> DVec3 {
        match self.light {
            Light::Parallel(d) => d,
            Light::Point(src) => {
                let v = origin - src;
                v / v.length_squared().sqrt()
            }
        }
    }
}

/// The set-up of [`LensSystem::trace_column`] for one launch plane and light.
#[derive(Debug, Clone)]
pub struct ColumnPlan {
    light: Light,
    z0: f64,
    /// The `f32` filter's constants; `None` when the rays are never the common case (an exact front,
    /// upward rays, a launch plane below the front) or the CPU lacks AVX2 + FMA.
    filter: Option<FilterPlan>,
}

#[derive(Debug, Clone)]
struct FilterPlan {
    inv_den: f64,
    inv_w: f64,
    w: f64,
    frames: Vec<FramePlan>,
    c: FilterConsts,
    /// The surrogate front's height correction: monomial coefficients (`f32`, as
    /// `Surrogate::coeffs`) and `1/scale`; `None` for a sphere front.
    poly: Option<(Vec<f32>, f32)>,
    /// The exact mapped front's Q9 elements; `None` for a sphere or surrogate front.
    mapped: Option<Arc<MappedPlan>>,
    /// With real neighbours ([`LensSystem::patch_maps`]): each prism's own patch's elements (index
    /// `k − k_lo`), which a lane's Newton takes by the frame it is traced in; `None`: every prism's
    /// patch is `mapped`.
    patches: Option<Arc<[Arc<MappedPlan>]>>,
    /// The centre `c` of the prism's arc range `[c − q, c + q]` (local frame): a lane batch is traced in
    /// the frame `k = round((arc − c)/w)` of its first lane's launch arc.
    prism_c: f64,
    /// The band table ([`LensSystem::wall_band`]): entry `i`, the highest point (relative to the sphere
    /// centre) of the patch within `(i + 1)·BAND_STEP` of a wall `y = ±w/2`.
    band: Arc<[f32]>,
    /// The radial-band table ([`LensSystem::radial_band`]): per crossing plane at `c ± (w − q)`, `y`
    /// bin, slope class and distance bin, the height a lane's crossing must clear.
    radial_band: Arc<[f32]>,
}

/// The exact mapped front as the filter evaluates it: the FEM field's own Q9 elements
/// ([`crate::mechanics::Q9Cell`]) over the cell, the rows the front can reach, in `f32` relative to the
/// fitted sphere's centre (the Newton start), and the material sphere with its bilinear form field.
#[derive(Debug, Clone)]
pub(super) struct MappedPlan {
    /// Interior column breaks (material `x`): a lane's column is how many of them it is at or beyond.
    col_breaks: Vec<f32>,
    /// Per column: `x0`, `2/Δx`, `Δx/2`, the profile heights at its three node columns less `T`.
    cols: Vec<[f32; 6]>,
    /// Interior breaks (height fractions) between the kept rows.
    row_breaks: Vec<f32>,
    /// Per kept row: `s0`, `2/Δs`, `Δs/2`, `1 − s0`.
    rows: Vec<[f32; 4]>,
    /// Per element (kept row · columns + column): the centre node (relative to the sphere centre),
    /// then the nine nodes less the centre node, `(X, Z)` each.
    elems: Vec<[f32; 20]>,
    /// The material sphere: `R`, `R²` and the apex height `T`. Heights are carried relative to `T`
    /// (the sag, and the profile less `T`): the top rows are ~0.15 mm thick at z ≈ 22 mm, where the
    /// `f32` spacing of z itself (2e-6 mm) would put 1e-5 of error on the row coordinate `η`, and the
    /// narrow wall columns (Δx ≈ 0.1 mm) carry that into the gradient at ~5e-5.
    r: f32,
    r2: f32,
    t: f32,
    /// `w/2 − guard`: the material clip, the f64 tracer's `|x|, |y| <= w/2` with the margin.
    half_in: f32,
    field: Option<GridPlan>,
    /// Per element: the factor its hits' margins take, `max(1, bend/MAPPED_BEND)` for a front whose
    /// normal turns at `bend` there (infinite where it turns faster than [`MAPPED_BEND_MAX`] or was
    /// not sampled: those hits go to `f64`).
    scale: Vec<f32>,
}

/// A [`FieldGrid`] in `f32`.
#[derive(Debug, Clone)]
struct GridPlan {
    a: [f32; 2],
    b: [f32; 2],
    /// `nx − 1`, `ny − 1` (the clamp) and `nx − 2`, `ny − 2` (the last cell).
    top: [f32; 2],
    last: [f32; 2],
    nx: i32,
    values: Vec<f32>,
}

/// Newton steps of the filter on the mapped front from the fitted sphere's root: the start is within
/// ~0.3 mm, the steps converge quadratically (~0.3 → 1e-2 → 1e-5 → rounding), and a lane whose last
/// step exceeds [`MAPPED_STEP`] goes to `f64`.
const MAPPED_NEWTON: usize = 4;
/// The same with real neighbours ([`FilterPlan::patches`]): a neighbour's patch lies up to ~1 mm from
/// this lens's sphere in its frame (a strip's outermost lens leans toward its neighbour), two steps more.
const MAPPED_NEWTON_NEIGHBOURS: usize = 6;
/// Largest last Newton step (mm) the filter accepts on the mapped front: 10x the `f32` rounding floor
/// of the position (~2e-6 mm at |p| < 10 mm from the sphere centre), 1/25 of [`FILTER_GUARD`].
const MAPPED_STEP: f32 = 2e-5;
/// A mapped-front hit must lie this far (in reference coordinates, of the element's half-width) inside
/// its Q9 element, and inside its cell of a bilinear form field: there the element and the field cell
/// the `f64` tracer picks are the filter's, though its last step moves the hit by up to [`MAPPED_STEP`]
/// (≥ 4e-5 mm here: elements are ≥ 0.08 mm across, field cells ≥ 0.1 mm), so the normal is the same
/// one (the gradients jump between elements and field cells).
const MAPPED_INNER: f32 = 1e-3;
/// The band table's step (mm) and length: lanes launched within `BAND_STEP · BAND_STEPS` of a wall in
/// `y` may cross it before their hit (the steepest scan rays drift ~0.2 mm over the patch's depth).
const BAND_STEP: f64 = 0.02;
const BAND_STEPS: usize = 24;
/// The radial-band table's distance bins ([`BAND_STEP`] each: 1.28 mm from a wall's plane) and `y`
/// bins across the row.
const RADIAL_STEPS: usize = 64;
const RADIAL_YBINS: usize = 32;
/// The radial-band table's slope classes (mm of height per mm of distance from the wall): a lane
/// takes the steepest class its segment's slope `−d_z/(d·n)` reaches (a ray 30° off the wall plane
/// rises 1.7, one 5° off 11).
const RADIAL_SLOPES: [f64; 8] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0];
/// Largest `y` drift (mm) between a lane's launch point and its wall crossing that the radial-band
/// table's `y` bins allow for (each entry covers its bin widened by this).
const RADIAL_DRIFT: f64 = 0.2;
/// How far in from each side of the cell (material `x`, mm) [`LensSystem::radial_band`] samples the
/// patch: past the table's reach (1.28 mm) by more than the patch's lean across its depth.
const RADIAL_REACH: f64 = 1.8;
/// The distance to a wall plane a radial-band sample may differ by from the patch points within half
/// its `x` step (`RADIAL_REACH/96` ≈ 0.019 mm, the patch's `|∂p/∂x|` ≤ ~1.5 there, ×2; mm).
const RADIAL_SLOP: f64 = 0.03;
/// What the band table's sampling may miss (mm): the patch's slope (≤ ~1 near the walls) over half a
/// grid step of `w/128`, ×2.
const BAND_SLACK: f64 = 0.06;
/// Fastest turn of the front's normal (rad per mm of material position) at which a mapped-front hit's
/// decisions after the front keep the filter's margin. The `f32` hit carries ~2e-6 mm of rounding in its
/// material position, so the normal carries `bend · 2e-6` rad, which the ~25 mm to the sheet (less the
/// refraction, ×0.3) turns into ~`bend · 1.5e-5` mm at the base: 3e-5 mm at this limit, against
/// [`FILTER_GUARD`] / 10 = 5e-5 (measured: the valley's wall elements of the concave cell, 11 rad/mm, put
/// 1.2e-4 mm there). The sphere turns at 0.13. In an element that turns faster the margins of the base,
/// hole and detector decisions grow in proportion (`bend/MAPPED_BEND` times the margin), so the same
/// safety factor holds: the valley boundary layer's hits settle unless they fall near an edge.
const MAPPED_BEND: f64 = 2.0;
/// Fastest turn (rad/mm) the scaled margin is used for (40x the margin, 0.02 mm at the default): hits
/// in elements turning faster go to `f64`.
const MAPPED_BEND_MAX: f64 = 80.0;

/// The filter's scalar constants (broadcast once per column).
#[derive(Debug, Clone, Copy)]
struct FilterConsts {
    cx: f32,
    cz: f32,
    r2: f32,
    inv_r: f32,
    er: f32,
    nf: f32,
    kap: f32,
    sh: f32,
    /// The prism's radial walls at arcs `a± = c ± q`, less the margin: inside iff
    /// `x·pc − z·ps <= pd` (`arc < a+ `) and `z·ms − x·mc <= md` (`arc > a−`), with `pc, ps = cos, sin κa+`,
    /// `pd = a+ sinc(κa+) − g` and `mc, ms = cos, sin κa−`, `md = −a− sinc(κa−) − g` (the radial plane at
    /// arc `a` is `x cos κa − z sin κa = a sinc κa`).
    pc: f32,
    ps: f32,
    pd: f32,
    mc: f32,
    ms: f32,
    md: f32,
    /// The crossing planes at arcs `c ± (w − q)`, the neighbouring prisms' near walls (the prism's own
    /// when `q = w/2`, else past the strip between the prisms where both patches may lie), unshrunk:
    /// `x·xpc − z·xps = xpd` and `z·xms − x·xmc = xmd`, as the walls above.
    xpc: f32,
    xps: f32,
    xpd: f32,
    xmc: f32,
    xms: f32,
    xmd: f32,
    yh: f32,
    rh2_out: f32,
    rh2_in: f32,
    /// The hole's radius (mm).
    rh: f32,
    /// The margin `guard` (mm).
    g: f32,
}

/// One cell frame of the ring: the frame, the direction in it (`f32`), and the launch-point
/// offsets `ez·s + cx`, `ez·c − cz` (`ez = z0 − t_z`) of the local transform.
#[derive(Debug, Clone, Copy)]
struct FramePlan {
    f: Frame,
    dl: [f32; 3],
    kx: f64,
    kz: f64,
}

fn cpu_has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl LensSystem {
    /// The column set-up for rays launched from the plane `Z = z0` by `light`.
    pub fn column_plan(&self, light: Light, z0: f64) -> ColumnPlan {
        self.column_plan_with_guard(light, z0, FILTER_GUARD)
    }

    /// [`LensSystem::column_plan`] with the filter margin `guard` (mm); the tests shrink it to show
    /// the default's safety factor.
    pub fn column_plan_with_guard(&self, light: Light, z0: f64, guard: f64) -> ColumnPlan {
        let den = 1.0 + self.kappa * z0;
        let (d, downward) = match light {
            Light::Parallel(d) => (d, d.z < 0.0),
            Light::Point(src) => (DVec3::NEG_Z, src.z > z0 && src.is_finite()),
        };
        let sphere = match &self.front {
            Front::Sphere { centre, radius } => Some((*centre, *radius, None)),
            Front::Surrogate(s) => Some((s.centre, s.radius, Some(s))),
            Front::Mapped { centre, radius, .. } => Some((*centre, *radius, None)),
        };
        let mapped = match &self.front {
            Front::Mapped { map, centre, .. } if guard == FILTER_GUARD => {
                self.mapped_cache.get_or_init(|| self.mapped_plan(map.as_ref(), *centre, guard).map(Arc::new)).clone()
            }
            Front::Mapped { map, centre, .. } => self.mapped_plan(map.as_ref(), *centre, guard).map(Arc::new),
            _ => None,
        };
        // Real neighbours: each patch's own plan, relative to this lens's sphere centre in its frame
        // (the Newton start there); every patch must have one, or the rays go to `f64`.
        let patch_plans = |guard: f64| -> Option<Arc<[Arc<MappedPlan>]>> {
            let (maps, Front::Mapped { centre, .. }) = (self.patch_maps.as_ref()?, &self.front) else { return None };
            maps.iter().map(|m| self.mapped_plan(m.as_ref(), *centre, guard).map(Arc::new)).collect()
        };
        let patches = match (&self.patch_maps, guard == FILTER_GUARD) {
            (None, _) => None,
            (Some(_), true) => self.patch_plans_cache.get_or_init(|| patch_plans(guard)).clone(),
            (Some(_), false) => patch_plans(guard),
        };
        // The prism a batch is traced in: the cell's own `[−w/2, w/2]` for a front clipped to its cell;
        // for a mapped patch (clipped in material coordinates, so on a strip's lens it leans out of its
        // cell's radial walls), the patch's own arc range `[c − h, c + h]` ([`LensSystem::patch_arcs`])
        // narrowed to `q = w − h` where the neighbours' copies (at `c ± w`, as wide) would reach into it.
        // Inside the prism the front is this patch alone, whatever the lean.
        let w = self.cell().pitch();
        let (prism_c, q) = match &self.front {
            Front::Mapped { .. } => {
                let (lo, hi) = self.patch_arcs;
                let h = 0.5 * (hi - lo);
                (0.5 * (lo + hi), (0.5 * w).min(w - h))
            }
            _ => (0.0, 0.5 * w),
        };
        let (a_lo, a_hi) = (prism_c - q, prism_c + q);
        let (x_lo, x_hi) = (prism_c - (w - q), prism_c + (w - q));
        let usable = match &self.front {
            Front::Mapped { .. } => {
                mapped.is_some()
                    && q > 4.0 * guard
                    && prism_c.is_finite()
                    && (self.patch_maps.is_none() || patches.is_some())
            }
            _ => true,
        };
        let filter = match sphere {
            Some((centre, radius, surrogate))
                if usable && self.filter && downward && z0 >= self.z_top && den > 0.0 && cpu_has_avx2_fma() =>
            {
                let r_hole = self.r_hole2.sqrt();
                let g = guard;
                let frames = (self.k_lo..=self.k_hi)
                    .map(|k| {
                        let f = self.frame(k);
                        let dl = f.to_local_d(d);
                        let ez = z0 - f.tz;
                        FramePlan {
                            f,
                            dl: [dl.x as f32, dl.y as f32, dl.z as f32],
                            kx: ez * f.s + centre.x,
                            kz: ez * f.c - centre.z,
                        }
                    })
                    .collect();
                let c = FilterConsts {
                    cx: centre.x as f32,
                    cz: centre.z as f32,
                    r2: (radius * radius) as f32,
                    inv_r: (1.0 / radius) as f32,
                    er: (1.0 / self.eta()) as f32,
                    nf: (self.eta() / self.aperture().fill_index()) as f32,
                    kap: self.kappa as f32,
                    sh: self.aperture().sheet_thickness() as f32,
                    pc: (self.kappa * a_hi).cos() as f32,
                    ps: (self.kappa * a_hi).sin() as f32,
                    pd: (a_hi * sinc(self.kappa * a_hi) - g) as f32,
                    mc: (self.kappa * a_lo).cos() as f32,
                    ms: (self.kappa * a_lo).sin() as f32,
                    md: (-a_lo * sinc(self.kappa * a_lo) - g) as f32,
                    xpc: (self.kappa * x_hi).cos() as f32,
                    xps: (self.kappa * x_hi).sin() as f32,
                    xpd: (x_hi * sinc(self.kappa * x_hi)) as f32,
                    xmc: (self.kappa * x_lo).cos() as f32,
                    xms: (self.kappa * x_lo).sin() as f32,
                    xmd: (-x_lo * sinc(self.kappa * x_lo)) as f32,
                    yh: (0.5 * w - g) as f32,
                    rh2_out: ((r_hole + g) * (r_hole + g)) as f32,
                    rh2_in: ((r_hole - g).max(0.0) * (r_hole - g).max(0.0)) as f32,
                    rh: r_hole as f32,
                    g: g as f32,
                };
                let poly = surrogate.map(|s| (s.coeffs.iter().map(|&c| c as f32).collect(), (1.0 / s.scale) as f32));
                let band = Arc::clone(self.band_cache.get_or_init(|| self.wall_band(centre.z)));
                let radial_band =
                    Arc::clone(self.radial_band_cache.get_or_init(|| self.radial_band(centre.z, x_lo, x_hi)));
                Some(FilterPlan {
                    inv_den: 1.0 / den,
                    inv_w: 1.0 / w,
                    w,
                    frames,
                    c,
                    poly,
                    mapped,
                    patches,
                    prism_c,
                    band,
                    radial_band,
                })
            }
            _ => None,
        };
        ColumnPlan { light, z0, filter }
    }

    /// The band table of [`FilterPlan`]: for `i < BAND_STEPS`, the highest local `z` (less `cz`, the
    /// filter's sphere centre) of the front patch over `|y| >= w/2 − (i + 1)·BAND_STEP`, sampled on
    /// a grid of `w/128` in `x` and `BAND_STEP/4` in `y`, plus [`BAND_SLACK`] for what the grid misses.
    /// With real neighbours, the highest over every patch of the ring, each in its own frame.
    fn wall_band(&self, cz: f64) -> Arc<[f32]> {
        let w = self.cell().pitch();
        let half = 0.5 * w;
        let mut band = Vec::with_capacity(BAND_STEPS);
        let mut top = f64::NEG_INFINITY;
        let patches = if self.patch_maps.is_some() { self.k_lo..=self.k_hi } else { 0..=0 };
        let height =
            |x: f64, y: f64| patches.clone().map(|k| self.patch_point_local(k, x, y).z).fold(f64::MIN, f64::max);
        for i in 0..BAND_STEPS {
            for q in 0..4 {
                let y = half - (i as f64 + (q as f64 + 1.0) / 4.0) * BAND_STEP;
                for a in 0..=128 {
                    let x = w * (a as f64 / 128.0 - 0.5);
                    for y in [y, -y] {
                        top = top.max(height(x, y));
                    }
                }
            }
            if i == 0 {
                for a in 0..=128 {
                    let x = w * (a as f64 / 128.0 - 0.5);
                    top = top.max(height(x, half)).max(height(x, -half));
                }
            }
            band.push((top - cz + BAND_SLACK) as f32);
        }
        band.into()
    }

    /// The radial-band table of [`FilterPlan`], per crossing plane (the one at arc `a_hi` first, then
    /// `a_lo`: the neighbouring prisms' near walls), per `y` bin `j < RADIAL_YBINS` of the row
    /// (`w/RADIAL_YBINS` wide), per slope `σ` of [`RADIAL_SLOPES`], per distance bin `I < RADIAL_STEPS`:
    /// the highest `z_P − u·σ` (local `z` less `cz`, plus [`BAND_SLACK`]) over the points `P` of the
    /// front patch and of its copy in the prism beyond the plane that lie on the patch's side of the
    /// plane, within `(I + 1)·BAND_STEP` of it and within [`RADIAL_DRIFT`] of bin `j` in `y`,
    /// `u = i·BAND_STEP` the lower edge of the distance bin `i` holding `P`. A ray segment that rises by
    /// at least `σ` per mm of distance from the plane is above every such point if its crossing `W`
    /// is above the entry. Sampled over material `x` within [`RADIAL_REACH`] of each side of the cell (the
    /// patch's points nearest a wall: a mapped patch is clipped there; a sphere or surrogate patch is
    /// clipped by the prism, so its samples run past the cell and are kept inside it) by
    /// `RADIAL_REACH/96`, and `y` by `w/128`. The wall planes have no `y` component, so a sample's
    /// distance is within [`RADIAL_SLOP`] of every point within half an `x` step of it: each is binned
    /// at its distance less that, and in every `y` bin within the drift and half a `y` step of it.
    fn radial_band(&self, cz: f64, a_lo: f64, a_hi: f64) -> Arc<[f32]> {
        let w = self.cell().pitch();
        let half = 0.5 * w;
        let k = self.kappa;
        let (pc, ps, pd) = ((k * a_hi).cos(), (k * a_hi).sin(), a_hi * sinc(k * a_hi));
        let (mc, ms, md) = ((k * a_lo).cos(), (k * a_lo).sin(), -a_lo * sinc(k * a_lo));
        let mapped = matches!(self.front, Front::Mapped { .. });
        let past = if mapped { 0.0 } else { 0.2 * half };
        let (nd, ny) = (RADIAL_STEPS, RADIAL_YBINS);
        let bw = w / ny as f64;
        let reach_y = 0.5 * bw + RADIAL_DRIFT + 0.5 * w / 128.0;
        let mut top = vec![f64::NEG_INFINITY; 2 * ny * nd];
        // A sample at distance `d` stands for points down to `d − RADIAL_SLOP`: those past the plane
        // (the neighbour's patch beyond its wall) are not on the segment's side.
        let bin = |d: f64| (d >= -RADIAL_SLOP).then(|| ((d - RADIAL_SLOP) / BAND_STEP).floor().max(0.0) as usize);
        let (next, prev) = (self.frame(1), self.frame(-1));
        let steps = 96;
        // With real neighbours every prism of the ring as the launch prism: its patch against both
        // planes, its neighbours' against the plane on their side (one table holds the highest of all).
        let launch = if self.patch_maps.is_some() { self.k_lo..=self.k_hi } else { 0..=0 };
        for side in [-1.0, 1.0] {
            for a in 0..=steps {
                let x = side * (half - RADIAL_REACH + (RADIAL_REACH + past) * a as f64 / steps as f64);
                for b in 0..=128 {
                    let y = w * (b as f64 / 128.0 - 0.5);
                    let p = self.front_point_local(x, y);
                    if !mapped && !self.in_cell_local(p) {
                        continue;
                    }
                    let j_lo = (((y - reach_y + half) / bw).floor().max(0.0) as usize).min(ny - 1);
                    let j_hi = (((y + reach_y + half) / bw).floor().max(0.0) as usize).min(ny - 1);
                    // The patch itself against both planes, its copies (or real neighbours) in the
                    // next and the previous prism against the plane on their side.
                    let mut hits = Vec::with_capacity(4);
                    for k in launch.clone() {
                        let p = self.patch_point_local(k, x, y);
                        hits.push((0, p, pd - (p.x * pc - p.z * ps)));
                        hits.push((1, p, md - (p.z * ms - p.x * mc)));
                        let real = self.patch_maps.is_some();
                        if !real || k < self.k_hi {
                            let pn = next.to_global_p(if real { self.patch_point_local(k + 1, x, y) } else { p });
                            hits.push((0, pn, pd - (pn.x * pc - pn.z * ps)));
                        }
                        if !real || k > self.k_lo {
                            let pp = prev.to_global_p(if real { self.patch_point_local(k - 1, x, y) } else { p });
                            hits.push((1, pp, md - (pp.z * ms - pp.x * mc)));
                        }
                    }
                    for (wall, q, d) in hits {
                        let Some(i) = bin(d).filter(|&i| i < nd) else { continue };
                        for j in j_lo..=j_hi {
                            let t = &mut top[(wall * ny + j) * nd + i];
                            *t = t.max(q.z);
                        }
                    }
                }
            }
        }
        // Per slope class: the running maximum of `top[i] − i·BAND_STEP·σ` over the distance bins.
        let mut out = Vec::with_capacity(2 * ny * RADIAL_SLOPES.len() * nd);
        for row in top.chunks(nd) {
            for &sigma in &RADIAL_SLOPES {
                let mut m = f64::NEG_INFINITY;
                for (i, &t) in row.iter().enumerate() {
                    m = m.max(t - i as f64 * BAND_STEP * sigma);
                    out.push((m - cz + BAND_SLACK) as f32);
                }
            }
        }
        out.into()
    }

    /// The mapped front's [`MappedPlan`], or `None` when the map has no Q9 form or the front's field
    /// no grid (those rays go to `f64`).
    fn mapped_plan(&self, map: &dyn crate::mechanics::PlaneMap, centre: DVec3, guard: f64) -> Option<MappedPlan> {
        let w = self.cell().pitch();
        let half = 0.5 * w;
        let q9 = map.q9_cell(half)?;
        let field = match &self.field {
            None => None,
            Some(f) => Some(f.grid()?),
        };
        let nc = q9.xb.len() - 1;
        let nrow = q9.sb.len() - 1;
        // Lowest height fraction the front reaches over the cell (sampled, with a margin of a row's
        // worth): rows below it are never needed.
        let column_h = |x: f64| {
            let c = q9.xb.partition_point(|&b| b <= x).clamp(1, nc) - 1;
            let xi = 2.0 * (x - q9.xb[c]) / (q9.xb[c + 1] - q9.xb[c]) - 1.0;
            let (l, _) = crate::mechanics::fem::element::lagrange(xi);
            l[0] * q9.h[c][0] + l[1] * q9.h[c][1] + l[2] * q9.h[c][2]
        };
        let n = 32;
        let mut s_min = f64::INFINITY;
        for a in 0..=n {
            for b in 0..=n {
                let (x, y) = (w * (a as f64 / n as f64 - 0.5), w * (b as f64 / n as f64 - 0.5));
                s_min = s_min.min(self.material_front(x, y) / column_h(x));
            }
        }
        let s_min = s_min - 0.05 * (1.0 - s_min) - 1e-3;
        let row0 = q9.sb.partition_point(|&b| b <= s_min).clamp(1, nrow) - 1;
        // The normal's rate of change (rad per mm of material x or y) where the front crosses each kept
        // element: the map's, sampled inside the element (finite differences that stay in it), plus the
        // bilinear field's twist (its only second derivative). An element no sample reached is steep.
        let kept = nrow - row0;
        let mut bend = vec![f64::INFINITY; kept * nc];
        let normal = |x: f64, y: f64| {
            let h = self.material_front(x, y);
            self.normal_with(map.gradient(DVec2::new(x, h)), x, y, (0.0, 0.0))
        };
        let row_of = |x: f64, y: f64| q9.sb.partition_point(|&b| b <= self.material_front(x, y) / column_h(x));
        for c in 0..nc {
            let (xa, dx) = (q9.xb[c], q9.xb[c + 1] - q9.xb[c]);
            let eps = 1e-4 * dx;
            for a in 0..8 {
                let x = xa + dx * (a as f64 + 0.5) / 8.0;
                for b in 0..=64 {
                    let y = (w * (b as f64 / 64.0 - 0.5)).clamp(-half + 2.0 * eps, half - 2.0 * eps);
                    let r = row_of(x, y);
                    if r <= row0 || r > nrow || row_of(x + eps, y) != r || row_of(x, y + eps) != r {
                        continue;
                    }
                    let e = (r - 1 - row0) * nc + c;
                    let n0 = normal(x, y);
                    let g = (normal(x + eps, y) - n0).length().max((normal(x, y + eps) - n0).length()) / eps;
                    bend[e] = if bend[e].is_finite() { bend[e].max(g) } else { g };
                }
            }
        }
        let twist = field.as_ref().map_or(0.0, |g| {
            let v = |i: usize, j: usize| g.values[j * g.nx + i];
            let mut t: f64 = 0.0;
            for j in 0..g.ny - 1 {
                for i in 0..g.nx - 1 {
                    t = t.max((v(i + 1, j + 1) - v(i + 1, j) - v(i, j + 1) + v(i, j)).abs());
                }
            }
            t * (g.b.x * g.b.y).abs()
        });
        let scale = bend
            .iter()
            .map(|&b| {
                let b = b + twist;
                if b <= MAPPED_BEND_MAX {
                    (b / MAPPED_BEND).max(1.0) as f32
                } else {
                    f32::INFINITY
                }
            })
            .collect();
        let elems = (row0..nrow)
            .flat_map(|r| (0..nc).map(move |c| r * nc + c))
            .map(|e| {
                let nodes = &q9.nodes[e];
                let mid = nodes[4];
                let mut out = [0f32; 20];
                out[0] = (mid.x - centre.x) as f32;
                out[1] = (mid.y - centre.z) as f32;
                for (k, p) in nodes.iter().enumerate() {
                    out[2 + 2 * k] = (p.x - mid.x) as f32;
                    out[3 + 2 * k] = (p.y - mid.y) as f32;
                }
                out
            })
            .collect();
        let cols = (0..nc)
            .map(|c| {
                let dx = q9.xb[c + 1] - q9.xb[c];
                let h = q9.h[c];
                let t = self.cell().thickness();
                let (h0, h1, h2) = ((h[0] - t) as f32, (h[1] - t) as f32, (h[2] - t) as f32);
                [q9.xb[c] as f32, (2.0 / dx) as f32, (0.5 * dx) as f32, h0, h1, h2]
            })
            .collect();
        let rows = (row0..nrow)
            .map(|r| {
                let ds = q9.sb[r + 1] - q9.sb[r];
                [q9.sb[r] as f32, (2.0 / ds) as f32, (0.5 * ds) as f32, (1.0 - q9.sb[r]) as f32]
            })
            .collect();
        let field = field.map(|g: FieldGrid| GridPlan {
            a: [g.a.x as f32, g.a.y as f32],
            b: [g.b.x as f32, g.b.y as f32],
            top: [(g.nx - 1) as f32, (g.ny - 1) as f32],
            last: [(g.nx - 2) as f32, (g.ny - 2) as f32],
            nx: g.nx as i32,
            values: g.values.iter().map(|&v| v as f32).collect(),
        });
        let plan = MappedPlan {
            col_breaks: q9.xb[1..nc].iter().map(|&b| b as f32).collect(),
            cols,
            row_breaks: q9.sb[row0 + 1..nrow].iter().map(|&b| b as f32).collect(),
            rows,
            elems,
            r: self.cell().radius() as f32,
            r2: (self.cell().radius() * self.cell().radius()) as f32,
            t: self.cell().thickness() as f32,
            half_in: (half - guard) as f32,
            field,
            scale,
        };
        Some(plan)
    }

    /// Trace every stratum of `col` along the plan's direction and report each fate to `sink`:
    /// exactly the fates of [`LensSystem::trace_fast`] ray by ray (see the module doc), in batches
    /// of [`LANES`] through the `f32` filter where the CPU allows.
    pub fn trace_column<S: Sink>(&self, plan: &ColumnPlan, col: &Column, sink: &mut S) {
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(fp) = &plan.filter {
                // SAFETY: `filter` is set only when the running CPU reports AVX2 and FMA. The flat
                // lens gets its own build with the κ terms dropped (plane base and detector).
                unsafe {
                    let front = if fp.mapped.is_some() {
                        MAPPED
                    } else if fp.poly.is_some() {
                        SURR
                    } else {
                        SPHERE
                    };
                    macro_rules! go {
                        ($bent:expr, $point:expr) => {
                            match front {
                                MAPPED => self.column_avx2::<S, $bent, $point, MAPPED>(plan, fp, col, sink),
                                SURR => self.column_avx2::<S, $bent, $point, SURR>(plan, fp, col, sink),
                                _ => self.column_avx2::<S, $bent, $point, SPHERE>(plan, fp, col, sink),
                            }
                        };
                    }
                    match (self.kappa == 0.0, plan.light) {
                        (true, Light::Parallel(_)) => go!(false, false),
                        (true, Light::Point(_)) => go!(false, true),
                        (false, Light::Parallel(_)) => go!(true, false),
                        (false, Light::Point(_)) => go!(true, true),
                    }
                };
                return;
            }
        }
        self.column_exact(plan, col, 0, sink);
    }

    /// Strata `b0..m` one by one in `f64`.
    fn column_exact<S: Sink>(&self, plan: &ColumnPlan, col: &Column, b0: u32, sink: &mut S) {
        for b in b0..col.m {
            let origin = col.origin(b, plan.z0);
            let o = self.trace_fast(Ray { origin, dir: plan.dir(origin) });
            sink.ray(b, o.fate, o.entry, o.cell);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn column_avx2<S: Sink, const BENT: bool, const POINT: bool, const FRONT: u8>(
        &self,
        plan: &ColumnPlan,
        fp: &FilterPlan,
        col: &Column,
        sink: &mut S,
    ) {
        use x16::{D, V};
        let c = &fp.c;
        let ring = self.ring;
        // The prisms along the bend that hold a patch (`fp.frames[k − k_lo]`), and the holes.
        let (k_lo, k_hi) = (self.k_lo, self.k_hi);
        let z0 = plan.z0;
        let (k1, k2) = (col.key as u32, (col.key >> 32) as u32);
        let (x0, dx, y0, dy, av) =
            (D::splat(col.x0), D::splat(col.dx), D::splat(col.y0), D::splat(col.dy), D::splat(col.a as f64));
        let s = V::splat;
        let (one, zero, two) = (s(1.0), s(0.0), s(2.0));
        let (pc, ps, pd, mc, ms, md, yh) = (s(c.pc), s(c.ps), s(c.pd), s(c.mc), s(c.ms), s(c.md), s(c.yh));
        let half = s((0.5 * fp.w) as f32);
        let (cx, cz, kap) = (s(c.cx), s(c.cz), s(c.kap));
        let (rh2_out, rh2_in) = (s(c.rh2_out), s(c.rh2_in));
        let (wf, inv_wf, theta) = (s(fp.w as f32), s((1.0 / fp.w) as f32), s((self.kappa * fp.w) as f32));
        let (ring_f, ring1_f) = (s(ring as f32), s((ring + 1) as f32));
        let (hole_lo_f, hole_hi_f) = (s(self.hole_lo as f32), s(self.hole_hi as f32));
        let in_arcs = |x: V, z: V| x.fms(pc, z.mul(ps)).le(pd).and(z.fms(ms, x.mul(mc)).le(md));
        let inside = |x: V, y: V, z: V| y.abs().le(yh).and(in_arcs(x, z));
        // Distance-to-axis coordinates of a point p (frame k) in the frame of cell k + dk, rotated
        // about o by φ = dk·κw: x' = p_x cos φ − p_z sin φ − dk·w·sinc φ (exact, no 1/κ), with the
        // even series of cos and sinc (|φ| < 0.65 here: truncation < 1e-7 relative).
        let rot_x = |px: V, pz: V, dk: V| {
            let phi = dk.mul(theta);
            let p2 = phi.mul(phi);
            let cos = one.sub(p2.mul(s(0.5).sub(p2.mul(s(1.0 / 24.0).sub(p2.mul(s(1.0 / 720.0)))))));
            let sinc = one.sub(p2.mul(s(1.0 / 6.0).sub(p2.mul(s(1.0 / 120.0).sub(p2.mul(s(1.0 / 5040.0)))))));
            px.mul(cos).sub(pz.mul(phi.mul(sinc))).sub(dk.mul(wf).mul(sinc))
        };
        // The surrogate's height correction ρ(X, Y) and its gradient (nested Horner, as
        // `Surrogate::correction`), coefficients broadcast once per column.
        const DP: usize = SURROGATE_DEGREE + 1;
        let (coef, inv_scale) = match &fp.poly {
            Some((c, k)) => {
                let mut a = [zero; DP * DP];
                for (v, &x) in a.iter_mut().zip(c) {
                    *v = s(x);
                }
                (a, s(*k))
            }
            None => ([zero; DP * DP], zero),
        };
        let mapped = fp.mapped.as_deref();
        let poly = |x: V, y: V| {
            let (u, v) = (x.mul(inv_scale), y.mul(inv_scale));
            let (mut r, mut ru, mut rv) = (zero, zero, zero);
            for i in (0..DP).rev() {
                let (mut row, mut drow) = (zero, zero);
                for j in (0..DP - i).rev() {
                    drow = drow.fma(v, row);
                    row = row.fma(v, coef[i * DP + j]);
                }
                ru = ru.fma(u, r);
                r = r.fma(u, row);
                rv = rv.fma(u, drow);
            }
            (r, ru.mul(inv_scale), rv.mul(inv_scale))
        };
        let mut b = 0u32;
        while b < col.m {
            // Lanes past the column's end (a partial last batch) are computed and discarded.
            let live: u32 = if col.m - b >= LANES { u32::MAX >> (32 - LANES) } else { (1u32 << (col.m - b)) - 1 };
            // Jitter and f64 launch points: the arithmetic of `Column::origin`, lane by lane.
            let base = col.a * col.m + b;
            let (ux, uy) = (x16::jitter24(base, k1), x16::jitter24(base, k2));
            let xs = x0.add(av.add(ux).mul(dx));
            let ys = y0.add(D::iota(b as f64).add(uy).mul(dy));
            // The prism k of lane 0 (as `cell_index`, about the prism's centre), the row j of every
            // lane; lanes launched over another prism fail `inside`.
            let xa = xs.first();
            let arc = xa * fp.inv_den * atanc(self.kappa * xa * fp.inv_den);
            let k = round_i32((arc - fp.prism_c) * fp.inv_w);
            let mut lanes = LaneCells {
                entry_k: [k; 16],
                entry_j: [0; 16],
                end_k: [0; 16],
                end_j: [0; 16],
                entry_centre: 0,
                end_centre: 0,
            };
            let (mut sheet, mut det, mut wall, mut missed) = (0u32, 0u32, 0u32, 0u32);
            // Lanes shown to leave the ring without meeting a front patch.
            let mut escaped = 0u32;
            if (k_lo..=k_hi).contains(&k) {
                let jd = ys.mul(D::splat(fp.inv_w)).round();
                let jf_launch = jd.to_f32();
                let oy_launch = ys.sub(jd.mul(D::splat(fp.w))).to_f32();
                // The launch point (cell frame `f`, relative to the sphere centre, then f32: |o| < 2R)
                // and the direction, lane by lane.
                let launch = |f: &FramePlan| -> [V; 5] {
                    let ex = xs.sub(D::splat(f.f.tx));
                    let ox = ex.fms(D::splat(f.f.c), D::splat(f.kx)).to_f32();
                    let oz = ex.fma(D::splat(f.f.s), D::splat(f.kz)).to_f32();
                    let (ddx, ddy, ddz) = match plan.light {
                        Light::Point(src) if POINT => {
                            // Per lane: (origin − source)/|…| (as `ColumnPlan::dir`), into the cell frame.
                            let (vx, vy, vz) = (xs.sub(D::splat(src.x)), ys.sub(D::splat(src.y)), D::splat(z0 - src.z));
                            let r = vx.mul(vx).add(vy.mul(vy)).add(vz.mul(vz)).sqrt();
                            let (gx, gy, gz) = (vx.div(r), vy.div(r), vz.div(r));
                            let (fc, fs) = (D::splat(f.f.c), D::splat(f.f.s));
                            (gx.mul(fc).sub(gz.mul(fs)).to_f32(), gy.to_f32(), gx.mul(fs).add(gz.mul(fc)).to_f32())
                        }
                        _ => (s(f.dl[0]), s(f.dl[1]), s(f.dl[2])),
                    };
                    [ox, oz, ddx, ddy, ddz]
                };
                let [mut ox, mut oz, mut ddx, mut ddy, mut ddz] = launch(&fp.frames[(k - k_lo) as usize]);
                // Front sphere (|d| = 1): λ = −b − √(b² − c).
                let sphere = |ox: V, oy: V, oz: V, ddx: V, ddy: V, ddz: V| {
                    let bq = ox.fma(ddx, oy.fma(ddy, oz.mul(ddz)));
                    let cq = ox.fma(ox, oy.fma(oy, oz.fms(oz, s(c.r2))));
                    let disc = bq.fms(bq, cq);
                    (disc, zero.sub(bq).sub(disc.max(zero).sqrt()))
                };
                let (mut disc, mut t) = sphere(ox, oy_launch, oz, ddx, ddy, ddz);
                // Per lane: the frame its ray is traced in (the prism of its hit) and whether it was
                // launched over that prism.
                let mut kf = s(k as f32);
                let mut xlanes = zero;
                let mut xcross_ok = zero;
                // A lane whose sphere hit lies beyond a radial wall of the launch prism is traced in the
                // next prism's frame (frame k ± 1, when modelled). The ray crosses that prism's near
                // wall (the launch prism's own when the prisms touch) at W before its hit; it met no
                // patch on the way if it was launched inside its prism, W lies inside the row (so L→W
                // stays in the row: convex), the ray descends there, and W lies above every point of
                // the launch prism's patch and the next one's on this side of W's plane within the
                // launch point's distance of it (the radial band table, [`BAND_STEP`] per entry): the
                // segment lies within that distance, above W. Past W the segment lies in the next
                // prism, where the front is that prism's patch alone.
                {
                    let xb: &[f32] = &fp.radial_band;
                    let (hx, hz) = (t.fma(ddx, ox.add(cx)), t.fma(ddz, oz.add(cz)));
                    let to_p = hx.fms(pc, hz.mul(ps)).gt(s(c.pd + c.g));
                    let to_m = hz.fms(ms, hx.mul(mc)).gt(s(c.md + c.g));
                    let aimed = disc.gt(zero);
                    let all = one.ge(zero);
                    let (den_p, den_m) = (ddx.fms(s(c.xpc), ddz.mul(s(c.xps))), ddz.fms(s(c.xms), ddx.mul(s(c.xmc))));
                    // Crossing into the next modelled prism (predicted by the sphere hit), or leaving
                    // the ring through its outermost prism's outer wall (any lane heading for it).
                    let cross_p = if k < k_hi { to_p.and(aimed) } else { zero };
                    let cross_m = if k > k_lo { to_m.and(aimed).andnot(cross_p) } else { zero };
                    let crossing_x = cross_p.or(cross_m);
                    let esc_p = if k == k_hi {
                        den_p.gt(s(1e-3)).and(if k == k_lo { den_p.ge(den_m) } else { all }).andnot(crossing_x)
                    } else {
                        zero
                    };
                    let esc_m = if k == k_lo { den_m.gt(s(1e-3)).andnot(esc_p).andnot(crossing_x) } else { zero };
                    let tested = crossing_x.or(esc_p).or(esc_m);
                    if tested.mask() & live != 0 {
                        let (px, pz) = (ox.add(cx), oz.add(cz));
                        let lanes_p = cross_p.or(esc_p);
                        let (xpc, xps, xmc, xms) = (s(c.xpc), s(c.xps), s(c.xmc), s(c.xms));
                        let dist_p = s(c.xpd).sub(px.fms(xpc, pz.mul(xps)));
                        let dist_m = s(c.xmd).sub(pz.fms(xms, px.mul(xmc)));
                        let dist = lanes_p.select(dist_p, dist_m);
                        let den = lanes_p.select(den_p, den_m);
                        let tw = dist.div(den);
                        let (yw, zw) = (tw.fma(ddy, oy_launch), tw.fma(ddz, oz));
                        let (nd, nyb) = (RADIAL_STEPS as f32, RADIAL_YBINS as f32);
                        let bin = dist.mul(s(1.0 / BAND_STEP as f32)).floor();
                        let jy = yw.add(half).mul(s(nyb / fp.w as f32)).floor().max(zero).min(s(nyb - 1.0));
                        let ns = RADIAL_SLOPES.len() as f32;
                        let sigma = zero.sub(ddz).div(den);
                        let mut class = zero;
                        for &m in &RADIAL_SLOPES[1..] {
                            class = class.add(sigma.ge(s(m as f32)).and(one));
                        }
                        let row = lanes_p.select(zero, s(nyb)).add(jy).fma(s(ns), class);
                        let idx = bin.max(zero).min(s(nd - 1.0)).add(row.mul(s(nd)));
                        // SAFETY: every part of the index is clamped to its range (lanes past the
                        // distance bins fail `bin < nd`).
                        let zb = unsafe { V::gather(xb.as_ptr(), idx, 0) };
                        xcross_ok = inside(px, oy_launch, pz)
                            .and(bin.lt(s(nd)))
                            .and(den.gt(s(1e-3)))
                            .and(ddz.lt(zero))
                            .and(tw.gt(zero))
                            .and(yw.abs().le(yh))
                            .and(yw.sub(oy_launch).abs().le(s(RADIAL_DRIFT as f32)))
                            .and(zw.ge(zb.add(s(c.g))));
                        // Past the outermost prism's outer wall the ray's arc only grows away from the
                        // ring (it is monotone along a line): it meets no front patch, and the f64
                        // tracer calls it missed, with no entry, in the cell of its launch point.
                        escaped = esc_p.or(esc_m).and(xcross_ok).mask() & live;
                        let mut pick = |sel: V, dk: i32| {
                            if sel.mask() & live != 0 {
                                let [a, b, cc, d, e] = launch(&fp.frames[(k + dk - k_lo) as usize]);
                                ox = sel.select(a, ox);
                                oz = sel.select(b, oz);
                                ddx = sel.select(cc, ddx);
                                ddy = sel.select(d, ddy);
                                ddz = sel.select(e, ddz);
                                kf = sel.select(s((k + dk) as f32), kf);
                                xlanes = xlanes.or(sel);
                            }
                        };
                        pick(cross_p, 1);
                        pick(cross_m, -1);
                        if crossing_x.mask() & live != 0 {
                            (disc, t) = sphere(ox, oy_launch, oz, ddx, ddy, ddz);
                        }
                    }
                }
                let (px, pz) = (ox.add(cx), oz.add(cz));
                // A lane whose sphere hit lies in the next row across y (the rows are translates: the
                // same frame) is traced in that row's frame. The ray then crosses the shared wall
                // `y = ±w/2` at W before its hit; it met no patch of the launch row if W lies in the
                // prism and above every point of that patch within the band the segment L→W spans
                // (`half − |y_L|` of the wall: the band table, [`BAND_STEP`] per entry): the segment
                // lies in that band, above W (the ray descends).
                let sy0 = t.fma(ddy, oy_launch);
                let shift = sy0.gt(half).and(one).sub(sy0.lt(zero.sub(half)).and(one));
                let crossing = shift.ne(zero);
                let cross_mask = crossing.mask() & live;
                let (oy, jf) = if cross_mask != 0 {
                    let oy = shift.fnma(wf, oy_launch);
                    (disc, t) = sphere(ox, oy, oz, ddx, ddy, ddz);
                    (oy, jf_launch.add(shift))
                } else {
                    (oy_launch, jf_launch)
                };
                let launch_ok = if cross_mask != 0 {
                    let tw = shift.mul(half).sub(oy_launch).div(ddy);
                    let (xw, zw) = (tw.fma(ddx, ox), tw.fma(ddz, oz));
                    let bin = half.sub(oy_launch.abs()).mul(s(1.0 / BAND_STEP as f32)).floor();
                    let nb = fp.band.len() as f32;
                    // SAFETY: the index is clamped to the table (lanes past it fail `bin < nb`).
                    let zb = unsafe { V::gather(fp.band.as_ptr(), bin.max(zero).min(s(nb - 1.0)), 0) };
                    let across =
                        bin.lt(s(nb)).and(tw.gt(zero)).and(in_arcs(xw.add(cx), zw.add(cz))).and(zw.ge(zb.add(s(c.g))));
                    crossing.select(across, inside(px, oy_launch, pz))
                } else {
                    inside(px, oy_launch, pz)
                };
                // A lane traced in the next prism's frame must not also cross a row wall.
                let launch_ok = xlanes.select(xcross_ok.andnot(crossing), launch_ok);
                let (mut sx, mut sy, mut sz) = (t.fma(ddx, ox), t.fma(ddy, oy), t.fma(ddz, oz));
                let ir = s(c.inv_r);
                let (mut nx, mut ny, mut nz) = (sx.mul(ir), sy.mul(ir), sz.mul(ir));
                // Surrogate: Newton on g(λ) = z − ζ(X, Y) − ρ(X, Y) (relative to the sphere centre,
                // ζ = √(r² − X² − Y²)) from the sphere's root; converged when the last step is tiny
                // and the hit stays well on the cap; the normal ∝ (−Z_x, −Z_y, 1) at the last point.
                let mut front_ok = one.ge(zero);
                // The margin factor of the decisions after the front (> 1 in a fast-turning element of
                // the mapped front: `MAPPED_BEND`).
                let mut gscale = one;
                if FRONT == SURR {
                    let r2v = s(c.r2);
                    let mut step = zero;
                    let (mut zx, mut zy) = (zero, zero);
                    for it in 0..=FILTER_NEWTON {
                        let q = sy.fnma(sy, sx.fnma(sx, r2v));
                        front_ok = front_ok.and(q.gt(s(0.25)));
                        let zeta = q.max(s(0.25)).sqrt();
                        let (rho, rx, ry) = poly(sx.add(cx), sy);
                        zx = rx.sub(sx.div(zeta));
                        zy = ry.sub(sy.div(zeta));
                        if it == FILTER_NEWTON {
                            break;
                        }
                        let g = sz.sub(zeta).sub(rho);
                        let gp = ddz.sub(zx.mul(ddx)).sub(zy.mul(ddy));
                        step = g.div(gp);
                        t = t.sub(step);
                        (sx, sy, sz) = (t.fma(ddx, ox), t.fma(ddy, oy), t.fma(ddz, oz));
                    }
                    front_ok = front_ok.and(step.abs().lt(s(1e-4)));
                    let inv = one.div(zx.fma(zx, zy.fma(zy, one)).sqrt());
                    (nx, ny, nz) = (zero.sub(zx).mul(inv), zero.sub(zy).mul(inv), inv);
                }
                if FRONT == MAPPED {
                    // Newton on map(x, h(x, y)) = ray(λ), y = ray_y(λ), in the unknowns (x, λ), as
                    // `LensSystem::mapped_newton`, from the sphere's root and x ≈ X/(1 + κZ); the
                    // normal from the last iterate's gradient, as `normal_from`.
                    let mp = mapped.expect("the MAPPED kernel runs with a mapped plan");
                    let cand = live & launch_ok.and(disc.gt(s(FILTER_DISC))).mask();
                    let mut xm = sx.add(cx).div(kap.fma(sz.add(cz), one));
                    let mut last = zero;
                    let (mut na, mut nb, mut nc, mut nd, mut inner) = (one, zero, zero, zero, zero);
                    // MAPPED_NEWTON steps, then one more evaluation at the last iterate for the
                    // normal: the gradient jumps by up to ~1e-2 per 0.1 mm in the valley boundary
                    // layer, so it is taken at the converged point, as the f64 tracer does.
                    let steps = if fp.patches.is_some() { MAPPED_NEWTON_NEIGHBOURS } else { MAPPED_NEWTON };
                    for it in 0..=steps {
                        let ym = t.fma(ddy, oy);
                        let q = s(mp.r2).sub(xm.fma(xm, ym.mul(ym)));
                        front_ok = front_ok.and(q.gt(s(0.25)));
                        let root = q.max(s(0.25)).sqrt();
                        let ir = one.div(root);
                        // Height less T: minus the sag ρ²/(R + √(R² − ρ²)) (the stable form).
                        let mut hz = zero.sub(s(mp.r2).sub(q).div(s(mp.r).add(root)));
                        let (mut hx, mut hy) = (zero.sub(xm.mul(ir)), zero.sub(ym.mul(ir)));
                        let mut ok_field = one.ge(zero);
                        if let Some(g) = &mp.field {
                            let (d, dx, dy, ok) = grid_field(g, xm, ym);
                            (hz, hx, hy, ok_field) = (hz.add(d), hx.add(dx), hy.add(dy), ok);
                        }
                        let e = match &fp.patches {
                            None => q9_eval(mp, xm, hz, cand),
                            Some(plans) => q9_by_frame(plans, k_lo, kf, xm, hz, cand),
                        };
                        let (jxx, jxz) = (e.fzx.fma(hx, e.fxx), e.fzz.fma(hx, e.fxz));
                        let (fyx, fyz) = (e.fzx.mul(hy), e.fzz.mul(hy));
                        if it == steps {
                            (na, nb, nc, nd, inner) = (jxx, jxz, fyx, fyz, e.inner.and(ok_field));
                            gscale = e.scale;
                            break;
                        }
                        let gx = e.px.sub(t.fma(ddx, ox));
                        let gz = e.pz.sub(t.fma(ddz, oz));
                        let (jtx, jtz) = (fyx.fms(ddy, ddx), fyz.fms(ddy, ddz));
                        let inv_det = one.div(jxx.mul(jtz).sub(jtx.mul(jxz)));
                        let step_x = gx.mul(jtz).sub(jtx.mul(gz)).mul(inv_det);
                        let step_t = jxx.mul(gz).sub(gx.mul(jxz)).mul(inv_det);
                        xm = xm.sub(step_x);
                        t = t.sub(step_t);
                        last = step_x.abs().add(step_t.abs());
                    }
                    (sx, sy, sz) = (t.fma(ddx, ox), t.fma(ddy, oy), t.fma(ddz, oz));
                    // (a, 0, b) × (c, 1, d) = (−b, bc − ad, a): the outward normal (a > 0 is required).
                    let ny_ = nb.fms(nc, na.mul(nd));
                    let inv = one.div(nb.fma(nb, ny_.fma(ny_, na.mul(na))).sqrt());
                    (nx, ny, nz) = (zero.sub(nb).mul(inv), ny_.mul(inv), na.mul(inv));
                    let half_in = s(mp.half_in);
                    front_ok = front_ok
                        .and(last.lt(s(MAPPED_STEP)))
                        .and(inner)
                        .and(na.gt(s(0.1)))
                        .and(xm.abs().le(half_in))
                        .and(sy.abs().le(half_in));
                }
                let (qx, qy, qz) = (sx.add(cx), sy, sz.add(cz));
                // The launch point and the hit lie in this cell's prism (convex), so the ray met no
                // other patch before this one: the front inside the prism is this patch alone.
                let in0 = launch_ok.and(inside(qx, qy, qz)).and(jf.abs().le(ring_f));
                // Refraction into the silicone.
                let er = s(c.er);
                let cosi = zero.sub(ddx.fma(nx, ddy.fma(ny, ddz.mul(nz))));
                let kk = er.mul(er).fnma(cosi.fnma(cosi, one), one);
                let gg = er.fms(cosi, kk.max(zero).sqrt());
                let (ux, uy, uz) = (er.fma(ddx, gg.mul(nx)), er.fma(ddy, gg.mul(ny)), er.fma(ddz, gg.mul(nz)));
                // Bent base κ(X² + Z²) + 2Z = 0 from q along u: the near root c/q of the stable
                // pair, certain when the ray clearly heads down and the far root q/a is beyond it.
                // Flat (compiled separately): the plane Z = 0, λ = −Z/u_z.
                let (tb, base_ok) = if BENT {
                    let down = kap.mul(qx).fma(ux, kap.fma(qz, one).mul(uz));
                    let a2 = kap.mul(ux.fma(ux, uz.mul(uz)));
                    let bb = kap.fma(qx.fma(ux, qz.mul(uz)), uz);
                    let cc = kap.fma(qx.fma(qx, qz.mul(qz)), two.mul(qz));
                    let disc2 = bb.fms(bb, a2.mul(cc));
                    let qq = disc2.max(zero).sqrt().sub(bb);
                    let tb = cc.div(qq);
                    let ok =
                        down.lt(s(-1e-2)).and(bb.lt(s(-1e-2))).and(disc2.gt(s(1e-4))).and(two.mul(a2).mul(tb).lt(qq));
                    (tb, ok)
                } else {
                    (zero.sub(qz).div(uz), uz.lt(s(-1e-2)))
                };
                let (bx, by, bz) = (tb.fma(ux, qx), tb.fma(uy, qy), tb.fma(uz, qz));
                // The cell the base point lies in: arc of its radial line atan(κX/(1 + κZ))/κ (odd
                // series, |u| ≤ 0.1: truncation < 1e-9) and row, each at least g from a cell edge.
                // 1/(1 + e), e = κZ = O(u²) on the base: the series to e³ (|e| < 0.005: error < 1e-9).
                let (arc, arc_ok) = if BENT {
                    let e = kap.mul(bz);
                    let xb = bx.mul(one.sub(e.mul(one.sub(e.mul(one.sub(e))))));
                    let u = kap.mul(xb);
                    let u2 = u.mul(u);
                    (
                        xb.mul(one.sub(u2.mul(s(1.0 / 3.0).sub(u2.mul(s(0.2).sub(u2.mul(s(1.0 / 7.0)))))))),
                        u.abs().le(s(0.1)),
                    )
                } else {
                    (bx, one.ge(zero))
                };
                let dk = arc.mul(inv_wf).round();
                let dj = by.mul(inv_wf).round();
                // The decisions from here on, with the margin scaled for a fast-turning mapped element.
                let (yh_l, rh2_out_l, rh2_in_l) = if FRONT == MAPPED {
                    let gl = s(c.g).mul(gscale);
                    let (ro, ri) = (s(c.rh).add(gl), s(c.rh).sub(gl).max(zero));
                    (half.sub(gl), ro.mul(ro), ri.mul(ri))
                } else {
                    (yh, rh2_out, rh2_in)
                };
                let cell_ok = arc.sub(dk.mul(wf)).abs().le(yh_l).and(by.sub(dj.mul(wf)).abs().le(yh_l)).and(arc_ok);
                let (kb, jb) = (dk.add(kf), dj.add(jf));
                let ok = in0
                    .and(front_ok)
                    .and(disc.gt(s(FILTER_DISC)))
                    .and(t.gt(s(1e-3)))
                    .and(kk.gt(s(1e-2)))
                    .and(base_ok)
                    .and(tb.gt(s(1e-2)))
                    .and(cell_ok);
                let beyond = kb.lt(hole_lo_f).or(kb.gt(hole_hi_f)).or(jb.abs().gt(ring1_f));
                missed = ok.and(beyond).mask() & live;
                let ok = ok.andnot(beyond);
                // Distance to the axis of that cell's hole (in the lens's own cell, the frame is this one).
                let shifted = dk.ne(zero).mask() & live != 0;
                let hx0 = match (shifted, BENT) {
                    (true, true) => rot_x(bx, bz, dk),
                    (true, false) => bx.sub(dk.mul(wf)),
                    (false, _) => bx,
                };
                let hy0 = by.sub(dj.mul(wf));
                let r2 = hx0.fma(hx0, hy0.mul(hy0));
                sheet = ok.and(r2.ge(rh2_out_l)).mask() & live;
                let hole = ok.and(r2.le(rh2_in_l));
                let mut probe = if S::PROBE {
                    Some(Probe { base: [hx0.to_array(), hy0.to_array()], det: None, scale: gscale.to_array() })
                } else {
                    None
                };
                if hole.mask() & live != 0 {
                    // Into the fill medium at the base normal ∝ (κX, 0, 1 + κZ), then the detector
                    // κ(X² + Z² − s²) + 2(Z + s) = 0 (near root). The hole is convex and the ray starts
                    // inside it: detected iff its detector point is inside (else the wall took it).
                    let nf = s(c.nf);
                    // |(κX, 1 + κZ)|² = 1 + κ(κ(X² + Z²) + 2Z) = 1 on the base: already unit.
                    let (mx, mz) = if BENT { (kap.mul(bx), kap.fma(bz, one)) } else { (zero, one) };
                    let cosh = zero.sub(ux.fma(mx, uz.mul(mz)));
                    let kh = nf.mul(nf).fnma(cosh.fnma(cosh, one), one);
                    let gh = nf.fms(cosh, kh.max(zero).sqrt());
                    let (hx, hy, hz) = (nf.fma(ux, gh.mul(mx)), nf.mul(uy), nf.fma(uz, gh.mul(mz)));
                    let sh = s(c.sh);
                    let (td, det_ok) = if BENT {
                        let a3 = kap.mul(hx.fma(hx, hz.mul(hz)));
                        let b3 = kap.fma(bx.fma(hx, bz.mul(hz)), hz);
                        let c3 = kap.fma(bx.fma(bx, bz.fms(bz, sh.mul(sh))), two.mul(bz.add(sh)));
                        let disc3 = b3.fms(b3, a3.mul(c3));
                        let q3 = disc3.max(zero).sqrt().sub(b3);
                        let td = c3.div(q3);
                        (td, b3.lt(s(-1e-2)).and(disc3.gt(s(1e-4))).and(two.mul(a3).mul(td).lt(q3)))
                    } else {
                        (zero.sub(bz.add(sh)).div(hz), hz.lt(s(-1e-2)))
                    };
                    let (ex, ey, ez) = (td.fma(hx, bx), td.fma(hy, by), td.fma(hz, bz));
                    let ex = match (shifted, BENT) {
                        (true, true) => rot_x(ex, ez, dk),
                        (true, false) => ex.sub(dk.mul(wf)),
                        (false, _) => ex,
                    };
                    let ey = ey.sub(dj.mul(wf));
                    let re2 = ex.fma(ex, ey.mul(ey));
                    let h = hole.and(kh.gt(s(1e-2))).and(det_ok).and(td.gt(zero));
                    det = h.and(re2.le(rh2_in_l)).mask() & live;
                    wall = h.and(re2.ge(rh2_out_l)).mask() & live;
                    if let Some(p) = probe.as_mut() {
                        p.det = Some([ex.to_array(), ey.to_array()]);
                    }
                }
                if let Some(p) = probe {
                    sink.probe(b, &p);
                }
                lanes.entry_j = jf.to_i32();
                lanes.end_k = kb.to_i32();
                lanes.end_j = jb.to_i32();
                let centre_j = jf.abs().lt(s(0.5)).mask();
                lanes.entry_k = kf.to_i32();
                lanes.entry_centre = kf.abs().lt(s(0.5)).mask() & centre_j;
                lanes.end_centre = kb.abs().lt(s(0.5)).and(jb.abs().lt(s(0.5))).mask();
            }
            (sheet, det, wall, missed) = (sheet & !escaped, det & !escaped, wall & !escaped, missed & !escaped);
            if escaped != 0 {
                // As the f64 tracer reports a ray that met no patch: no entry, the launch point's cell.
                let mut gone = LaneCells { entry_k: [i32::MIN; 16], entry_j: [0; 16], ..lanes };
                let mut esc = escaped;
                while esc != 0 {
                    let i = esc.trailing_zeros() as usize;
                    (gone.end_k[i], gone.end_j[i]) = self.cell_index(col.origin(b + i as u32, z0));
                    esc &= esc - 1;
                }
                (gone.entry_centre, gone.end_centre) = (0, 0);
                sink.settled(b, escaped, Fate::Missed, &gone);
            }
            sink.settled(b, sheet, Fate::AbsorbedSheet, &lanes);
            sink.settled(b, det, Fate::Detected, &lanes);
            sink.settled(b, wall, Fate::AbsorbedWall, &lanes);
            sink.settled(b, missed, Fate::Missed, &lanes);
            let mut rest = !(sheet | det | wall | missed | escaped) & live;
            while rest != 0 {
                let i = rest.trailing_zeros();
                let origin = col.origin(b + i, z0);
                let o = self.trace_fast(Ray { origin, dir: plan.dir(origin) });
                sink.ray(b + i, o.fate, o.entry, o.cell);
                rest &= rest - 1;
            }
            b += LANES;
        }
    }
}

/// The nine-node field of [`MappedPlan`] at material `(x, T + zr)` lane by lane (the arithmetic of
/// `FemField::global`): position relative to the fitted sphere's centre, the gradient's columns
/// `f_x`, `f_z`, and whether the point lies [`MAPPED_INNER`] inside its element. Lanes outside `cand`
/// choose no element (their outputs are placeholders); the others are grouped by element, each group's
/// nodes broadcast once (a batch's lanes share one or two elements: gathers cost more on this CPU).
#[cfg(target_arch = "x86_64")]
struct Q9Out {
    px: x16::V,
    pz: x16::V,
    fxx: x16::V,
    fxz: x16::V,
    fzx: x16::V,
    fzz: x16::V,
    inner: x16::V,
    /// The margin factor of the element each lane lies in ([`MappedPlan::scale`]).
    scale: x16::V,
}

/// `(L₀, L₁, L₂)(t)` and their derivatives: the quadratic Lagrange basis on the nodes −1, 0, 1
/// (`mechanics::fem::element::lagrange`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn lagrange3(t: x16::V) -> ([x16::V; 3], [x16::V; 3]) {
    let (one, half) = (x16::V::splat(1.0), x16::V::splat(0.5));
    let ht = half.mul(t);
    let l = [ht.mul(t.sub(one)), t.fnma(t, one), ht.mul(t.add(one))];
    let d = [t.sub(half), x16::V::splat(-2.0).mul(t), t.add(half)];
    (l, d)
}

/// [`q9_eval`] with each lane on the plan of the prism it is traced in (`kf`, `plans[k − k_lo]`):
/// the lanes of one frame at a time (a batch holds one to three).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn q9_by_frame(plans: &[Arc<MappedPlan>], k_lo: i32, kf: x16::V, x: x16::V, zr: x16::V, cand: u32) -> Q9Out {
    let ks = kf.to_array();
    let mut todo = cand;
    let mut out: Option<Q9Out> = None;
    while todo != 0 {
        let k = ks[todo.trailing_zeros() as usize];
        let m = kf.eq(x16::V::splat(k));
        let lanes = todo & m.mask();
        todo &= !lanes;
        let e = q9_eval(&plans[(k as i32 - k_lo) as usize], x, zr, lanes);
        out = Some(match out {
            None => e,
            Some(o) => Q9Out {
                px: m.select(e.px, o.px),
                pz: m.select(e.pz, o.pz),
                fxx: m.select(e.fxx, o.fxx),
                fxz: m.select(e.fxz, o.fxz),
                fzx: m.select(e.fzx, o.fzx),
                fzz: m.select(e.fzz, o.fzz),
                inner: m.select(e.inner, o.inner),
                scale: m.select(e.scale, o.scale),
            },
        });
    }
    out.unwrap_or_else(|| q9_eval(&plans[(-k_lo) as usize], x, zr, 0))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn q9_eval(mp: &MappedPlan, x: x16::V, zr: x16::V, cand: u32) -> Q9Out {
    use x16::V;
    let s = V::splat;
    let (one, zero) = (s(1.0), s(0.0));
    // Column: how many interior breaks x is at or beyond (the f64 `partition_point`, clamped).
    let mut col = zero;
    for &b in &mp.col_breaks {
        col = col.add(x.ge(s(b)).and(one));
    }
    let ca = col.to_array();
    let (mut xi, mut hh, mut dh, mut hdx) = (zero, zero, zero, one);
    let mut todo = cand;
    while todo != 0 {
        let c = ca[todo.trailing_zeros() as usize];
        let m = col.eq(s(c));
        let d = &mp.cols[c as usize];
        let xc = x.sub(s(d[0])).fms(s(d[1]), one);
        let (l, dl) = lagrange3(xc);
        let hc = l[0].fma(s(d[3]), l[1].fma(s(d[4]), l[2].mul(s(d[5]))));
        let dhc = dl[0].fma(s(d[3]), dl[1].fma(s(d[4]), dl[2].mul(s(d[5]))));
        xi = m.select(xc, xi);
        hh = m.select(hc, hh);
        dh = m.select(dhc, dh);
        hdx = m.select(s(d[2]), hdx);
        todo &= !m.mask();
    }
    // Row: the height fraction of the column's profile interpolant, H = T + hh.
    let tt = s(mp.t);
    let big_h = tt.add(hh);
    let sv = tt.add(zr).div(big_h);
    let mut row = zero;
    for &b in &mp.row_breaks {
        row = row.add(sv.ge(s(b)).and(one));
    }
    let ra = row.to_array();
    let (lx, dlx) = lagrange3(xi);
    let (sdh, ihdx) = (sv.mul(dh), one.div(hdx));
    let mut out = Q9Out { px: zero, pz: zero, fxx: one, fxz: zero, fzx: zero, fzz: one, inner: zero, scale: one };
    let mut eta_all = zero;
    let nc = mp.cols.len();
    let mut todo = cand;
    while todo != 0 {
        let i = todo.trailing_zeros() as usize;
        let (r, c) = (ra[i], ca[i]);
        let m = row.eq(s(r)).and(col.eq(s(c)));
        let rd = &mp.rows[r as usize];
        let el = &mp.elems[r as usize * nc + c as usize];
        // s − s0 = (z − s0·H)/H with z − s0·H = (1 − s0)·T + zr − s0·hh, every term small.
        let ds = s(rd[3]).fma(tt, zr).sub(s(rd[0]).mul(hh)).div(big_h);
        let eta = ds.fms(s(rd[1]), one);
        let (ly, dly) = lagrange3(eta);
        // Σⱼ Lⱼ(η) Σᵢ Lᵢ(ξ) Dᵢⱼ and its ξ and η derivatives (D: nodes less the centre node).
        let mut acc = [zero; 6];
        for j in 0..3 {
            let n = |i: usize, k: usize| s(el[2 + 2 * (3 * j + i) + k]);
            let row_x = lx[0].fma(n(0, 0), lx[1].fma(n(1, 0), lx[2].mul(n(2, 0))));
            let row_z = lx[0].fma(n(0, 1), lx[1].fma(n(1, 1), lx[2].mul(n(2, 1))));
            let rowd_x = dlx[0].fma(n(0, 0), dlx[1].fma(n(1, 0), dlx[2].mul(n(2, 0))));
            let rowd_z = dlx[0].fma(n(0, 1), dlx[1].fma(n(1, 1), dlx[2].mul(n(2, 1))));
            acc[0] = ly[j].fma(row_x, acc[0]);
            acc[1] = ly[j].fma(row_z, acc[1]);
            acc[2] = ly[j].fma(rowd_x, acc[2]);
            acc[3] = ly[j].fma(rowd_z, acc[3]);
            acc[4] = dly[j].fma(row_x, acc[4]);
            acc[5] = dly[j].fma(row_z, acc[5]);
        }
        // f_z = ∂/∂η ÷ (½Δs·H); f_x = (∂/∂ξ − f_z·s·H')/(Δx/2): the triangular Jacobian inverted.
        let inv_dz = one.div(s(rd[2]).mul(big_h));
        let (fzx, fzz) = (acc[4].mul(inv_dz), acc[5].mul(inv_dz));
        out.px = m.select(s(el[0]).add(acc[0]), out.px);
        out.pz = m.select(s(el[1]).add(acc[1]), out.pz);
        out.fxx = m.select(fzx.fnma(sdh, acc[2]).mul(ihdx), out.fxx);
        out.fxz = m.select(fzz.fnma(sdh, acc[3]).mul(ihdx), out.fxz);
        out.fzx = m.select(fzx, out.fzx);
        out.fzz = m.select(fzz, out.fzz);
        eta_all = m.select(eta, eta_all);
        out.scale = m.select(s(mp.scale[r as usize * nc + c as usize]), out.scale);
        todo &= !m.mask();
    }
    let lim = s(1.0 - MAPPED_INNER);
    out.inner = xi.abs().le(lim).and(eta_all.abs().le(lim)).and(out.scale.lt(s(f32::INFINITY)));
    out
}

/// A [`GridPlan`] field at material `(x, y)`: `(δ, ∂δ/∂x, ∂δ/∂y)` as `FrontField::height`/`gradient`
/// of the grid, and whether the point lies [`MAPPED_INNER`] inside its grid cell.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn grid_field(g: &GridPlan, x: x16::V, y: x16::V) -> (x16::V, x16::V, x16::V, x16::V) {
    use x16::V;
    let s = V::splat;
    let (one, zero) = (s(1.0), s(0.0));
    let fx = x.fma(s(g.b[0]), s(g.a[0])).max(zero).min(s(g.top[0]));
    let fy = y.fma(s(g.b[1]), s(g.a[1])).max(zero).min(s(g.top[1]));
    let (i, j) = (fx.floor().min(s(g.last[0])), fy.floor().min(s(g.last[1])));
    let (u, v) = (fx.sub(i), fy.sub(j));
    let idx = j.fma(s(g.nx as f32), i);
    let p = g.values.as_ptr();
    // SAFETY: i ≤ nx − 2 and j ≤ ny − 2 (clamped above), so every index is below nx·ny = values.len().
    let (v00, v10, v01, v11) =
        unsafe { (V::gather(p, idx, 0), V::gather(p, idx, 1), V::gather(p, idx, g.nx), V::gather(p, idx, g.nx + 1)) };
    let (bu, bv) = (one.sub(u), one.sub(v));
    let lo = bu.fma(v00, u.mul(v10));
    let hi = bu.fma(v01, u.mul(v11));
    let d = bv.fma(lo, v.mul(hi));
    let du = bv.fma(v10.sub(v00), v.mul(v11.sub(v01)));
    let dv = bu.fma(v01.sub(v00), u.mul(v11.sub(v10)));
    let (lo_e, hi_e) = (s(MAPPED_INNER), s(1.0 - MAPPED_INNER));
    let ok = u.ge(lo_e).and(u.le(hi_e)).and(v.ge(lo_e)).and(v.le(hi_e));
    (d, du.mul(s(g.b[0])), dv.mul(s(g.b[1])), ok)
}

/// 16-lane vectors for the AVX2 + FMA filter: every operation is issued on two (f32) or four (f64)
/// registers back to back, so independent dependency chains overlap (one 8-lane chain alone is
/// bound by the latency of its square roots and divisions).
#[cfg(target_arch = "x86_64")]
mod x16 {
    use std::arch::x86_64::*;

    /// 16 `f32` lanes; comparisons return all-ones lanes as masks.
    #[derive(Clone, Copy)]
    pub(super) struct V(pub(super) [__m256; 2]);

    /// 16 `f64` lanes.
    #[derive(Clone, Copy)]
    pub(super) struct D([__m256d; 4]);

    macro_rules! v2 {
        ($f:ident, $a:expr, $b:expr) => {
            V([$f($a.0[0], $b.0[0]), $f($a.0[1], $b.0[1])])
        };
    }
    macro_rules! v3 {
        ($f:ident, $a:expr, $b:expr, $c:expr) => {
            V([$f($a.0[0], $b.0[0], $c.0[0]), $f($a.0[1], $b.0[1], $c.0[1])])
        };
    }
    macro_rules! d2 {
        ($f:ident, $a:expr, $b:expr) => {
            D([$f($a.0[0], $b.0[0]), $f($a.0[1], $b.0[1]), $f($a.0[2], $b.0[2]), $f($a.0[3], $b.0[3])])
        };
    }
    macro_rules! d3 {
        ($f:ident, $a:expr, $b:expr, $c:expr) => {
            D([
                $f($a.0[0], $b.0[0], $c.0[0]),
                $f($a.0[1], $b.0[1], $c.0[1]),
                $f($a.0[2], $b.0[2], $c.0[2]),
                $f($a.0[3], $b.0[3], $c.0[3]),
            ])
        };
    }

    impl V {
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn splat(x: f32) -> V {
            V([_mm256_set1_ps(x); 2])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn add(self, o: V) -> V {
            v2!(_mm256_add_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sub(self, o: V) -> V {
            v2!(_mm256_sub_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mul(self, o: V) -> V {
            v2!(_mm256_mul_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn div(self, o: V) -> V {
            v2!(_mm256_div_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn max(self, o: V) -> V {
            v2!(_mm256_max_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn min(self, o: V) -> V {
            v2!(_mm256_min_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn floor(self) -> V {
            V([_mm256_floor_ps(self.0[0]), _mm256_floor_ps(self.0[1])])
        }
        /// `a` where this mask is set, else `b`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn select(self, a: V, b: V) -> V {
            V([_mm256_blendv_ps(b.0[0], a.0[0], self.0[0]), _mm256_blendv_ps(b.0[1], a.0[1], self.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn eq(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_EQ_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_EQ_OQ>(self.0[1], o.0[1])])
        }
        /// `p[idx + off]` lane by lane (`idx` integer-valued and non-negative).
        ///
        /// # Safety
        /// Every `idx + off` must index inside the allocation `p` points into.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub unsafe fn gather(p: *const f32, idx: V, off: i32) -> V {
            let o = _mm256_set1_epi32(off);
            let i0 = _mm256_add_epi32(_mm256_cvttps_epi32(idx.0[0]), o);
            let i1 = _mm256_add_epi32(_mm256_cvttps_epi32(idx.0[1]), o);
            // SAFETY: the caller's contract.
            unsafe { V([_mm256_i32gather_ps::<4>(p, i0), _mm256_i32gather_ps::<4>(p, i1)]) }
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn and(self, o: V) -> V {
            v2!(_mm256_and_ps, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn or(self, o: V) -> V {
            v2!(_mm256_or_ps, self, o)
        }
        /// `self & !o` (masks).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn andnot(self, o: V) -> V {
            v2!(_mm256_andnot_ps, o, self)
        }
        /// Round to the nearest integer (ties to even).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn round(self) -> V {
            const R: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
            V([_mm256_round_ps::<R>(self.0[0]), _mm256_round_ps::<R>(self.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_array(self) -> [f32; 16] {
            let mut out = [0f32; 16];
            let (lo, hi) = out.split_at_mut(8);
            // SAFETY: each half holds exactly 8 f32, unaligned stores.
            unsafe {
                _mm256_storeu_ps(lo.as_mut_ptr(), self.0[0]);
                _mm256_storeu_ps(hi.as_mut_ptr(), self.0[1]);
            }
            out
        }
        /// The lanes (integers) as `i32`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_i32(self) -> [i32; 16] {
            let mut out = [0i32; 16];
            let (lo, hi) = out.split_at_mut(8);
            // SAFETY: each half holds exactly 8 i32, unaligned stores.
            unsafe {
                _mm256_storeu_si256(lo.as_mut_ptr() as *mut __m256i, _mm256_cvtps_epi32(self.0[0]));
                _mm256_storeu_si256(hi.as_mut_ptr() as *mut __m256i, _mm256_cvtps_epi32(self.0[1]));
            }
            out
        }
        /// `self·b + c`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fma(self, b: V, c: V) -> V {
            v3!(_mm256_fmadd_ps, self, b, c)
        }
        /// `self·b − c`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fms(self, b: V, c: V) -> V {
            v3!(_mm256_fmsub_ps, self, b, c)
        }
        /// `c − self·b`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fnma(self, b: V, c: V) -> V {
            v3!(_mm256_fnmadd_ps, self, b, c)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sqrt(self) -> V {
            V([_mm256_sqrt_ps(self.0[0]), _mm256_sqrt_ps(self.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn abs(self) -> V {
            self.and(V([_mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff)); 2]))
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn lt(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_LT_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_LT_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn le(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_LE_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_LE_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn ne(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_NEQ_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_NEQ_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn gt(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_GT_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_GT_OQ>(self.0[1], o.0[1])])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn ge(self, o: V) -> V {
            V([_mm256_cmp_ps::<_CMP_GE_OQ>(self.0[0], o.0[0]), _mm256_cmp_ps::<_CMP_GE_OQ>(self.0[1], o.0[1])])
        }
        /// Bit `i` set iff lane `i` is set (a comparison result).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mask(self) -> u32 {
            (_mm256_movemask_ps(self.0[0]) as u32) | ((_mm256_movemask_ps(self.0[1]) as u32) << 8)
        }
    }

    impl D {
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn splat(x: f64) -> D {
            D([_mm256_set1_pd(x); 4])
        }
        /// `(b, b + 1, …, b + 15)`.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn iota(b: f64) -> D {
            let l = |i: f64| _mm256_setr_pd(b + i, b + i + 1.0, b + i + 2.0, b + i + 3.0);
            D([l(0.0), l(4.0), l(8.0), l(12.0)])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn add(self, o: D) -> D {
            d2!(_mm256_add_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sub(self, o: D) -> D {
            d2!(_mm256_sub_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn mul(self, o: D) -> D {
            d2!(_mm256_mul_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn div(self, o: D) -> D {
            d2!(_mm256_div_pd, self, o)
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn sqrt(self) -> D {
            D([
                _mm256_sqrt_pd(self.0[0]),
                _mm256_sqrt_pd(self.0[1]),
                _mm256_sqrt_pd(self.0[2]),
                _mm256_sqrt_pd(self.0[3]),
            ])
        }
        /// `self·b + c` (fused: this feeds only the f32 filter, never an f64 result).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fma(self, b: D, c: D) -> D {
            d3!(_mm256_fmadd_pd, self, b, c)
        }
        /// `self·b − c` (fused, as `fma`).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn fms(self, b: D, c: D) -> D {
            d3!(_mm256_fmsub_pd, self, b, c)
        }
        /// Round to the nearest integer (ties to even).
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn round(self) -> D {
            const R: i32 = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
            D([
                _mm256_round_pd::<R>(self.0[0]),
                _mm256_round_pd::<R>(self.0[1]),
                _mm256_round_pd::<R>(self.0[2]),
                _mm256_round_pd::<R>(self.0[3]),
            ])
        }
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn first(self) -> f64 {
            _mm256_cvtsd_f64(self.0[0])
        }
        /// Rounded to f32, lane order kept.
        #[target_feature(enable = "avx2,fma")]
        #[inline]
        pub fn to_f32(self) -> V {
            let j = |l: __m256d, h: __m256d| _mm256_set_m128(_mm256_cvtpd_ps(h), _mm256_cvtpd_ps(l));
            V([j(self.0[0], self.0[1]), j(self.0[2], self.0[3])])
        }
    }

    /// lowbias32 (`rng::lowbias32`) of 8 lanes.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn hash8(x: __m256i) -> __m256i {
        let x = _mm256_xor_si256(x, _mm256_srli_epi32::<16>(x));
        let x = _mm256_mullo_epi32(x, _mm256_set1_epi32(0x7feb_352d));
        let x = _mm256_xor_si256(x, _mm256_srli_epi32::<15>(x));
        let x = _mm256_mullo_epi32(x, _mm256_set1_epi32(0x846c_a68bu32 as i32));
        _mm256_xor_si256(x, _mm256_srli_epi32::<16>(x))
    }

    /// `(lowbias32((base + i) ^ key) >> 8) · 2⁻²⁴` for lanes `i = 0..16`: one coordinate of
    /// `rng::jitter`, bit for bit.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub fn jitter24(base: u32, key: u32) -> D {
        let k = _mm256_set1_epi32(key as i32);
        let b = _mm256_set1_epi32(base as i32);
        let lo = _mm256_add_epi32(b, _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        let hi = _mm256_add_epi32(b, _mm256_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15));
        let hl = _mm256_srli_epi32::<8>(hash8(_mm256_xor_si256(lo, k)));
        let hh = _mm256_srli_epi32::<8>(hash8(_mm256_xor_si256(hi, k)));
        let scale = _mm256_set1_pd(1.0 / (1u32 << 24) as f64);
        let cv = |v: __m128i| _mm256_mul_pd(_mm256_cvtepi32_pd(v), scale);
        D([
            cv(_mm256_castsi256_si128(hl)),
            cv(_mm256_extracti128_si256::<1>(hl)),
            cv(_mm256_castsi256_si128(hh)),
            cv(_mm256_extracti128_si256::<1>(hh)),
        ])
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::geometry::cell::LensCell;
    use crate::mechanics::{DeformationModel, FemCell, FemOptions, NeoHookean};
    use crate::optics::{Aperture, FrontModel};
    use glam::DVec2;

    /// The filter's Q9 evaluation against `FemField::map_with_gradient` at points over the cell and
    /// the front's depth range: the same element arithmetic, so only `f32` rounding separates them
    /// (far below what the filter's margin allows: a gradient error g moves a base point by ~7g mm).
    #[test]
    fn q9_eval_reproduces_the_fem_field() {
        if !cpu_has_avx2_fma() {
            return;
        }
        let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
        let material = NeoHookean::from_shore_a(5.0, 0.49).unwrap();
        let (mut dp, mut df) = (0f64, 0f64);
        for kt in [0.085, -0.085] {
            let d = FemCell::new(material, FemOptions::default()).deform(&cell, kt / 23.0).unwrap();
            let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
            let sys = LensSystem::deformed(cell, 1.41, ap, &d, FrontModel::Exact, 1).unwrap();
            let Front::Mapped { map, centre, .. } = &sys.front else { panic!("mapped") };
            let mp = sys.mapped_plan(map.as_ref(), *centre, FILTER_GUARD).unwrap();
            let mut rng = crate::optics::rng::SplitMix64::new(3, 3);
            for k in 0..400 {
                let pts: Vec<(f64, f64)> = (0..16)
                    .map(|_| {
                        // Half of the points in the two wall columns (the boundary layer).
                        let u = 2.0 * rng.next_f64() - 1.0;
                        let x = if k % 2 == 0 { 3.49 * u } else { u.signum() * (3.49 - 0.4 * u.abs()) };
                        let y = 3.49 * (2.0 * rng.next_f64() - 1.0);
                        (x, cell.front_z(x, y))
                    })
                    .collect();
                let xs: [f32; 16] = std::array::from_fn(|i| pts[i].0 as f32);
                let zs: [f32; 16] = std::array::from_fn(|i| (pts[i].1 - 23.0) as f32);
                // SAFETY: AVX2 + FMA checked above.
                let out = unsafe { eval16(&mp, xs, zs) };
                for (i, &(x, z)) in pts.iter().enumerate() {
                    let (p, f) = map.map_with_gradient(DVec2::new(x, z));
                    let q = DVec2::new(out[0][i] as f64 + centre.x, out[1][i] as f64 + centre.z);
                    dp = dp.max((q - p).length());
                    let g = DMat2::from_cols(
                        DVec2::new(out[2][i] as f64, out[3][i] as f64),
                        DVec2::new(out[4][i] as f64, out[5][i] as f64),
                    );
                    let e = (g - f).abs().to_cols_array().iter().fold(0.0f64, |m, v| m.max(*v));
                    df = df.max(e);
                }
            }
        }
        // Measured: 9e-7 mm and 1.8e-6 (heights carried relative to T; 5e-6 and 5e-5 without).
        assert!(dp < 5e-6 && df < 1e-5, "position {dp:e} mm, gradient {df:e}");
    }

    use glam::DMat2;

    #[target_feature(enable = "avx2,fma")]
    fn eval16(mp: &MappedPlan, xs: [f32; 16], zs: [f32; 16]) -> [[f32; 16]; 6] {
        let load = |a: [f32; 16]| {
            // SAFETY: 16 f32 in two unaligned loads.
            unsafe {
                x16::V([
                    std::arch::x86_64::_mm256_loadu_ps(a.as_ptr()),
                    std::arch::x86_64::_mm256_loadu_ps(a.as_ptr().add(8)),
                ])
            }
        };
        let o = q9_eval(mp, load(xs), load(zs), 0xffff);
        [o.px.to_array(), o.pz.to_array(), o.fxx.to_array(), o.fxz.to_array(), o.fzx.to_array(), o.fzz.to_array()]
    }
}
